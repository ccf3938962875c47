// SPDX-License-Identifier: Apache-2.0
#include "engine/audit/face_scene.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <limits>
#include <mutex>
#include <new>

#include <embree3/rtcore.h>

#include "engine/geometry/predicates.h"
#include "engine/mesh/topology.h"
#include "engine/util/parallel.h"

namespace xmpvo {

namespace {

const char* ErrorName(RTCError e) {
  switch (e) {
    case RTC_ERROR_NONE:
      return "no error";
    case RTC_ERROR_UNKNOWN:
      return "unknown error";
    case RTC_ERROR_INVALID_ARGUMENT:
      return "invalid argument";
    case RTC_ERROR_INVALID_OPERATION:
      return "invalid operation";
    case RTC_ERROR_OUT_OF_MEMORY:
      return "out of memory";
    case RTC_ERROR_UNSUPPORTED_CPU:
      return "unsupported CPU";
    case RTC_ERROR_CANCELLED:
      return "cancelled";
  }
  return "error";
}

// Embree reports the message through this callback and the code through
// rtcGetDeviceError; the last message is kept per thread for TakeError.
thread_local std::string last_embree_message;

void OnEmbreeError(void*, RTCError code, const char* message) {
  last_embree_message = std::string(ErrorName(code)) + (message ? std::string(": ") + message : "");
}

// Per-call state handed to the filter through the intersect context (Embree's documented
// way to extend RTCIntersectContext: it must be the first member). A ray's `id` indexes
// `faces`, whatever lane layout Embree calls the filter with (packets may be split).
struct HitContext {
  RTCIntersectContext context;
  std::vector<uint32_t>* const* faces;
  const uint32_t* face_of_prim;  // null: primitive index = face index
  bool overflow;
};

// Records every hit and rejects it, so traversal goes on to the end of the ray.
void RecordAndReject(const RTCFilterFunctionNArguments* args) {
  HitContext* hc = reinterpret_cast<HitContext*>(args->context);
  for (unsigned i = 0; i < args->N; ++i) {
    if (args->valid[i] == 0) continue;
    args->valid[i] = 0;
    try {
      const uint32_t prim = RTCHitN_primID(args->hit, args->N, i);
      hc->faces[RTCRayN_id(args->ray, args->N, i)]->push_back(
          hc->face_of_prim ? hc->face_of_prim[prim] : prim);
    } catch (...) {  // never let an exception into Embree
      hc->overflow = true;
    }
  }
}

}  // namespace

Result<CellFaces> BuildCellFaces(const TetMesh& mesh) {
  const uint32_t nt = mesh.num_tets(), nv = mesh.num_vertices();
  const size_t nf = 4 * size_t(nt);
  // Vertex -> incident tets (CSR). A facet's partner is among the tets of its vertices.
  std::vector<uint32_t> first(size_t(nv) + 1, 0), incident(nf);
  for (uint32_t v : mesh.tet_vertex) ++first[size_t(v) + 1];
  for (size_t v = 0; v < nv; ++v) first[v + 1] += first[v];
  {
    std::vector<uint32_t> cursor(first.begin(), first.end() - 1);
    for (uint32_t t = 0; t < nt; ++t)
      for (int k = 0; k < 4; ++k) incident[cursor[mesh.tet(t)[k]]++] = t;
  }

  // partner[facet]: the other facet of its face, kNoCell on the boundary. Each facet is
  // paired at its smallest vertex, among the few facets of that vertex's tets.
  std::vector<uint32_t> partner(nf, kNoCell);
  std::atomic<uint32_t> non_manifold{kNoCell};  // a vertex with a face of 3+ cells
  struct Entry {
    uint32_t b, c, facet;
  };
  ParallelForChunks<uint32_t>(0, nv, 1024, [&](uint32_t lo, uint32_t hi) {
    std::vector<Entry> e;
    for (uint32_t a = lo; a < hi; ++a) {
      e.clear();
      for (uint32_t i = first[a]; i < first[a + 1]; ++i) {
        const uint32_t u = incident[i];
        for (uint32_t k = 0; k < 4; ++k) {
          std::array<uint32_t, 3> v = FacetVertices(mesh, 4 * u + k);
          std::sort(v.begin(), v.end());
          if (v[0] == a) e.push_back({v[1], v[2], 4 * u + k});
        }
      }
      std::sort(e.begin(), e.end(), [](const Entry& x, const Entry& y) {
        return x.b != y.b ? x.b < y.b : (x.c != y.c ? x.c < y.c : x.facet < y.facet);
      });
      for (size_t i = 0; i < e.size();) {
        size_t j = i + 1;
        while (j < e.size() && e[j].b == e[i].b && e[j].c == e[i].c) ++j;
        if (j - i == 2) {
          partner[e[i].facet] = e[i + 1].facet;
          partner[e[i + 1].facet] = e[i].facet;
        } else if (j - i > 2) {
          non_manifold = a;
        }
        i = j;
      }
    }
  });
  if (const uint32_t a = non_manifold.load(); a != kNoCell) {
    std::string cells;
    for (uint32_t i = first[a]; i < first[a + 1] && i < first[a] + 8; ++i)
      cells += (cells.empty() ? "" : ", ") + std::to_string(mesh.tet_input[incident[i]]);
    return Status::Error(
        mesh.source + ": non-manifold mesh: a face at vertex " + std::to_string(a) +
        " is shared by more than two cells (cells at that vertex, input indices: " + cells +
        "); the audit needs at most two cells per face");
  }
  first = {};
  incident = {};

  // Faces numbered in facet order (tet order is spatially coherent after reordering); a
  // face is owned by its first facet. face_base[t]: faces owned by tets before t.
  auto owns = [&](size_t f) { return partner[f] == kNoCell || partner[f] > f; };
  std::vector<uint64_t> face_base(size_t(nt) + 1, 0);
  for (uint32_t t = 0; t < nt; ++t)
    face_base[t + 1] = face_base[t] + owns(4 * size_t(t)) + owns(4 * size_t(t) + 1) +
                       owns(4 * size_t(t) + 2) + owns(4 * size_t(t) + 3);
  const uint64_t count = face_base[nt];
  if (count >= kNoCell)
    return Status::Error(mesh.source + ": too many faces for 32-bit face indices");
  CellFaces faces;
  faces.num_faces = static_cast<uint32_t>(count);
  faces.vertex.assign(3 * count + 4, 0);
  faces.cell.assign(2 * count, kNoCell);
  faces.tet_face.assign(nf, kNoCell);
  ParallelFor<uint32_t>(0, nt, 4096, [&](uint32_t t) {
    uint32_t id = static_cast<uint32_t>(face_base[t]);
    for (uint32_t f = 4 * t; f < 4 * t + 4; ++f) {
      if (!owns(f)) continue;
      const std::array<uint32_t, 3> v = FacetVertices(mesh, f);
      std::copy(v.begin(), v.end(), &faces.vertex[3 * size_t(id)]);
      const uint32_t p = partner[f];
      faces.cell[2 * size_t(id)] = t;
      faces.cell[2 * size_t(id) + 1] = p == kNoCell ? kNoCell : p >> 2;
      faces.tet_face[f] = id;
      if (p != kNoCell) faces.tet_face[p] = id;  // p's tet is later: no other writer
      ++id;
    }
  });
  return faces;
}

Result<std::shared_ptr<EmbreeDevice>> EmbreeDevice::Create() {
  std::shared_ptr<EmbreeDevice> d(new EmbreeDevice());
  RTCDevice device = rtcNewDevice(nullptr);
  if (!device)
    return Status::Error(std::string("cannot start Embree: ") +
                         ErrorName(rtcGetDeviceError(nullptr)) +
                         " (Embree 3 needs a CPU with SSE2 or better)");
  rtcSetDeviceErrorFunction(device, OnEmbreeError, nullptr);
  d->device_ = device;
  return d;
}

EmbreeDevice::~EmbreeDevice() {
  if (device_) rtcReleaseDevice(static_cast<RTCDevice>(device_));
}

Status EmbreeDevice::TakeError(const std::string& what) const {
  const RTCError e = rtcGetDeviceError(static_cast<RTCDevice>(device_));
  if (e == RTC_ERROR_NONE) return Status::Ok();
  std::string message = last_embree_message.empty() ? ErrorName(e) : last_embree_message;
  last_embree_message.clear();
  return Status::Error(what + ": Embree error: " + message);
}

Result<std::unique_ptr<FaceScene>> FaceScene::Create(std::shared_ptr<EmbreeDevice> device,
                                                     const TetMesh& mesh, const CellFaces& faces,
                                                     const Vec3& eye,
                                                     const std::vector<uint32_t>* subset) {
  std::unique_ptr<FaceScene> s(new FaceScene());
  s->device_ = std::move(device);
  s->mesh_ = &mesh;
  RTCDevice dev = static_cast<RTCDevice>(s->device_->handle());
  const std::string what = mesh.source + ": building the audit's ray-tracing scene";
  // A previous failure on this thread must not be blamed on this build.
  (void)s->device_->TakeError(what);
  auto failed = [&] {
    Status st = s->device_->TakeError(what);
    return st.ok() ? Status::Error(what + ": Embree returned no object and no error code") : st;
  };

  RTCScene scene = rtcNewScene(dev);
  if (!scene) return failed();
  s->scene_ = scene;
  // ROBUST: watertight triangle tests, so no ray slips between two faces sharing an edge.
  // Moving the eye translates every vertex, so the BVH's topology stays right and a refit
  // suffices: that takes DYNAMIC + LOW scene quality (a two-level structure) + a REFIT
  // geometry. A refit per eye is far cheaper than a full MEDIUM rebuild and traces as fast
  // (docs/design-notes.md).
  rtcSetSceneFlags(scene, RTCSceneFlags(RTC_SCENE_FLAG_ROBUST | RTC_SCENE_FLAG_DYNAMIC));
  rtcSetSceneBuildQuality(scene, RTC_BUILD_QUALITY_LOW);

  RTCGeometry geom = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_TRIANGLE);
  if (!geom) return failed();
  s->geometry_ = geom;
  rtcSetGeometryBuildQuality(geom, RTC_BUILD_QUALITY_REFIT);
  if (subset) {
    uint32_t* index = static_cast<uint32_t*>(rtcSetNewGeometryBuffer(
        geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(uint32_t), subset->size()));
    if (!index) return failed();
    for (size_t i = 0; i < subset->size(); ++i)
      std::copy_n(&faces.vertex[3 * size_t((*subset)[i])], 3, &index[3 * i]);
    s->face_of_prim_ = subset->data();
  } else {
    rtcSetSharedGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                               faces.vertex.data(), 0, 3 * sizeof(uint32_t), faces.num_faces);
  }
  s->vertices_ = static_cast<float*>(rtcSetNewGeometryBuffer(
      geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), mesh.num_vertices()));
  if (!s->vertices_) return failed();
  rtcSetGeometryIntersectFilterFunction(geom, RecordAndReject);
  rtcAttachGeometryByID(scene, geom, 0);
  if (Status st = s->device_->TakeError(what); !st.ok()) return st;
  if (Status st = s->SetEye(eye); !st.ok()) return st;
  return s;
}

