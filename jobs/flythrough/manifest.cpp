// SPDX-License-Identifier: Apache-2.0
#include "jobs/flythrough/manifest.h"

#include <algorithm>
#include <map>

#include "engine/io/file_bytes.h"
#include "jobs/flythrough/audit_json.h"
#include "render/json_reader.h"
#include "xmpvo/version.h"

namespace xmpvo {

namespace {

using nlohmann::json;
using nlohmann::ordered_json;

constexpr const char* kVersion = XMPVO_VERSION_STRING;

ordered_json VecJson(const Vec3& v) { return ordered_json::array({v[0], v[1], v[2]}); }

// The members of a record, read with render/json_reader.h's typed getters (each error names
// its JSON path). Required unless read with Optional. Unknown keys are let through: records
// are read back (--resume, merge-manifests, MPI ranks) by versions that may be older than
// the writer, which may have added counters.
class Reader {
 public:
  Reader(const json& j, std::string path, JsonErrors* errors)
      : object_(j, std::move(path), errors), errors_(errors) {}
  const json* Find(const char* key) {
    const json* v = object_.Get(key);
    if (!v && object_.valid()) errors_->Add(object_.Path(key), "missing");
    return v;
  }
  // The member, or nullptr when absent or null.
  const json* Optional(const char* key) {
    const json* v = object_.Get(key);
    return v && !v->is_null() ? v : nullptr;
  }
  std::string Path(const char* key) const { return object_.Path(key); }
  // Get for a key older writers lack: *out keeps its default when absent or null.
  template <class T>
  void GetIfPresent(const char* key, T* out) {
    if (Optional(key)) Get(key, out);
  }
  void Get(const char* key, std::string* out) {
    if (const json* v = Find(key)) errors_->String(*v, Path(key), out);
  }
  void Get(const char* key, bool* out) {
    if (const json* v = Find(key)) errors_->Bool(*v, Path(key), out);
  }
  void Get(const char* key, double* out) {
    if (const json* v = Find(key)) errors_->Number(*v, Path(key), out);
  }
  void Get(const char* key, uint32_t* out) {
    int64_t x = 0;
    if (const json* v = Find(key); v && errors_->Integer(*v, Path(key), 0, UINT32_MAX, &x))
      *out = uint32_t(x);
  }
  void Get(const char* key, uint64_t* out) {
    int64_t x = 0;
    if (const json* v = Find(key); v && errors_->Integer(*v, Path(key), 0, INT64_MAX, &x))
      *out = uint64_t(x);
  }
  void Get(const char* key, std::vector<std::string>* out) {
    const json* v = Find(key);
    if (!v) return;
    if (!v->is_array()) {
      errors_->Add(Path(key), "expected an array of strings");
      return;
    }
    out->resize(v->size());
    for (size_t i = 0; i < v->size(); ++i)
      errors_->String((*v)[i], JsonElement(Path(key), i), &(*out)[i]);
  }
  void Get(const char* key, Vec3* out) {
    if (const json* v = Find(key)) errors_->Vec3(*v, Path(key), out);
  }

