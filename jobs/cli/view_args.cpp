// SPDX-License-Identifier: Apache-2.0
#include "jobs/cli/view_args.h"

#include <charconv>
#include <cmath>
#include <string_view>

#include "engine/geometry/predicates.h"

namespace xmpvo {

namespace {

std::string_view Trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

bool ParseDouble(std::string_view s, double* out) {
  s = Trim(s);
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  if (s.empty()) return false;
  auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), *out);
  return ec == std::errc() && ptr == s.data() + s.size() && std::isfinite(*out);
}

bool ParseDim(std::string_view s, uint32_t* out) {
  if (s.empty()) return false;
  auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), *out);
  return ec == std::errc() && ptr == s.data() + s.size() && *out >= 1 && *out <= 16384;
}

}  // namespace

Result<Vec3> ParseVec3(const std::string& option, const std::string& value) {
  Vec3 v{};
  std::string_view rest = value;
  for (int k = 0; k < 3; ++k) {
    const size_t comma = rest.find(',');
    const bool last = k == 2;
    if ((comma == std::string_view::npos) != last || !ParseDouble(rest.substr(0, comma), &v[k]))
      return Status::Error(option + " " + value +
                           ": expected X,Y,Z (three numbers separated by commas, e.g. 1,2.5,-3)");
    if (!last) rest.remove_prefix(comma + 1);
  }
  return v;
}

Result<std::pair<uint32_t, uint32_t>> ParseSize(const std::string& option,
                                                const std::string& value) {
  const size_t x = value.find('x');
  uint32_t w = 0, h = 0;
  if (x == std::string::npos || !ParseDim(std::string_view(value).substr(0, x), &w) ||
      !ParseDim(std::string_view(value).substr(x + 1), &h))
    return Status::Error(option + " " + value +
                         ": expected WxH in pixels, each from 1 to 16384, e.g. 640x360");
  return std::make_pair(w, h);
}

std::vector<OptionSpec> ViewOptionSpecs() {
  return {{"eye", "X,Y,Z", "the viewpoint (default: frame the whole mesh, see --view)"},
          {"target", "X,Y,Z", "look at this point: a camera with pixel rays"},
          {"up", "X,Y,Z", "camera up direction (default 0,0,1; needs --target)"},
          {"fov", "DEG", "vertical field of view in degrees (default 45)"},
          {"size", "WxH", "image size in pixels (default 640x360)"},
          {"view", "DIR", "without --eye: look along +x, -x, +y, -y, +z, -z or iso (default)"},
          {"zoom", "F", "without --eye: move closer by this factor (default 1: the mesh fits)"},
          {"azimuth", "DEG", "without --eye: turn the eye about the up axis"},
          {"elevation", "DEG", "without --eye: raise the eye about the camera's right axis"}};
}

Result<ViewArgs> ParseViewArgs(const Args& args) {
  ViewArgs view;
  const bool framing = !args.Has("eye") && !args.Has("target");
  if (!framing) {
    for (const char* o : {"view", "zoom", "azimuth", "elevation"})
      if (args.Has(o))
        return Status::Error(std::string("--") + o +
                             " frames the whole mesh; it excludes --eye and --target");
    if (!args.Has("eye"))
      return Status::Error("--target needs --eye X,Y,Z (or give neither to frame the whole mesh)");
  }
  double fov = 45.0;
  if (args.Has("fov") && (!ParseDouble(args.Get("fov"), &fov) || !(fov > 0 && fov < 180)))
    return Status::Error("--fov " + args.Get("fov") +
                         ": expected degrees between 0 and 180 (exclusive), e.g. 45");
  uint32_t width = 640, height = 360;
  if (args.Has("size")) {
    Result<std::pair<uint32_t, uint32_t>> size = ParseSize("--size", args.Get("size"));
    if (!size.ok()) return size.status();
    width = size->first, height = size->second;
  }
  if (framing) {
    if (args.Has("up"))
      return Status::Error("--up describes a camera and needs --eye and --target");
    CameraFraming f;
    f.fov_deg = fov, f.width = width, f.height = height;
    if (args.Has("view")) {
      Result<ViewPreset> preset = ParseViewPreset(args.Get("view"));
      if (!preset.ok()) return Status::Error("--view: " + preset.message());
      f.view = preset.value();
    }
    struct {
      const char* name;
      double* value;
    } numbers[] = {{"zoom", &f.zoom}, {"azimuth", &f.azimuth}, {"elevation", &f.elevation}};
    for (const auto& n : numbers)
      if (args.Has(n.name) && !ParseDouble(args.Get(n.name), n.value))
        return Status::Error(std::string("--") + n.name + " " + args.Get(n.name) +
                             ": expected a number" +
                             (n.value == &f.zoom ? " > 0, e.g. 2" : " of degrees, e.g. 30"));
    if (!(f.zoom > 0))
      return Status::Error("--zoom " + args.Get("zoom") + ": expected a number > 0, e.g. 2");
    view.framing = f;
    return view;
  }
  Result<Vec3> eye = ParseVec3("--eye", args.Get("eye"));
  if (!eye.ok()) return eye.status();
  view.eye = eye.value();
  for (int k = 0; k < 3; ++k)
    if (!InExactRange(view.eye[k]))
      return Status::Error(std::string("--eye: ") + "xyz"[k] + " = " +
                           FormatCoordinate(view.eye[k]) + " " + ExactRangeProblem(view.eye[k]));
  if (!args.Has("target")) {
    for (const char* o : {"up", "fov", "size"})
      if (args.Has(o))
        return Status::Error(std::string("--") + o +
                             " describes a camera and needs --target X,Y,Z (where it looks)");
    return view;
  }
  Camera cam;
  cam.eye = view.eye;
  Result<Vec3> target = ParseVec3("--target", args.Get("target"));
  if (!target.ok()) return target.status();
  cam.target = target.value();
  if (args.Has("up")) {
    Result<Vec3> up = ParseVec3("--up", args.Get("up"));
    if (!up.ok()) return up.status();
    cam.up = up.value();
  }
  cam.fov_deg = fov;
  cam.width = width, cam.height = height;
  CameraFrame frame;
  if (!MakeCameraFrame(cam, frame)) {
    if (Length(Sub(cam.target, cam.eye)) == 0)
      return Status::Error("--target equals --eye: the camera looks nowhere");
    return Status::Error(
        "--up is parallel to the view direction (--target minus --eye); give another --up");
  }
  view.camera = cam;
  return view;
}

Status FrameMesh(const TetMesh& mesh, ViewArgs* view) {
  if (!view->framing) return Status::Ok();
  const BoundingBox b = VertexBounds(mesh);
  Result<Camera> cam = FrameBox(b.lo, b.hi, *view->framing);
  if (!cam.ok()) return cam.status();
  view->camera = cam.value();
  view->eye = cam->eye;
  return Status::Ok();
}

Result<SortParams> ParseSortArgs(const Args& args) {
  Result<SortMethod> method = ParseSortMethod(args.Get("method", "xmpvo"));
  if (!method.ok()) return Status::Error("--method: " + method.message());
  SortParams params;
  params.method = method.value();
  if (args.Get("grid", "20") == "adaptive") {
    params.adaptive = true;
  } else {
    Result<int64_t> g = args.GetInt("grid", 20, 1, 4096);
    if (!g.ok()) return Status::Error(g.message() + " (or 'adaptive')");
    params.grid = uint32_t(g.value());
  }
  return params;
}

}  // namespace xmpvo