FaceScene::~FaceScene() {
  if (geometry_) rtcReleaseGeometry(static_cast<RTCGeometry>(geometry_));
  if (scene_) rtcReleaseScene(static_cast<RTCScene>(scene_));
}

Status FaceScene::SetEye(const Vec3& eye) {
  eye_ = eye;
  const TetMesh& mesh = *mesh_;
  struct Max {
    double v = 0;
    Max operator+(const Max& o) const { return {std::max(v, o.v)}; }
  };
  const Max reach = ParallelSum<Max, uint32_t>(0, mesh.num_vertices(), 8192, [&](uint32_t lo, uint32_t hi) {
    Max m;
    for (uint32_t v = lo; v < hi; ++v) {
      const double* p = mesh.position(v);
      for (int k = 0; k < 3; ++k) {
        const double d = p[k] - eye[k];
        vertices_[3 * size_t(v) + k] = static_cast<float>(d);
        m.v = std::max(m.v, std::abs(d));
      }
    }
    return m;
  });
  // Embree intersects in single precision, with products of two coordinates: beyond this
  // range they overflow or underflow and rays would silently miss (an audit of nothing).
  if (!(reach.v >= kMinRayReach && reach.v <= kMaxRayReach))
    return Status::Error(mesh.source + ": the mesh reaches " + FormatCoordinate(reach.v) +
                         " from the eye, outside the 1e-12 to 1e12 that single-precision rays "
                         "(Embree) resolve; rescale the mesh and the eye towards unit size");
  RTCGeometry geom = static_cast<RTCGeometry>(geometry_);
  rtcUpdateGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0);
  rtcCommitGeometry(geom);
  rtcCommitScene(static_cast<RTCScene>(scene_));
  return device_->TakeError(mesh.source + ": committing the audit's ray-tracing scene");
}

