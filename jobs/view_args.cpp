#include "jobs/view_args.h"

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
  return {{"eye", "X,Y,Z", "the viewpoint (required)"},
          {"target", "X,Y,Z", "look at this point: a camera with pixel rays"},
          {"up", "X,Y,Z", "camera up direction (default 0,0,1; needs --target)"},
          {"fov", "DEG", "vertical field of view in degrees (default 45; needs --target)"},
          {"size", "WxH", "image size in pixels (default 640x360; needs --target)"}};
}

Result<ViewArgs> ParseViewArgs(const Args& args) {
  if (!args.Has("eye")) return Status::Error("--eye X,Y,Z is required (the viewpoint)");
  ViewArgs view;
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
  if (args.Has("fov")) {
    double fov = 0;
    if (!ParseDouble(args.Get("fov"), &fov) || !(fov > 0 && fov < 180))
      return Status::Error("--fov " + args.Get("fov") +
                           ": expected degrees between 0 and 180 (exclusive), e.g. 45");
    cam.fov_deg = fov;
  }
  if (args.Has("size")) {
    Result<std::pair<uint32_t, uint32_t>> size = ParseSize("--size", args.Get("size"));
    if (!size.ok()) return size.status();
    cam.width = size->first, cam.height = size->second;
  }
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
