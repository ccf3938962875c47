// SPDX-License-Identifier: Apache-2.0
#include "jobs/flythrough/job_spec.h"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "engine/geometry/predicates.h"
#include "engine/io/file_bytes.h"
#include "engine/io/plot3d_format.h"
#include "engine/util/fnv_hash.h"
#include "render/background.h"
#include "render/colormap.h"
#include "render/json_reader.h"

namespace xmpvo {

namespace fs = std::filesystem;

namespace {

using nlohmann::json;
using nlohmann::ordered_json;

constexpr double kInf = HUGE_VAL;

std::string ResolveInputPath(const std::string& job_dir, const std::string& path) {
  if (path.rfind("builtin:", 0) == 0) return path;
  fs::path p(path);
  if (p.is_relative()) p = fs::path(job_dir) / p;
  std::error_code ec;
  fs::path abs = fs::absolute(p, ec);
  return (ec ? p : abs).lexically_normal().string();
}

// A mesh given by name exists: the file, or a TetGen prefix with .node / .ele beside it.
bool MeshFileExists(const std::string& path) {
  std::error_code ec;
  // A PLOT3D grid may carry reader options: GRID,key=value,...
  return fs::exists(path, ec) || fs::exists(path + ".node", ec) || fs::exists(path + ".ele", ec) ||
         fs::exists(path.substr(0, path.find(',')), ec);
}

// Optional member: nullptr when absent or null (null means "the default").
const json* Opt(JsonObject& o, const std::string& key) {
  const json* v = o.Get(key);
  return v && !v->is_null() ? v : nullptr;
}

void ReadMesh(const json& v, const std::string& job_dir, JsonErrors& e, MeshSpec* mesh) {
  if (v.is_string()) {
    mesh->path = v.get<std::string>();
  } else if (!v.is_object()) {
    e.Add("mesh", "expected a mesh file, a builtin: scene, or {\"path\": ..., \"field\": ...}");
    return;
  } else {
    JsonObject o(v, "mesh", &e);
    if (const json* p = o.Get("path"))
      e.String(*p, o.Path("path"), &mesh->path);
    else
      e.Add("mesh.path", "missing: the mesh file or builtin: scene, e.g. \"builtin:cheese\"");
    if (const json* f = Opt(o, "field")) e.String(*f, o.Path("field"), &mesh->field);
    if (const json* c = Opt(o, "cell_data")) {
      std::string mode;
      if (e.String(*c, o.Path("cell_data"), &mode)) {
        mesh->cell_data = ParseCellDataMode(mode);
        if (!mesh->cell_data)
          e.Add(o.Path("cell_data"), "\"" + mode +
                                         "\": expected \"constant\" (each cell's value) or "
                                         "\"average\" (the mean of the cells around each vertex)");
      }
    }
    if (const json* r = Opt(o, "reorder")) e.Bool(*r, o.Path("reorder"), &mesh->reorder);
    o.Finish();
  }
  if (mesh->path.empty()) {
    if (v.is_string()) e.Add("mesh", "empty: give a mesh file or a builtin: scene");
    return;
  }
  mesh->resolved = ResolveInputPath(job_dir, mesh->path);
  const std::string path_key = v.is_string() ? "mesh" : "mesh.path";
  // A PLOT3D grid with options: q=FILE is a path of the job too, taken from its folder.
  if (const size_t comma = mesh->path.find(',');
      comma != std::string::npos && mesh->path.rfind("builtin:", 0) != 0 &&
      IsPlot3dGridName(mesh->path.substr(0, comma))) {
    std::error_code ec;
    const fs::path dir = fs::absolute(job_dir.empty() ? fs::path(".") : fs::path(job_dir), ec);
    Result<std::string> spec = ResolvePlot3dSpecPaths(mesh->path, dir.string());
    if (!spec.ok()) {
      e.Add(path_key, spec.message());
      return;
    }
    mesh->resolved = spec.value();
    const Plot3dSpec parsed = ParsePlot3dSpec(mesh->resolved).value();
    const std::string& q = parsed.options.q_file;
    if (!q.empty() && q != "none" && !fs::exists(q, ec))
      e.Add(path_key, "q=" + q +
                          ": no such solution file (relative paths in a job, q= included, are "
                          "taken from the job file's folder, " +
                          dir.string() + "; q=none reads the grid alone)");
    if (!fs::exists(parsed.grid, ec))
      e.Add(path_key, "no such file: " + parsed.grid +
                          " (relative mesh paths are taken from the job file's folder, " +
                          dir.string() + ")");
    return;
  }
  if (mesh->resolved.rfind("builtin:", 0) != 0 && !MeshFileExists(mesh->resolved))
    e.Add(path_key, "no such file: " + mesh->resolved +
                        " (relative mesh paths are taken from the job file's folder, " +
                        (job_dir.empty() ? std::string(".") : job_dir) + ")");
}

bool ReadSize(const json& v, const std::string& path, JsonErrors& e, uint32_t* w, uint32_t* h) {
  int64_t a = 0, b = 0;
  if (v.is_string()) {
    const std::string s = v.get<std::string>();
    const size_t x = s.find('x');
    char* end = nullptr;
    if (x != std::string::npos) {
      a = std::strtoll(s.c_str(), &end, 10);
      const bool first_ok = end == s.c_str() + x && x > 0;
      b = std::strtoll(s.c_str() + x + 1, &end, 10);
      if (first_ok && end == s.c_str() + s.size() && x + 1 < s.size() && a >= 1 && a <= 16384 &&
          b >= 1 && b <= 16384) {
        *w = uint32_t(a), *h = uint32_t(b);
        return true;
      }
    }
    e.Add(path, "\"" + s + "\": expected [width, height] or \"WxH\", each from 1 to 16384");
    return false;
  }
  if (!v.is_array() || v.size() != 2) {
    e.Add(path, "expected [width, height] in pixels (or \"WxH\"), e.g. [640, 360]");
    return false;
  }
  if (!e.Integer(v[0], JsonElement(path, 0), 1, 16384, &a) ||
      !e.Integer(v[1], JsonElement(path, 1), 1, 16384, &b))
    return false;
  *w = uint32_t(a), *h = uint32_t(b);
  return true;
}

void ReadFov(const json& v, const std::string& path, JsonErrors& e, std::optional<double>* out) {
  double f = 0;
  if (e.NumberIn(v, path, 0, 180, true, true, &f)) *out = f;
}

// Up must not be the zero vector; parallel to the view direction is checked per frame.
void ReadUp(const json& v, const std::string& path, JsonErrors& e, Vec3* out) {
  Vec3 up{};
  if (!e.Vec3(v, path, &up)) return;
  if (Length(up) == 0) {
    e.Add(path, "the zero vector gives no up direction; e.g. [0, 0, 1]");
    return;
  }
  *out = up;
}

void ReadKeyframe(const json& v, const std::string& path, JsonErrors& e, KeyframeSpec* key) {
  JsonObject o(v, path, &e);
  bool eye_ok = false, target_ok = false;
  if (const json* x = o.Get("eye")) {
    eye_ok = e.Vec3(*x, o.Path("eye"), &key->eye);
    for (int k = 0; eye_ok && k < 3; ++k)
      if (!InExactRange(key->eye[k])) {
        e.Add(JsonElement(o.Path("eye"), size_t(k)),
              FormatCoordinate(key->eye[k]) + " " + ExactRangeProblem(key->eye[k]));
        key->eye_in_range = false;
      }
  } else if (o.valid())
    e.Add(o.Path("eye"), "missing: where the camera is, e.g. [10, -20, 5]");
  if (const json* x = o.Get("target"))
    target_ok = e.Vec3(*x, o.Path("target"), &key->target);
  else if (o.valid())
    e.Add(o.Path("target"), "missing: the point the camera looks at, e.g. [0, 0, 0]");
  if (const json* x = Opt(o, "up")) ReadUp(*x, o.Path("up"), e, &key->up);
  if (const json* x = Opt(o, "fov")) ReadFov(*x, o.Path("fov"), e, &key->fov_deg);
  if (const json* x = Opt(o, "time")) {
    double t = 0;
    if (e.NumberIn(*x, o.Path("time"), -1e9, 1e9, false, false, &t)) key->time = t;
  }
  o.Finish();
  if (eye_ok && target_ok && key->eye == key->target)
    e.Add(o.Path("target"), "equals eye: the camera looks nowhere");
}

void ReadOrbit(const json& v, const std::string& path, JsonErrors& e, OrbitSpec* orbit) {
  JsonObject o(v, path, &e);
  if (const json* x = Opt(o, "centre")) {
    Vec3 c{};
    if (e.Vec3(*x, o.Path("centre"), &c)) orbit->centre = c;
  }
  if (const json* x = Opt(o, "radius")) {
    double r = 0;
    if (e.NumberIn(*x, o.Path("radius"), 0, kInf, true, false, &r)) orbit->radius = r;
  }
  if (const json* x = Opt(o, "elevation"))
    e.NumberIn(*x, o.Path("elevation"), -90, 90, true, true, &orbit->elevation_deg);
  if (const json* x = Opt(o, "turns"))
    e.NumberIn(*x, o.Path("turns"), -1000, 1000, false, false, &orbit->turns);
  if (const json* x = Opt(o, "start"))
    e.NumberIn(*x, o.Path("start"), -3600, 3600, false, false, &orbit->start_deg);
  if (const json* x = Opt(o, "target")) {
    Vec3 t{};
    if (e.Vec3(*x, o.Path("target"), &t)) orbit->target = t;
  }
  if (const json* x = Opt(o, "up")) ReadUp(*x, o.Path("up"), e, &orbit->up);
  if (const json* x = Opt(o, "fov")) ReadFov(*x, o.Path("fov"), e, &orbit->fov_deg);
  o.Finish();
}

void ReadCamera(const json& v, JsonErrors& e, CameraPathSpec* cam) {
  JsonObject o(v, "camera", &e);
  if (const json* x = Opt(o, "interpolation")) {
    std::string s;
    if (e.Choice(*x, o.Path("interpolation"), {"catmull-rom", "linear"}, &s))
      cam->interpolation = s == "linear" ? Interpolation::kLinear : Interpolation::kCatmullRom;
  }
  const json* keys = Opt(o, "keyframes");
  const json* orbit = Opt(o, "orbit");
  if (keys && orbit) e.Add("camera", "give either keyframes or orbit, not both");
  if (keys) {
    if (!keys->is_array() || keys->empty() || keys->size() > 100000) {
      e.Add("camera.keyframes",
            "expected an array of 1 to 100000 keyframes {\"eye\": [...], \"target\": [...]}");
    } else {
      cam->keyframes.resize(keys->size());
      size_t timed = 0;
      for (size_t k = 0; k < keys->size(); ++k) {
        ReadKeyframe((*keys)[k], JsonElement("camera.keyframes", k), e, &cam->keyframes[k]);
        timed += cam->keyframes[k].time.has_value();
      }
      if (timed != 0 && timed != keys->size()) {
        for (size_t k = 0; k < keys->size(); ++k)
          if (!cam->keyframes[k].time) {
            e.Add(JsonElement("camera.keyframes", k) + ".time",
                  "missing: give a time on every keyframe or on none (then keyframe k is at "
                  "time k)");
            break;
          }
      } else if (timed) {
        for (size_t k = 1; k < keys->size(); ++k)
          if (!(*cam->keyframes[k].time > *cam->keyframes[k - 1].time)) {
            e.Add(JsonElement("camera.keyframes", k) + ".time",
                  "times must increase strictly from one keyframe to the next");
            break;
          }
      }
    }
  }
  if (orbit) ReadOrbit(*orbit, "camera.orbit", e, &cam->orbit);

  const json* frames = Opt(o, "frames");
  const json* fps = Opt(o, "fps");
  const json* duration = Opt(o, "duration");
  if (frames) {
    int64_t n = 0;
    if (e.Integer(*frames, o.Path("frames"), 1, kMaxFrames, &n)) cam->frames = uint32_t(n);
    if (fps || duration)
      e.Add("camera.frames", "give either frames or fps with duration, not both");
  }
  if (fps) {
    double f = 0;
    if (e.NumberIn(*fps, o.Path("fps"), 0, 1000, true, false, &f)) cam->fps = f;
  }
  if (duration) {
    double d = 0;
    if (e.NumberIn(*duration, o.Path("duration"), 0, 1e6, true, false, &d)) cam->duration = d;
    if (!fps) e.Add("camera.duration", "needs camera.fps (frames per second of the path)");
  }
  // Keyframes span a time (their own, or keyframe k at time k); an orbit has none.
  if (fps && !duration && !frames && cam->keyframes.empty())
    e.Add("camera.fps", "needs camera.duration (seconds) for an orbit");
  o.Finish();
  if (cam->fps && !cam->frames) {
    double duration_s = cam->duration ? *cam->duration : 0;
    if (!cam->duration && cam->keyframes.size() > 1)
      duration_s = cam->keyframes.back().time
                       ? *cam->keyframes.back().time - *cam->keyframes.front().time
                       : double(cam->keyframes.size() - 1);
    if (*cam->fps * duration_s > kMaxFrames)
      e.Add("camera", "fps x duration gives more than " + std::to_string(kMaxFrames) + " frames");
  }
}

void ReadSort(const json& v, JsonErrors& e, SortParams* sort) {
  JsonObject o(v, "sort", &e);
  if (const json* x = Opt(o, "method")) {
    std::string s;
    if (e.Choice(*x, o.Path("method"), {"centroid", "mpvo", "mpvonc", "xmpvo", "brute"}, &s))
      sort->method = ParseSortMethod(s).value();
  }
  if (const json* x = Opt(o, "grid")) {
    if (x->is_string() && x->get<std::string>() == "adaptive") {
      sort->adaptive = true;
    } else if (x->is_string()) {
      e.Add(o.Path("grid"), "expected \"adaptive\" or a number of boxes per side, e.g. 20");
    } else {
      int64_t g = 0;
      if (e.Integer(*x, o.Path("grid"), 1, 4096, &g)) sort->grid = uint32_t(g);
    }
  }
  o.Finish();
}

void ReadRender(const json& v, const std::string& job_dir, const std::string& job_file,
                JsonErrors& e, RenderSpec* r) {
  JsonObject o(v, "render", &e);
  if (const json* x = Opt(o, "size")) ReadSize(*x, o.Path("size"), e, &r->width, &r->height);
  if (const json* x = Opt(o, "fov")) {
    std::optional<double> f;
    ReadFov(*x, o.Path("fov"), e, &f);
    if (f) r->fov_deg = *f;
  }
  if (const json* x = Opt(o, "transfer_function")) {
    const std::string path = o.Path("transfer_function");
    // Inline: the parser names `source`, which e.Add names again.
    const std::string source = job_file + ": " + path;
    auto parse_inline = [&](const json& tf_json) {
      Result<TransferFunctionSpec> tf = ParseTransferFunction(tf_json.dump(), source);
      if (tf.ok())
        r->transfer = tf.value();
      else if (tf.message().rfind(source + ": ", 0) == 0)
        e.Add(path, tf.message().substr(source.size() + 2));
      else
        e.Add(path, tf.message());
    };
    if (x->is_string() && IsColormapName(x->get<std::string>())) {
      parse_inline(json{{"colormap", x->get<std::string>()}});
    } else if (x->is_string()) {
      r->transfer_file = x->get<std::string>();
      r->transfer_file_resolved = ResolveInputPath(job_dir, r->transfer_file);
      std::error_code ec;
      if (!fs::exists(r->transfer_file_resolved, ec)) {
        e.Add(path, "no such file: " + r->transfer_file_resolved +
                        " (relative paths are taken from the job file's folder)");
      } else {
        Result<TransferFunctionSpec> tf = LoadTransferFunction(r->transfer_file_resolved);
        if (tf.ok())
          r->transfer = tf.value();
        else
          e.Add(path, tf.message());
      }
    } else if (x->is_object()) {
      parse_inline(*x);
    } else {
      e.Add(path,
            "expected an object {\"points\": [[s, r, g, b, a], ...]} or {\"colormap\": NAME, "
            "\"opacity\": PRESET}, a colour-map name, or the name of a JSON file holding one");
    }
  }
  if (const json* x = Opt(o, "background")) {
    const std::string path = o.Path("background");
    if (!x->is_array() || (x->size() != 3 && x->size() != 4)) {
      e.Add(path, "expected [r, g, b] or [r, g, b, a], each from 0 to 1 (premultiplied)");
    } else {
      std::vector<double> values(x->size());
      bool good = true;
      for (size_t c = 0; c < x->size(); ++c)
        good = e.NumberIn((*x)[c], JsonElement(path, c), 0, 1, false, false, &values[c]) && good;
      if (good) {
        Result<std::array<float, 4>> bg = MakeBackground(values);  // as xmpvo render's
        if (bg.ok())
          r->background = bg.value();
        else
          e.Add(path, bg.message());
      }
    }
  }
  if (const json* x = Opt(o, "min_transmittance")) {
    double t = 0;
    if (e.NumberIn(*x, o.Path("min_transmittance"), 0, 1, false, true, &t))
      r->min_transmittance = t;
  }
  if (const json* x = Opt(o, "pixel_type")) {
    std::string s;
    if (e.Choice(*x, o.Path("pixel_type"), {"half", "float"}, &s))
      r->pixel_type = s == "float" ? ExrPixelType::kFloat : ExrPixelType::kHalf;
  }
  if (const json* x = Opt(o, "renderer")) {
    std::string s;
    if (e.Choice(*x, o.Path("renderer"), {"splat", "reference", "none"}, &s))
      r->renderer = s == "reference" ? RendererKind::kReference
                    : s == "none"    ? RendererKind::kNone
                                     : RendererKind::kSplat;
  }
  o.Finish();
}

void ReadAudit(const json& v, JsonErrors& e, AuditSpec* a) {
  JsonObject o(v, "audit", &e);
  if (const json* x = Opt(o, "every")) {
    int64_t k = 0;
    if (e.Integer(*x, o.Path("every"), 0, kMaxFrames, &k)) a->every = uint32_t(k);
  }
  if (const json* x = Opt(o, "rays")) {
    if (x->is_string() && (x->get<std::string>() == "pixels" || x->get<std::string>() == "all")) {
      a->rays = 0;
      a->stride = 1;
    } else if (x->is_string()) {
      e.Add(o.Path("rays"),
            "expected \"pixels\" or \"all\" (one ray per pixel), {\"stride\": N} (one ray per "
            "N x N pixels) or a number of rays");
    } else if (x->is_object()) {
      JsonObject so(*x, o.Path("rays"), &e);
      a->rays = 0;
      if (const json* st = Opt(so, "stride")) {
        int64_t k = 0;
        if (e.Integer(*st, so.Path("stride"), 1, 4096, &k)) a->stride = uint32_t(k);
      } else {
        e.Add(o.Path("rays"), "an object here needs \"stride\": N (one ray per N x N pixels)");
      }
      so.Finish();
    } else {
      int64_t n = 0;
      if (e.Integer(*x, o.Path("rays"), 1, 100000000, &n)) a->rays = uint64_t(n);
    }
  }
  if (const json* x = Opt(o, "mode")) {
    if (x->is_string() && x->get<std::string>() == "walk")
      a->mode = AuditMode::kWalk;
    else if (x->is_string() && x->get<std::string>() == "all-hits")
      a->mode = AuditMode::kAllHits;
    else
      e.Add(o.Path("mode"), "expected \"walk\" (default) or \"all-hits\" (the cross-check)");
  }
  if (const json* x = Opt(o, "fail_on_violation"))
    e.Bool(*x, o.Path("fail_on_violation"), &a->fail_on_violation);
  if (const json* x = Opt(o, "compare_reference"))
    e.Bool(*x, o.Path("compare_reference"), &a->compare_reference);
  o.Finish();
}

void ReadOutput(const json& v, JsonErrors& e, OutputSpec* out) {
  JsonObject o(v, "output", &e);
  if (const json* x = Opt(o, "folder")) {
    if (e.String(*x, o.Path("folder"), &out->folder) && out->folder.empty())
      e.Add(o.Path("folder"), "empty: give a folder, e.g. \"out/flythrough\"");
  }
  if (const json* x = Opt(o, "pattern")) {
    std::string why;
    if (e.String(*x, o.Path("pattern"), &out->pattern) && !ValidFramePattern(out->pattern, &why))
      e.Add(o.Path("pattern"), "\"" + out->pattern + "\": " + why);
  }
  if (const json* x = Opt(o, "png")) e.Bool(*x, o.Path("png"), &out->png);
  if (const json* x = Opt(o, "orders")) {
    std::string why;
    if (x->is_boolean()) {
      out->orders = x->get<bool>() ? kDefaultOrders : "";
    } else if (!x->is_string()) {
      e.Add(o.Path("orders"),
            "expected true (order_%04d.npy), false, or a file name pattern such as "
            "\"order_%04d.npy\"");
    } else if (out->orders = x->get<std::string>(); !ValidFramePattern(out->orders, &why, ".npy")) {
      e.Add(o.Path("orders"), "\"" + out->orders + "\": " + why);
    }
  }
  o.Finish();
}

// Keys that are each valid alone but not together.
void CheckOutputs(const JobSpec& job, JsonErrors& e) {
  if (job.writes_images()) return;
  if (!job.writes_orders())
    e.Add("render.renderer",
          "\"none\" renders no image, so the job would write nothing: set output.orders to true "
          "(or a pattern such as \"order_%04d.npy\"), or pick the splat renderer");
  if (job.output.png)
    e.Add("output.png", "needs an image, but render.renderer is \"none\"; set png to false");
  if (job.audit.compare_reference)
    e.Add("audit.compare_reference",
          "compares the rendered image with the reference, but render.renderer is \"none\"; set "
          "compare_reference to false");
}

// Keyframe cameras are checked here (before the mesh loads); interpolated frames later.
void CheckKeyframeCameras(const JobSpec& job, JsonErrors& e) {
  for (size_t k = 0; k < job.camera.keyframes.size(); ++k) {
    const KeyframeSpec& key = job.camera.keyframes[k];
    if (key.eye == key.target || !key.eye_in_range) continue;  // reported already
    Camera c;
    c.eye = key.eye, c.target = key.target, c.up = key.up;
    c.width = job.render.width, c.height = job.render.height;
    CameraFrame f;
    if (!MakeCameraFrame(c, f))
      e.Add(JsonElement("camera.keyframes", k) + ".up",
            "parallel to the view direction (target - eye); give another up");
  }
}

ordered_json VecJson(const Vec3& v) { return ordered_json::array({v[0], v[1], v[2]}); }

// The shortest decimal that reads back as `f`, as a double: 0.1f prints as 0.1, not as
// 0.10000000149011612 (the job reads it back into the same float either way).
double ShortestDouble(float f) {
  char buf[32];
  auto [end, ec] = std::to_chars(buf, buf + sizeof buf, f);
  if (ec != std::errc()) return f;
  *end = 0;
  return std::strtod(buf, nullptr);
}

}  // namespace

bool ValidFramePattern(const std::string& pattern, std::string* why, const std::string& extension) {
  int conversions = 0;
  for (size_t i = 0; i < pattern.size(); ++i) {
    if (pattern[i] != '%') continue;
    if (i + 1 < pattern.size() && pattern[i + 1] == '%') {
      ++i;
      continue;
    }
    size_t j = i + 1;
    if (j < pattern.size() && pattern[j] == '0') {
      ++j;
      if (j < pattern.size() && pattern[j] >= '1' && pattern[j] <= '9') ++j;
    } else if (j < pattern.size() && pattern[j] >= '1' && pattern[j] <= '9') {
      ++j;
    }
    if (j >= pattern.size() || pattern[j] != 'd') {
      *why = "'%' must start %d, %0Nd (N from 1 to 9) or %% (a literal %)";
      return false;
    }
    ++conversions;
    i = j;
  }
  if (conversions != 1) {
    *why = "needs exactly one frame number conversion such as %04d";
    return false;
  }
  if (pattern.find('/') != std::string::npos || pattern.find('\\') != std::string::npos) {
    *why = "a file name, not a path: set output.folder for the folder";
    return false;
  }
  if (pattern.size() <= extension.size() ||
      pattern.compare(pattern.size() - extension.size(), extension.size(), extension) != 0) {
    *why = "must end in " + extension;
    return false;
  }
  return true;
}

std::string FormatFramePattern(const std::string& pattern, uint32_t index) {
  std::string out;
  for (size_t i = 0; i < pattern.size(); ++i) {
    if (pattern[i] != '%') {
      out += pattern[i];
      continue;
    }
    if (pattern[i + 1] == '%') {
      out += '%';
      ++i;
      continue;
    }
    size_t j = i + 1;
    int width = 0;
    bool zero = false;
    if (pattern[j] == '0') zero = true, ++j;
    if (pattern[j] >= '1' && pattern[j] <= '9') width = pattern[j] - '0', ++j;
    std::string digits = std::to_string(index);
    if (int(digits.size()) < width)
      digits = std::string(size_t(width) - digits.size(), zero ? '0' : ' ') + digits;
    out += digits;
    i = j;  // at the 'd'
  }
  return out;
}

std::string JobSpec::FrameFileName(uint32_t index) const {
  return FormatFramePattern(output.pattern, index);
}

std::string JobSpec::FramePath(uint32_t index) const {
  return (fs::path(output.resolved) / FrameFileName(index)).string();
}

std::string JobSpec::OrderFileName(uint32_t index) const {
  return writes_orders() ? FormatFramePattern(output.orders, index) : "";
}

std::string JobSpec::OrderPath(uint32_t index) const {
  return writes_orders() ? (fs::path(output.resolved) / OrderFileName(index)).string() : "";
}

Result<JobSpec> ParseJob(const json& v, const std::string& job_file) {
  JobSpec job;
  job.job_file = job_file;
  job.job_dir = fs::path(job_file).parent_path().string();
  JsonErrors e(job_file);
  JsonObject o(v, "", &e);
  if (!o.valid()) return e.status();
  if (const json* x = Opt(o, "$schema")) {
    std::string ignored;
    e.String(*x, "$schema", &ignored);
  }
  if (const json* x = Opt(o, "description")) e.String(*x, "description", &job.description);
  if (const json* x = Opt(o, "mesh"))
    ReadMesh(*x, job.job_dir, e, &job.mesh);
  else
    e.Add("mesh", "missing: the one key without a default, e.g. \"mesh\": \"builtin:cheese\"");
  if (const json* x = Opt(o, "camera")) ReadCamera(*x, e, &job.camera);
  if (const json* x = Opt(o, "sort")) ReadSort(*x, e, &job.sort);
  if (const json* x = Opt(o, "render")) ReadRender(*x, job.job_dir, job_file, e, &job.render);
  if (const json* x = Opt(o, "audit")) ReadAudit(*x, e, &job.audit);
  if (const json* x = Opt(o, "output")) ReadOutput(*x, e, &job.output);
  if (const json* x = Opt(o, "threads")) {
    int64_t t = 0;
    if (e.Integer(*x, "threads", 0, 4096, &t)) job.threads = uint32_t(t);
  }
  if (const json* x = Opt(o, "frames_in_flight")) {
    int64_t t = 0;
    if (e.Integer(*x, "frames_in_flight", 0, 1024, &t)) job.frames_in_flight = uint32_t(t);
  }
  o.Finish();
  if (!e.ok()) return e.status();
  CheckKeyframeCameras(job, e);
  CheckOutputs(job, e);
  if (!e.ok()) return e.status();

  SetOutputFolder(&job, job.output.folder.empty() ? "out/" + fs::path(job_file).stem().string()
                                                  : job.output.folder);
  return job;
}

void SetOutputFolder(JobSpec* job, const std::string& folder) {
  job->output.folder = folder;
  std::error_code ec;
  fs::path abs = fs::absolute(folder, ec);
  job->output.resolved = (ec ? fs::path(folder) : abs).lexically_normal().string();
  if (job->output.resolved.size() > 1 && job->output.resolved.back() == '/')
    job->output.resolved.pop_back();
}

Result<JobSpec> ParseJobText(const std::string& text, const std::string& job_file) {
  Result<json> j = ParseJsonText(text, job_file);
  if (!j.ok()) return j.status();
  return ParseJob(j.value(), job_file);
}

Result<JobSpec> LoadJobFile(const std::string& job_file) {
  std::error_code ec;
  if (!fs::exists(job_file, ec))
    return Status::Error(job_file + ": no such job file (see configs/ for examples)");
  Result<std::string> bytes = ReadFileBytes(job_file);
  if (!bytes.ok()) return bytes.status();
  return ParseJobText(bytes.value(), job_file);
}

Result<RenderInputs> ResolveAgainstMesh(const TetMesh& mesh, JobSpec* job) {
  RenderInputs in;
  Result<ScalarSource> scalar = ResolveScalar(mesh, job->mesh.field, job->mesh.cell_data);
  if (!scalar.ok())
    return Status::Error(job->job_file + ": " +
                         (job->mesh.cell_data && job->mesh.field.empty() ? "mesh.cell_data: "
                                                                         : "mesh.field: ") +
                         scalar.message());
  in.scalar = std::move(scalar).value();
  job->mesh.field = in.scalar.name;

  const double diagonal = BoundingDiagonal(mesh);
  Result<TransferFunction> tf =
      TransferFunction::Create(job->render.transfer, in.scalar.lo, in.scalar.hi, diagonal);
  if (!tf.ok()) return Status::Error(job->job_file + ": render.transfer_function: " + tf.message());
  in.transfer = std::move(tf).value();
  if (!job->render.transfer.range && !job->render.transfer.absolute)
    job->render.transfer.range = std::array<double, 2>{in.transfer.lo(), in.transfer.hi()};
  if (!job->render.transfer.unit_length)
    job->render.transfer.unit_length = in.transfer.unit_length();

  if (job->camera.keyframes.empty()) {
    OrbitSpec& orbit = job->camera.orbit;
    const BoundingBox box = VertexBounds(mesh);
    if (!orbit.centre) orbit.centre = Scale(Add(box.lo, box.hi), 0.5);
    if (!orbit.radius) orbit.radius = diagonal > 0 ? 1.3 * diagonal : 1.0;
  }
  for (uint32_t i = 0, n = job->num_frames(); i < n; ++i) {
    const Camera c =
        CameraAt(job->camera, i, job->render.fov_deg, job->render.width, job->render.height);
    for (int k = 0; k < 3; ++k)
      if (!InExactRange(c.eye[k]))
        return Status::Error(job->job_file + ": " +
                             (job->camera.keyframes.empty() ? "camera.orbit" : "camera.keyframes") +
                             ": frame " + std::to_string(i) + " (" +
                             DescribePathPosition(job->camera, i) + "): eye " + "xyz"[k] + " = " +
                             FormatCoordinate(c.eye[k]) + " " + ExactRangeProblem(c.eye[k]));
    // MakeCameraFrame accepts a zero up vector (0 < 1e-12 * 0 fails), so test it here.
    CameraFrame f;
    if (Length(c.up) > 0 && MakeCameraFrame(c, f)) continue;
    const std::string where = DescribePathPosition(job->camera, i);
    const std::string key = job->camera.keyframes.empty() ? "camera.orbit" : "camera.keyframes";
    if (Length(Sub(c.target, c.eye)) == 0)
      return Status::Error(job->job_file + ": " + key + ": frame " + std::to_string(i) + " (" +
                           where + ") has its eye on its target; move the target or the path");
    return Status::Error(job->job_file + ": " + key + ": frame " + std::to_string(i) + " (" +
                         where +
                         ") has up parallel to its view direction; change up there or add a "
                         "keyframe");
  }
  return in;
}

ordered_json ResolvedJobJson(const JobSpec& job) {
  ordered_json j;
  j["description"] = job.description;
  j["mesh"] = {
      {"path", job.mesh.resolved}, {"field", job.mesh.field}, {"reorder", job.mesh.reorder}};
  if (job.mesh.cell_data) j["mesh"]["cell_data"] = CellDataModeName(*job.mesh.cell_data);

  const CameraPathSpec& cam = job.camera;
  ordered_json c;
  c["interpolation"] = cam.interpolation == Interpolation::kLinear ? "linear" : "catmull-rom";
  if (!cam.keyframes.empty()) {
    ordered_json keys = ordered_json::array();
    for (size_t k = 0; k < cam.keyframes.size(); ++k) {
      const KeyframeSpec& key = cam.keyframes[k];
      keys.push_back({{"eye", VecJson(key.eye)},
                      {"target", VecJson(key.target)},
                      {"up", VecJson(key.up)},
                      {"fov", key.fov_deg ? *key.fov_deg : job.render.fov_deg},
                      {"time", key.time ? *key.time : double(k)}});
    }
    c["keyframes"] = keys;
  } else {
    const OrbitSpec& o = cam.orbit;
    ordered_json orbit;
    if (o.centre) orbit["centre"] = VecJson(*o.centre);
    if (o.radius) orbit["radius"] = *o.radius;
    orbit["elevation"] = o.elevation_deg;
    orbit["turns"] = o.turns;
    orbit["start"] = o.start_deg;
    if (o.target || o.centre) orbit["target"] = VecJson(o.target ? *o.target : *o.centre);
    orbit["up"] = VecJson(o.up);
    orbit["fov"] = o.fov_deg ? *o.fov_deg : job.render.fov_deg;
    c["orbit"] = orbit;
  }
  // Either the frame count or fps with duration (the keys exclude each other).
  if (cam.fps && !cam.frames) {
    c["fps"] = *cam.fps;
    if (cam.duration) c["duration"] = *cam.duration;
  } else {
    c["frames"] = job.num_frames();
  }
  j["camera"] = c;

  j["sort"] = {
      {"method", SortMethodName(job.sort.method)},
      {"grid", job.sort.adaptive ? ordered_json("adaptive") : ordered_json(job.sort.grid)}};

  const RenderSpec& r = job.render;
  ordered_json tf;
  ordered_json points = ordered_json::array();
  for (const TfPoint& p : r.transfer.points)
    points.push_back({p.s, ShortestDouble(p.rgba[0]), ShortestDouble(p.rgba[1]),
                      ShortestDouble(p.rgba[2]), ShortestDouble(p.rgba[3])});
  tf["points"] = points;
  tf["absolute"] = r.transfer.absolute;
  if (r.transfer.range)
    tf["range"] = ordered_json::array({(*r.transfer.range)[0], (*r.transfer.range)[1]});
  if (r.transfer.unit_length) tf["unit_length"] = *r.transfer.unit_length;
  j["render"] = {{"size", {r.width, r.height}},
                 {"fov", r.fov_deg},
                 {"transfer_function", tf},
                 {"background",
                  {ShortestDouble(r.background[0]), ShortestDouble(r.background[1]),
                   ShortestDouble(r.background[2]), ShortestDouble(r.background[3])}},
                 {"min_transmittance", r.min_transmittance},
                 {"pixel_type", r.pixel_type == ExrPixelType::kFloat ? "float" : "half"},
                 {"renderer", r.renderer == RendererKind::kReference ? "reference"
                              : r.renderer == RendererKind::kNone    ? "none"
                                                                     : "splat"}};

  j["audit"] = {{"every", job.audit.every},
                {"rays", job.audit.rays         ? ordered_json(job.audit.rays)
                         : job.audit.stride > 1 ? ordered_json({{"stride", job.audit.stride}})
                                                : ordered_json("pixels")},
                {"fail_on_violation", job.audit.fail_on_violation},
                {"compare_reference", job.audit.compare_reference}};
  // Written only when not the default, so that older jobs keep their hash.
  if (job.audit.mode == AuditMode::kAllHits) j["audit"]["mode"] = "all-hits";
  j["output"] = {
      {"folder", job.output.resolved},
      {"pattern", job.output.pattern},
      {"png", job.output.png},
      {"orders", job.writes_orders() ? ordered_json(job.output.orders) : ordered_json(false)}};
  j["threads"] = job.threads;
  j["frames_in_flight"] = job.frames_in_flight;
  return j;
}

std::string JobHash(const JobSpec& job, const TetMesh& mesh, const std::vector<float>& scalar) {
  ordered_json j = ResolvedJobJson(job);
  j.erase("description");
  j.erase("output");
  j.erase("threads");
  j.erase("frames_in_flight");
  j["mesh"].erase("path");
  j["audit"].erase("fail_on_violation");
  j["audit"].erase("mode");  // both modes give the same verdicts
  const std::string text = j.dump();
  uint64_t h = Fnv1a(text.data(), text.size());
  h = Fnv1a(mesh.positions.data(), mesh.positions.size() * sizeof(double), h);
  h = Fnv1a(mesh.tet_vertex.data(), mesh.tet_vertex.size() * sizeof(uint32_t), h);
  h = Fnv1a(scalar.data(), scalar.size() * sizeof(float), h);
  return HashHex(h);
}

}  // namespace xmpvo