bool FaceScene::CollectHits(const float org[3], const float dir[3],
                            std::vector<uint32_t>* faces) const {
  HitContext hc;
  rtcInitIntersectContext(&hc.context);
  hc.faces = &faces;
  hc.face_of_prim = face_of_prim_;
  hc.overflow = false;
  RTCRayHit rh;
  rh.ray.org_x = org[0], rh.ray.org_y = org[1], rh.ray.org_z = org[2];
  rh.ray.dir_x = dir[0], rh.ray.dir_y = dir[1], rh.ray.dir_z = dir[2];
  rh.ray.tnear = 0.0f;
  rh.ray.tfar = std::numeric_limits<float>::infinity();
  rh.ray.time = 0.0f;
  rh.ray.mask = 0xFFFFFFFFu;
  rh.ray.id = 0;
  rh.ray.flags = 0;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.primID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(static_cast<RTCScene>(scene_), &hc.context, &rh);
  return !hc.overflow;
}

bool FaceScene::CollectHits16(int n, const float (*org)[3], const float (*dir)[3],
                              std::vector<uint32_t>* const* faces) const {
  HitContext hc;
  rtcInitIntersectContext(&hc.context);
  hc.context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  hc.faces = faces;
  hc.face_of_prim = face_of_prim_;
  hc.overflow = false;
  alignas(64) int valid[16];
  alignas(64) RTCRayHit16 rh;
  for (int i = 0; i < 16; ++i) {
    const int j = i < n ? i : 0;  // inactive lanes copy ray 0, to keep the data finite
    valid[i] = i < n ? -1 : 0;
    rh.ray.org_x[i] = org[j][0], rh.ray.org_y[i] = org[j][1], rh.ray.org_z[i] = org[j][2];
    rh.ray.dir_x[i] = dir[j][0], rh.ray.dir_y[i] = dir[j][1], rh.ray.dir_z[i] = dir[j][2];
    rh.ray.tnear[i] = 0.0f;
    rh.ray.tfar[i] = std::numeric_limits<float>::infinity();
    rh.ray.time[i] = 0.0f;
    rh.ray.mask[i] = 0xFFFFFFFFu;
    rh.ray.id[i] = static_cast<unsigned>(i);
    rh.ray.flags[i] = 0;
    rh.hit.geomID[i] = RTC_INVALID_GEOMETRY_ID;
    rh.hit.primID[i] = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0][i] = RTC_INVALID_GEOMETRY_ID;
  }
  rtcIntersect16(valid, static_cast<RTCScene>(scene_), &hc.context, &rh);
  return !hc.overflow;
}

