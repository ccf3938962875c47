// SPDX-License-Identifier: Apache-2.0
// Builds a mesh, frames it, sorts it exactly, audits the order, renders a frame and writes
// it as an EXR: the facade of an installed xmpvo, as another project uses it.
//   xmpvo_consumer OUT.exr
#include <cstdio>

#include <xmpvo/xmpvo.h>

#include "render/image_io.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: xmpvo_consumer OUT.exr\n");
    return 2;
  }
  xmpvo::WorkerThreads workers;  // joins oneTBB's threads before the program exits
  std::printf("xmpvo %s (headers %s)\n", xmpvo::LibraryVersion(), XMPVO_VERSION_STRING);
  xmpvo::Result<xmpvo::Volume> volume = xmpvo::Volume::Load("builtin:cheese,cells=2000");
  if (!volume.ok()) return std::fprintf(stderr, "%s\n", volume.message().c_str()), 1;
  xmpvo::CameraFraming framing;
  framing.width = 96, framing.height = 64;
  xmpvo::Result<xmpvo::Camera> camera = volume->Frame(framing);
  if (!camera.ok()) return std::fprintf(stderr, "%s\n", camera.message().c_str()), 1;

  xmpvo::View view;
  view.eye = camera->eye;
  view.camera = camera.value();
  xmpvo::Result<xmpvo::SortResult> sorted = volume->Sort(view);
  if (!sorted.ok()) return std::fprintf(stderr, "%s\n", sorted.message().c_str()), 1;
  xmpvo::Result<xmpvo::AuditResult> audit =
      volume->Audit(sorted->order, xmpvo::AuditRays::ForCamera(camera.value()));
  if (!audit.ok()) return std::fprintf(stderr, "%s\n", audit.message().c_str()), 1;

  xmpvo::Result<xmpvo::Image> image = volume->Render(camera.value());
  if (!image.ok()) return std::fprintf(stderr, "%s\n", image.message().c_str()), 1;
  if (xmpvo::Status s = xmpvo::WriteExr(argv[1], image.value(), xmpvo::ExrPixelType::kHalf, {});
      !s.ok())
    return std::fprintf(stderr, "%s\n", s.message().c_str()), 1;
  std::printf("%u cells, %zu ordered, %llu of %llu rays see cells out of order; wrote %s\n",
              volume->mesh().num_tets(), sorted->order.size(),
              static_cast<unsigned long long>(audit->violating_rays),
              static_cast<unsigned long long>(audit->rays_hit), argv[1]);
  return audit->violating_rays == 0 && audit->rays_hit > 0 ? 0 : 1;
}