 private:
  JsonObject object_;
  JsonErrors* errors_;
};

void ReadFrameRecord(const json& j, const std::string& path, JsonErrors* e, FrameRecord* out) {
  FrameRecord& r = *out;
  Reader in(j, path, e);
  in.Get("index", &r.index);
  in.Get("file", &r.file);
  // Records written before orders existed have no "order".
  if (const json* o = in.Optional("order")) e->String(*o, in.Path("order"), &r.order);
  std::string status;
  if (const json* st = in.Find("status"); st && e->Choice(*st, in.Path("status"),
                                                          {"ok", "failed"}, &status))
    r.ok = status == "ok";
  if (const json* reason = in.Optional("reason"); reason && reason->is_string())
    r.reason = reason->get<std::string>();
  in.Get("resumed", &r.resumed);
  if (const json* rank = in.Optional("rank")) {
    int64_t x = 0;
    if (e->Integer(*rank, in.Path("rank"), 0, UINT32_MAX, &x)) r.rank = uint32_t(x);
  }
  if (const json* c = in.Find("camera")) {
    Reader cam(*c, in.Path("camera"), e);
    cam.Get("eye", &r.camera.eye);
    cam.Get("target", &r.camera.target);
    cam.Get("up", &r.camera.up);
    cam.Get("fov", &r.camera.fov_deg);
    if (const json* size = cam.Find("size")) {
      int64_t w = 0, h = 0;
      if (!size->is_array() || size->size() != 2)
        e->Add(cam.Path("size"), "expected [width, height]");
      else if (e->Integer((*size)[0], JsonElement(cam.Path("size"), 0), 0, UINT32_MAX, &w) &&
               e->Integer((*size)[1], JsonElement(cam.Path("size"), 1), 0, UINT32_MAX, &h))
        r.camera.width = uint32_t(w), r.camera.height = uint32_t(h);
    }
  }
  in.Get("method", &r.method);
  in.Get("sort_ms", &r.sort_ms);
  in.Get("render_ms", &r.render_ms);
  in.Get("write_ms", &r.write_ms);
  in.Get("mpvo_arcs", &r.mpvo_arcs);
  in.Get("boundary_arcs", &r.boundary_arcs);
  in.Get("facet_pairs_tested", &r.facet_pairs_tested);
  // Absent in records written before it was counted per sort.
  in.GetIfPresent("exact_fallbacks", &r.exact_fallbacks);
  in.Get("cycles", &r.cycles);
  in.Get("cycle_cells", &r.cycle_cells);
  in.Get("skipped_cells", &r.skipped_cells);
  in.Get("cell_fragments", &r.cell_fragments);
  in.Get("covered_pixels", &r.covered_pixels);
  // Absent in records written before the compositor reported them.
  in.GetIfPresent("terminated_pixels", &r.terminated_pixels);
  in.GetIfPresent("skipped_fragments", &r.skipped_fragments);
  in.GetIfPresent("empty_cells", &r.empty_cells);
  if (in.Find("audit"); const json* a = in.Optional("audit")) {
    Reader ar(*a, in.Path("audit"), e);
    FrameAudit fa;
    ar.Get("rays", &fa.rays);
    ar.Get("rays_hit", &fa.rays_hit);
    ar.Get("violating_rays", &fa.violating_rays);
    ar.Get("violating_pairs", &fa.violating_pairs);
    ar.Get("ambiguous_rays", &fa.ambiguous_rays);
    ar.Get("missing_cells", &fa.missing_cells);
    ar.Get("audit_ms", &fa.audit_ms);
    // Absent from manifests written before the audit had a stride and modes.
    ar.GetIfPresent("stride", &fa.stride);
    ar.GetIfPresent("mode", &fa.mode);
    ar.GetIfPresent("fallback_rays", &fa.fallback_rays);
    r.audit = fa;
  }
  if (const json* ref = in.Optional("reference")) {
    Reader rr(*ref, in.Path("reference"), e);
    FrameReference fr;
    rr.Get("rmse", &fr.rmse);
    rr.Get("max_abs_error", &fr.max_abs_error);
    rr.Get("reference_ms", &fr.reference_ms);
    r.reference = fr;
  }
}

void ReadRankInfo(const json& j, const std::string& path, JsonErrors* e, RankInfo* out) {
  RankInfo& r = *out;
  Reader in(j, path, e);
  in.Get("rank", &r.rank);
  in.Get("host", &r.host);
  in.Get("threads", &r.threads);
  in.Get("frames", &r.frames);
  in.Get("setup_s", &r.setup_s);
  in.Get("interrupted", &r.interrupted);
}

struct Totals {
  uint32_t frames = 0, ok = 0, failed = 0, rendered = 0, resumed = 0, audited = 0,
           violating_frames = 0, cycle_frames = 0;
  uint64_t violating_rays = 0;
  double sort_ms = 0, render_ms = 0, audit_ms = 0;
};

Totals Sum(const std::vector<FrameRecord>& frames) {
  Totals t;
  for (const FrameRecord& f : frames) {
    ++t.frames;
    f.ok ? ++t.ok : ++t.failed;
    if (f.ok && !f.resumed) ++t.rendered;
    if (f.resumed) ++t.resumed;
    if (f.audit) {
      ++t.audited;
      t.violating_rays += f.audit->violating_rays;
      t.audit_ms += f.audit->audit_ms;
    }
    if (f.violating()) ++t.violating_frames;
    if (f.cycles) ++t.cycle_frames;
    t.sort_ms += f.sort_ms;
    t.render_ms += f.render_ms;
  }
  return t;
}

}  // namespace

ordered_json FrameRecordJson(const FrameRecord& r) {
  ordered_json j;
  j["index"] = r.index;
  j["file"] = r.file;
  j["order"] = r.order.empty() ? ordered_json(nullptr) : ordered_json(r.order);
  j["status"] = r.ok ? "ok" : "failed";
  if (!r.ok) j["reason"] = r.reason;
  j["resumed"] = r.resumed;
  if (r.rank) j["rank"] = *r.rank;
  j["camera"] = {{"eye", VecJson(r.camera.eye)},
                 {"target", VecJson(r.camera.target)},
                 {"up", VecJson(r.camera.up)},
                 {"fov", r.camera.fov_deg},
                 {"size", {r.camera.width, r.camera.height}}};
  j["method"] = r.method;
  j["sort_ms"] = r.sort_ms;
  j["render_ms"] = r.render_ms;
  j["write_ms"] = r.write_ms;
  j["mpvo_arcs"] = r.mpvo_arcs;
  j["boundary_arcs"] = r.boundary_arcs;
  j["facet_pairs_tested"] = r.facet_pairs_tested;
  j["exact_fallbacks"] = r.exact_fallbacks;
  j["cycles"] = r.cycles;
  j["cycle_cells"] = r.cycle_cells;
  j["skipped_cells"] = r.skipped_cells;
  j["cell_fragments"] = r.cell_fragments;
  j["covered_pixels"] = r.covered_pixels;
  j["terminated_pixels"] = r.terminated_pixels;
  j["skipped_fragments"] = r.skipped_fragments;
  j["empty_cells"] = r.empty_cells;
  if (r.audit) {
    const FrameAudit& a = *r.audit;
    ordered_json& aj = j["audit"] = AuditJson(a);
    aj["stride"] = a.stride;
    aj["mode"] = a.mode;
    aj["fallback_rays"] = a.fallback_rays;
  } else {
    j["audit"] = nullptr;
  }
  if (r.reference)
    j["reference"] = {{"rmse", r.reference->rmse},
                      {"max_abs_error", r.reference->max_abs_error},
                      {"reference_ms", r.reference->reference_ms}};
  return j;
}

Result<FrameRecord> FrameRecordFromJson(const json& j, const std::string& source) {
  JsonErrors e(source);
  FrameRecord r;
  ReadFrameRecord(j, "", &e, &r);
  if (!e.ok()) return e.status();
  return r;
}

ordered_json RankInfoJson(const RankInfo& r) {
  return {{"rank", r.rank},     {"host", r.host},       {"threads", r.threads},
          {"frames", r.frames}, {"setup_s", r.setup_s}, {"interrupted", r.interrupted}};
}

Result<RankInfo> RankInfoFromJson(const json& j, const std::string& source) {
  JsonErrors e(source);
  RankInfo r;
  ReadRankInfo(j, "", &e, &r);
  if (!e.ok()) return e.status();
  return r;
}

ordered_json ManifestJson(const Manifest& m) {
  ordered_json j;
  j["xmpvo_version"] = kVersion;
  j["job_file"] = m.job_file;
  j["job_hash"] = m.job_hash;
  j["job"] = m.job;
  j["num_frames"] = m.num_frames;
  if (m.range)
    j["range"] = {{"first", m.range->first}, {"end", m.range->end}, {"step", m.range->step}};
  else
    j["range"] = nullptr;
  if (!m.merged_from.empty()) j["merged_from"] = m.merged_from;
  j["machine"] = {{"host", m.host}, {"cores", m.cores}, {"threads", m.threads}, {"ranks", m.ranks}};
  if (!m.per_rank.empty()) {
    ordered_json per_rank = ordered_json::array();
    for (const RankInfo& r : m.per_rank) per_rank.push_back(RankInfoJson(r));
    j["machine"]["per_rank"] = per_rank;
  }
  j["setup_s"] = m.setup_s;
  j["pipeline_s"] = m.pipeline_s;
  j["interrupted"] = m.interrupted;
  const Totals t = Sum(m.frames);
  std::vector<bool> ok(m.num_frames, false);
  for (const FrameRecord& f : m.frames)
    if (f.ok && f.index < m.num_frames) ok[f.index] = true;
  j["complete"] = std::all_of(ok.begin(), ok.end(), [](bool b) { return b; });
  j["totals"] = {{"frames", t.frames},
                 {"ok", t.ok},
                 {"failed", t.failed},
                 {"rendered", t.rendered},
                 {"resumed", t.resumed},
                 {"audited", t.audited},
                 {"violating_frames", t.violating_frames},
                 {"violating_rays", t.violating_rays},
                 {"cycle_frames", t.cycle_frames},
                 {"sort_ms", t.sort_ms},
                 {"render_ms", t.render_ms},
                 {"audit_ms", t.audit_ms},
                 {"frames_per_second", m.pipeline_s > 0 ? t.rendered / m.pipeline_s : 0.0}};
  ordered_json frames = ordered_json::array();
  for (const FrameRecord& f : m.frames) frames.push_back(FrameRecordJson(f));
  j["frames"] = frames;
  return j;
}

Result<Manifest> ManifestFromJson(const json& j, const std::string& source) {
  Manifest m;
  JsonErrors e(source);
  Reader in(j, "", &e);
  in.Get("job_file", &m.job_file);
  in.Get("job_hash", &m.job_hash);
  if (const json* job = in.Find("job")) m.job = *job;
  in.Get("num_frames", &m.num_frames);
  if (in.Find("range"); const json* r = in.Optional("range")) {
    Reader rr(*r, in.Path("range"), &e);
    FrameRange fr;
    rr.Get("first", &fr.first);
    rr.Get("end", &fr.end);
    rr.Get("step", &fr.step);
    m.range = fr;
  }
  in.GetIfPresent("merged_from", &m.merged_from);
  if (const json* mc = in.Find("machine")) {
    Reader mr(*mc, in.Path("machine"), &e);
    mr.Get("host", &m.host);
    mr.Get("cores", &m.cores);
    mr.Get("threads", &m.threads);
    mr.GetIfPresent("ranks", &m.ranks);
    if (const json* pr = mr.Optional("per_rank")) {
      if (!pr->is_array()) e.Add(mr.Path("per_rank"), "expected an array");
      for (size_t i = 0; pr->is_array() && i < pr->size(); ++i) {
        m.per_rank.emplace_back();
        ReadRankInfo((*pr)[i], JsonElement(mr.Path("per_rank"), i), &e, &m.per_rank.back());
      }
    }
  }
  in.Get("setup_s", &m.setup_s);
  in.Get("pipeline_s", &m.pipeline_s);
  in.Get("interrupted", &m.interrupted);
  if (const json* frames = in.Find("frames")) {
    if (!frames->is_array()) e.Add(in.Path("frames"), "expected an array");
    for (size_t i = 0; frames->is_array() && i < frames->size(); ++i) {
      m.frames.emplace_back();
      ReadFrameRecord((*frames)[i], JsonElement("frames", i), &e, &m.frames.back());
    }
  }
  if (!e.ok())
    return Status::Error(e.status().message() + " (not a manifest written by xmpvo run?)");
  std::sort(m.frames.begin(), m.frames.end(),
            [](const FrameRecord& a, const FrameRecord& b) { return a.index < b.index; });
  return m;
}

Result<Manifest> ReadManifest(const std::string& path) {
  Result<std::string> bytes = ReadFileBytes(path);
  if (!bytes.ok()) return bytes.status();
  Result<json> j = ParseJsonText(bytes.value(), path);
  if (!j.ok()) return j.status();
  return ManifestFromJson(j.value(), path);
}

Status WriteManifest(const std::string& path, const Manifest& m) {
  return WriteFileAtomic(path, ManifestJson(m).dump(2) + "\n");
}

Result<Manifest> MergeManifests(const std::vector<Manifest>& parts,
                                const std::vector<std::string>& sources) {
  XMPVO_CHECK(!parts.empty() && parts.size() == sources.size());
  Manifest out = parts[0];
  out.range.reset();
  out.merged_from = sources;
  out.frames.clear();
  out.setup_s = out.pipeline_s = 0;
  out.interrupted = false;
  std::map<uint32_t, FrameRecord> frames;
  for (size_t p = 0; p < parts.size(); ++p) {
    const Manifest& m = parts[p];
    if (m.job_hash != parts[0].job_hash)
      return Status::Error(sources[p] + ": job hash " + m.job_hash + " differs from " + sources[0] +
                           "'s " + parts[0].job_hash +
                           ": these manifests come from different jobs (or meshes)");
    if (m.num_frames != parts[0].num_frames)
      return Status::Error(sources[p] + ": " + std::to_string(m.num_frames) + " frames, but " +
                           sources[0] + " has " + std::to_string(parts[0].num_frames));
    out.setup_s += m.setup_s;
    out.pipeline_s += m.pipeline_s;
    out.interrupted = out.interrupted || m.interrupted;
    for (const FrameRecord& f : m.frames) {
      auto it = frames.find(f.index);
      if (it == frames.end())
        frames.emplace(f.index, f);
      else if (!it->second.ok && f.ok)
        it->second = f;
    }
  }
  for (auto& [index, f] : frames) out.frames.push_back(f);
  return out;
}

}  // namespace xmpvo