Result<FaceScenePool::Lease> FaceScenePool::Acquire(const Vec3& eye) {
  std::unique_ptr<FaceScene> scene;
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (!idle_.empty()) {
      scene = std::move(idle_.back());
      idle_.pop_back();
    }
  }
  if (!scene) {
    Result<std::unique_ptr<FaceScene>> s = FaceScene::Create(device_, mesh_, faces_, eye, subset_);
    if (!s.ok()) return s.status();
    scene = std::move(s).value();
  } else if (scene->eye() != eye) {
    if (Status st = scene->SetEye(eye); !st.ok()) return st;  // the scene is dropped
  }
  return Lease(this, std::move(scene));
}

Status FaceScenePool::Prepare(const Vec3& eye) {
  Result<std::unique_ptr<FaceScene>> s = FaceScene::Create(device_, mesh_, faces_, eye, subset_);
  if (!s.ok()) return s.status();
  GiveBack(std::move(s).value());
  return Status::Ok();
}

void FaceScenePool::GiveBack(std::unique_ptr<FaceScene> scene) {
  std::lock_guard<std::mutex> lock(mu_);
  idle_.push_back(std::move(scene));
}

Status MeshFaceScenes::Build(const TetMesh& m) {
  mesh = &m;
  Result<CellFaces> built = BuildCellFaces(m);
  if (!built.ok()) return built.status();
  faces = std::move(built).value();
  Result<std::shared_ptr<EmbreeDevice>> created = EmbreeDevice::Create();
  if (!created.ok()) return created.status();
  device = std::move(created).value();
  bbox = VertexBounds(m);
  diagonal = Length(Sub(bbox.hi, bbox.lo));
  scenes = std::make_unique<FaceScenePool>(device, m, faces);
  return Status::Ok();
}

}  // namespace xmpvo
