// SPDX-License-Identifier: Apache-2.0
#include "jobs/bench/stability_suite.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <memory>
#include <optional>
#include <sstream>

#include "engine/audit/order_audit.h"
#include "engine/audit/point_location.h"
#include "engine/geometry/predicates.h"
#include "engine/io/mesh_io.h"
#include "engine/mesh/topology.h"
#include "engine/sort/visibility_sorter.h"
#include "engine/util/timer.h"

namespace xmpvo {
namespace {

// How a case's view is made from its mesh.
enum class ViewKind : uint8_t {
  kCameraFrom,        // camera at `eye`, aimed at `target` (default: the bounding-box centre)
  kSphereAt,          // sort for every ray from `eye`, audit with sphere rays
  kOutside,           // camera 1.5 diagonals from the centre, off every axis
  kFarAway,           // camera kFarDiagonals diagonals away, narrow enough to frame the mesh
  kVoidNearFacet,     // sphere rays from just off a non-hull boundary facet, in a void
  kOnVoidFacetPlane,  // sphere rays from a void point exactly on a non-hull facet's plane
  kCentreSphere,      // sphere rays from the bounding-box centre, which must be in no cell
};

// Far enough to be near-orthographic (the frame spans ~0.06 degrees). The audit judges
// fewer rays the farther the eye: its edge and plane tests are relative to the
// eye-relative coordinates, so more rays fall within the rounding margin and count as
// ambiguous (few at this distance, a large share beyond it: docs/design-notes.md), and its
// float Embree candidates break down near 1e9.
constexpr double kFarDiagonals = 1000;

struct CaseDef {
  StabilityCase info;
  ViewKind kind;
  Vec3 eye{0, 0, 0};
  std::optional<Vec3> target;
  Vec3 up{0, 0, 1};

  CaseDef(StabilityCase i, ViewKind k, Vec3 e = {0, 0, 0}, std::optional<Vec3> t = std::nullopt,
          Vec3 u = {0, 0, 1})
      : info(std::move(i)), kind(k), eye(e), target(t), up(u) {}
};

const std::vector<CaseDef>& CaseDefs() {
  using E = CaseExpectation;
  const std::string box = "builtin:box,cells=6000";  // 10 x 10 x 10 unit cubes, [0, 10]^3
  const std::string cheese = "builtin:cheese,cells=20000";
  static const std::vector<CaseDef> defs = {
      {{"box-face-planes", box, false, "eye outside on grid planes y = 3 and z = 7", E::kExact},
       ViewKind::kCameraFrom,
       {23, 3, 7}},
      {{"box-interior-vertex", box, false, "eye on an interior vertex, every ray", E::kExact},
       ViewKind::kSphereAt,
       {4, 6, 3}},
      {{"box-hull-corner", box, false, "eye on a corner vertex of the hull", E::kExact},
       ViewKind::kSphereAt,
       {10, 10, 10}},
      {{"box-hull-face", box, false, "eye on a hull face, in its facets' plane", E::kExact},
       ViewKind::kSphereAt,
       {5.5, 0, 4.25}},
      {{"box-inside-cell", box, false, "eye inside a cell, every ray", E::kExact},
       ViewKind::kSphereAt,
       {4.3, 5.6, 2.2}},
      {{"cheese-outside", cheese, false, "8 closed cavities, camera outside", E::kExact},
       ViewKind::kOutside},
      {{"cheese-in-cavity", cheese, false, "eye in a cavity, every ray", E::kExact},
       ViewKind::kVoidNearFacet},
      {{"cheese-cavity-facet-plane", cheese, false,
        "eye in a cavity, exactly on the plane of a wall facet", E::kExact},
       ViewKind::kOnVoidFacetPlane},
      {{"cheese-far-away", cheese, false, "eye 1000 diagonals away (near-orthographic)", E::kExact},
       ViewKind::kFarAway},
      {{"slivers-outside", "builtin:slivers,cells=1500", false,
        "slivers and needles (flat=1e-3), camera outside", E::kExact},
       ViewKind::kOutside},
      {{"slivers-near-facet", "builtin:slivers,cells=1500,flat=1e-5", false,
        "flat=1e-5; eye just off a sliver's facet, every ray", E::kExact},
       ViewKind::kVoidNearFacet},
      {{"rings-offset-1e6", "builtin:rings,cells=5000,offset=1e6", false,
        "interlocked rings moved to 1e6 (non-integer coordinates)", E::kExact},
       ViewKind::kOutside},
      {{"cheese-scale-1e-6", cheese + ",scale=1e-6", false, "cheese scaled to a 3e-5 box",
        E::kExact},
       ViewKind::kOutside},
      {{"cheese-degenerate-cells", cheese + ",degenerate=40", false,
        "40 zero-volume cells added (left out of sorting)", E::kExact},
       ViewKind::kOutside},
      {{"torus-mixed-orientation", "torus.vtk", true,
        "real mesh, about half its tets inverted in the file", E::kExact},
       ViewKind::kOutside},
      {{"torus-hole", "torus.vtk", true, "eye in the torus's hole, every ray", E::kExact},
       ViewKind::kCentreSphere},
      {{"box-duplicate-vertices", box + ",duplicate=unused", false,
        "every vertex stored twice, the copies unused", E::kExact},
       ViewKind::kCameraFrom,
       {23, 3, 7}},
      {{"cheese-crack", cheese + ",duplicate=crack", false,
        "duplicated vertices crack the mesh (coincident facets)", E::kExactOrReported},
       ViewKind::kOutside},
      {{"cycle", "builtin:cycle", false, "three cells in a visibility cycle, seen from above",
        E::kReported},
       ViewKind::kCameraFrom,
       {0, 0, 10},
       Vec3{0, 0, 0},
       {0, 1, 0}},
      {{"intersecting", "builtin:intersecting", false,
        "two cells that pass through each other (corrupt data; rays through the overlap are "
        "ambiguous to the audit)",
        E::kReported},
       ViewKind::kCameraFrom,
       {0, 0, 10},
       Vec3{0, 0, 0},
       {0, 1, 0}},
  };
  return defs;
}

std::string Num(double x) {
  char b[40];
  std::snprintf(b, sizeof b, "%.10g", x);
  return b;
}

std::string VecText(const Vec3& v) {
  char b[128];
  std::snprintf(b, sizeof b, "(%.10g, %.10g, %.10g)", v[0], v[1], v[2]);
  return b;
}

// A loaded mesh with what every case on it needs.
struct CaseMesh {
  TetMesh mesh;
  Topology topo;
  std::unique_ptr<OrderAudit> audit;
  Vec3 lo{0, 0, 0}, hi{0, 0, 0};
  Vec3 Centre() const { return Scale(Add(lo, hi), 0.5); }
  double Diagonal() const { return Length(Sub(hi, lo)); }
  bool InBox(const Vec3& p) const {
    for (int k = 0; k < 3; ++k)
      if (!(p[k] > lo[k] && p[k] < hi[k])) return false;
    return true;
  }
};

Result<std::unique_ptr<CaseMesh>> LoadCaseMesh(const std::string& spec) {
  Result<TetMesh> mesh = LoadMesh(spec);
  if (!mesh.ok()) return mesh.status();
  auto m = std::make_unique<CaseMesh>();
  m->mesh = std::move(mesh.value());
  Result<Topology> topo = BuildTopology(m->mesh);
  if (!topo.ok()) return topo.status();
  m->topo = std::move(topo.value());
  Result<OrderAudit> audit = OrderAudit::Create(m->mesh);
  if (!audit.ok()) return audit.status();
  m->audit = std::make_unique<OrderAudit>(std::move(audit.value()));
  const double inf = std::numeric_limits<double>::infinity();
  m->lo = {inf, inf, inf};
  m->hi = {-inf, -inf, -inf};
  // Only vertices of tets count (duplicate=unused and degenerate cells add others).
  for (uint32_t v : m->mesh.tet_vertex)
    for (int k = 0; k < 3; ++k) {
      m->lo[k] = std::min(m->lo[k], m->mesh.position(v)[k]);
      m->hi[k] = std::max(m->hi[k], m->mesh.position(v)[k]);
    }
  return m;
}

Vec3 P(const TetMesh& mesh, uint32_t v) {
  return {mesh.position(v)[0], mesh.position(v)[1], mesh.position(v)[2]};
}

std::vector<uint32_t> NonHullFacets(const Topology& topo) {
  std::vector<uint32_t> out;
  for (uint32_t i = 0; i < topo.num_boundary_facets(); ++i)
    if (!topo.boundary_on_hull[i]) out.push_back(topo.boundary_facets[i]);
  return out;
}

// A camera at `eye` aimed at `target` with a field of view that holds the bounding sphere.
Camera AimedCamera(const CaseMesh& m, const Vec3& eye, const Vec3& target, const Vec3& up,
                   uint32_t width, uint32_t height) {
  Camera c;
  c.eye = eye;
  c.target = target;
  c.up = up;
  const double dist = Length(Sub(m.Centre(), eye)), radius = 0.5 * m.Diagonal();
  c.fov_deg =
      dist > 1.05 * radius ? std::min(120.0, 2.2 * std::asin(radius / dist) * 180 / M_PI) : 90.0;
  c.width = width;
  c.height = height;
  return c;
}

struct CaseView {
  View view;
  AuditRays rays;
  std::string text;
};

// The view of `def` on `m`, or an error saying why none could be made.
Result<CaseView> MakeView(const CaseDef& def, const CaseMesh& m, const StabilityOptions& o) {
  CaseView v;
  auto camera_view = [&](const Vec3& eye, const Vec3& target, const Vec3& up) {
    Camera c = AimedCamera(m, eye, target, up, o.width, o.height);
    v.view.eye = eye;
    v.view.camera = c;
    v.rays = AuditRays::ForCamera(c);
    v.text = "eye " + VecText(eye) + ", " + std::to_string(o.width) + "x" +
             std::to_string(o.height) + " camera to " + VecText(target) + ", fov " +
             Num(std::round(c.fov_deg * 1e4) / 1e4);
  };
  auto sphere_view = [&](const Vec3& eye) {
    v.view.eye = eye;
    v.rays = AuditRays::Sphere(eye, o.sphere_rays);
    v.text =
        "eye " + VecText(eye) + ", no camera, " + std::to_string(o.sphere_rays) + " sphere rays";
  };
  const double diag = m.Diagonal();
  switch (def.kind) {
    case ViewKind::kCameraFrom:
      camera_view(def.eye, def.target.value_or(m.Centre()), def.up);
      return v;
    case ViewKind::kSphereAt:
      sphere_view(def.eye);
      return v;
    case ViewKind::kOutside:
    case ViewKind::kFarAway: {
      const double dist = def.kind == ViewKind::kOutside ? 1.5 * diag : kFarDiagonals * diag;
      const Vec3 eye = Add(m.Centre(), Scale(Normalize(Vec3{0.8, -0.55, 0.45}), dist));
      camera_view(eye, m.Centre(), {0, 0, 1});
      return v;
    }
    case ViewKind::kCentreSphere: {
      if (!LocatePoint(m.mesh, m.Centre()).empty())
        return Status::Error("the bounding-box centre " + VecText(m.Centre()) + " is in a cell");
      sphere_view(m.Centre());
      return v;
    }
    case ViewKind::kVoidNearFacet: {
      // Just off a non-hull facet's centroid along its outward normal, into the void.
      for (uint32_t f : NonHullFacets(m.topo)) {
        const auto q = FacetVertices(m.mesh, f);
        const Vec3 a = P(m.mesh, q[0]), b = P(m.mesh, q[1]), c = P(m.mesh, q[2]);
        const Vec3 n = Cross(Sub(b, a), Sub(c, a));
        const double edge = std::min({Length(Sub(b, a)), Length(Sub(c, b)), Length(Sub(a, c))});
        const Vec3 centroid = Scale(Add(a, Add(b, c)), 1.0 / 3);
        const Vec3 eye = Add(centroid, Scale(Normalize(n), 0.01 * edge));
        if (m.InBox(eye) && LocatePoint(m.mesh, eye).empty()) {
          sphere_view(eye);
          v.text += ", 0.01 edge off the facet of tet " + std::to_string(m.mesh.tet_input[f >> 2]);
          return v;
        }
      }
      return Status::Error("no void point next to a non-hull facet inside the bounding box");
    }
    case ViewKind::kOnVoidFacetPlane: {
      // a + s (b - a) + t (c - a) with dyadic s, t outside the triangle: exact for the
      // small integer coordinates of the grid scenes, and checked exactly anyway.
      static constexpr double kSt[][2] = {{-0.25, 0.5}, {0.5, -0.25}, {0.625, 0.625},
                                          {-0.5, 0.25}, {0.25, -0.5}, {0.75, 0.5}};
      for (uint32_t f : NonHullFacets(m.topo)) {
        const auto q = FacetVertices(m.mesh, f);
        const Vec3 a = P(m.mesh, q[0]), b = P(m.mesh, q[1]), c = P(m.mesh, q[2]);
        for (const auto& st : kSt) {
          const Vec3 eye = Add(a, Add(Scale(Sub(b, a), st[0]), Scale(Sub(c, a), st[1])));
          if (Orient3d(a.data(), b.data(), c.data(), eye.data()) != 0) continue;
          if (!m.InBox(eye) || !LocatePoint(m.mesh, eye).empty()) continue;
          sphere_view(eye);
          v.text +=
              ", in the plane of the facet of tet " + std::to_string(m.mesh.tet_input[f >> 2]);
          return v;
        }
      }
      return Status::Error("no void point exactly on the plane of a non-hull facet");
    }
  }
  return Status::Error("unknown view kind");
}

StabilityVerdict Classify(const MethodOutcome& o) {
  if (o.cycles > 0 || o.undecided_pairs > 0) return StabilityVerdict::kReported;
  return o.violating_rays == 0 ? StabilityVerdict::kExact : StabilityVerdict::kFailed;
}

std::string Plural(uint64_t n, const char* what) {
  return std::to_string(n) + " " + what + (n == 1 ? "" : "s");
}

}  // namespace

const std::vector<StabilityCase>& StabilityCases() {
  static const std::vector<StabilityCase> cases = [] {
    std::vector<StabilityCase> out;
    for (const CaseDef& d : CaseDefs()) out.push_back(d.info);
    return out;
  }();
  return cases;
}

Status ValidateStabilityOptions(const StabilityOptions& options) {
  for (const std::string& name : options.cases) {
    bool known = false;
    for (const StabilityCase& c : StabilityCases()) known = known || c.name == name;
    if (!known) {
      std::string list;
      for (const StabilityCase& c : StabilityCases()) list += (list.empty() ? "" : ", ") + c.name;
      return Status::Error("unknown stability case '" + name + "' (cases: " + list + ")");
    }
  }
  for (const BenchMethod& m : options.methods)
    if (m.vtk)
      return Status::Error("method 'vtk' is for the trade-off bench, not the stability suite");
  if (options.methods.empty()) return Status::Error("no methods to run");
  if (options.width == 0 || options.height == 0 || options.sphere_rays == 0)
    return Status::Error("image size and sphere rays must be positive");
  return Status::Ok();
}

std::string MethodOutcome::Text() const {
  switch (verdict) {
    case StabilityVerdict::kExact:
      return "exact";
    case StabilityVerdict::kFailed:
      return "failed (" + Plural(violating_rays, "violating ray") + ")";
    case StabilityVerdict::kSkipped:
      return "skipped (" + skipped_why + ")";
    case StabilityVerdict::kReported: {
      std::string what;
      if (cycles > 0) what = "cycle, " + Plural(cycle_cells, "cell");
      if (undecided_pairs > 0)
        what += std::string(what.empty() ? "" : "; ") + "bad data, " +
                Plural(undecided_pairs, "undecided pair");
      return "reported (" + what + "; " + Plural(violating_rays, "violating ray") + ")";
    }
  }
  return "?";
}

Result<StabilityReport> RunStabilitySuite(const StabilityOptions& options) {
  if (Status s = ValidateStabilityOptions(options); !s.ok()) return s;
  Timer total;
  StabilityReport report;
  for (const BenchMethod& m : options.methods) report.methods.push_back(m.label);
  std::string loaded_spec;
  std::unique_ptr<CaseMesh> loaded;
  Status load_error;
  for (const CaseDef& def : CaseDefs()) {
    if (!options.cases.empty() &&
        std::find(options.cases.begin(), options.cases.end(), def.info.name) == options.cases.end())
      continue;
    Timer case_timer;
    StabilityCaseResult result;
    result.info = def.info;
    const std::string spec =
        def.info.shared_mesh
            ? (std::filesystem::path(options.shared_meshes) / def.info.mesh).string()
            : def.info.mesh;
    result.mesh_source = spec;
    if (spec != loaded_spec) {  // cases on one mesh are listed together: load it once
      loaded_spec = spec;
      loaded.reset();
      load_error = Status::Ok();
      Result<std::unique_ptr<CaseMesh>> m = LoadCaseMesh(spec);
      if (m.ok())
        loaded = std::move(m.value());
      else
        load_error = m.status();
    }
    if (!loaded) {
      result.error = load_error.message();
      report.cases.push_back(std::move(result));
      continue;
    }
    const CaseMesh& m = *loaded;
    result.cells = m.mesh.num_tets();
    result.degenerate_cells = uint32_t(m.mesh.degenerate_cells.size());
    result.reoriented_cells = m.mesh.reoriented_cells;
    result.nonhull_facets = m.topo.num_boundary_facets() - m.topo.num_hull_facets;
    Result<CaseView> view = MakeView(def, m, options);
    if (!view.ok()) {
      result.error = view.message();
      report.cases.push_back(std::move(result));
      continue;
    }
    result.view = view->text;
    for (const BenchMethod& method : options.methods) {
      MethodOutcome o;
      o.method = method.label;
      o.exact_method = IsExactMethod(method.params.method);
      if (method.params.method == SortMethod::kBrute &&
          result.nonhull_facets > options.brute_limit) {
        o.skipped_why = std::to_string(result.nonhull_facets) + " non-hull facets";
        result.outcomes.push_back(o);
        continue;
      }
      std::unique_ptr<VisibilitySorter> sorter = MakeSorter(m.mesh, m.topo, method.params);
      const SortResult sorted = sorter->Sort(view->view);
      AuditRays rays = view->rays;
      rays.mode = options.audit_mode;
      Result<AuditResult> audit = m.audit->Run(sorted.order, rays);
      if (!audit.ok())
        return Status::Error("stability case " + def.info.name + ", " + method.label +
                             ": audit: " + audit.message());
      o.rays = audit->rays;
      o.rays_hit = audit->rays_hit;
      o.violating_rays = audit->violating_rays;
      o.ambiguous_rays = audit->ambiguous_rays;
      o.cycles = sorted.stats.cycles;
      o.cycle_cells = sorted.stats.cycle_cells;
      o.undecided_pairs = sorted.stats.undecided_pairs;
      o.sort_ms = sorted.stats.sort_ms;
      o.verdict = Classify(o);
      result.outcomes.push_back(o);
    }
    if (options.progress) {
      std::string line;
      for (const MethodOutcome& o : result.outcomes) line += " " + o.method + "=" + o.Text();
      std::fprintf(stderr, "stability: %s (%.1f s):%s\n", def.info.name.c_str(),
                   case_timer.ms() / 1000, line.c_str());
    }
    report.cases.push_back(std::move(result));
  }
  report.total_ms = total.ms();
  return report;
}

std::vector<std::string> StabilityContractViolations(const StabilityReport& report) {
  std::vector<std::string> out;
  for (const StabilityCaseResult& c : report.cases)
    for (const MethodOutcome& o : c.outcomes) {
      if (!o.exact_method || o.verdict == StabilityVerdict::kSkipped) continue;
      const std::string where =
          c.info.name + " (" + c.mesh_source + "; " + c.view + "): " + o.method + " " + o.Text();
      if (o.verdict == StabilityVerdict::kFailed)
        out.push_back(where + ": an exact method was wrong without reporting it");
      else if (c.info.expect == CaseExpectation::kExact && o.verdict != StabilityVerdict::kExact)
        out.push_back(where + ": expected exact on valid, acyclic data");
      else if (c.info.expect == CaseExpectation::kReported &&
               o.verdict != StabilityVerdict::kReported)
        out.push_back(where + ": expected the cycle or bad data to be reported");
    }
  return out;
}

std::string StabilityMarkdown(const StabilityReport& report) {
  std::ostringstream s;
  s << "| case | what |";
  for (const std::string& m : report.methods) s << " " << m << " |";
  s << "\n|---|---|";
  for (size_t i = 0; i < report.methods.size(); ++i) s << "---|";
  s << "\n";
  std::vector<std::string> notes;
  for (const StabilityCaseResult& c : report.cases) {
    s << "| `" << c.info.name << "` | " << c.info.description << " |";
    if (!c.error.empty()) {
      for (size_t i = 0; i < report.methods.size(); ++i) s << " – |";
      s << "\n";
      notes.push_back("`" + c.info.name + "`: not run: " + c.error);
      continue;
    }
    for (const MethodOutcome& o : c.outcomes)
      s << " " << (o.verdict == StabilityVerdict::kFailed ? "**" + o.Text() + "**" : o.Text())
        << " |";
    s << "\n";
    std::string note = "`" + c.info.name + "`: `" + c.mesh_source + "`, " +
                       std::to_string(c.cells) + " cells, " + c.view;
    if (c.degenerate_cells)
      note += "; " + Plural(c.degenerate_cells, "degenerate cell") + " left out by the reader";
    if (c.reoriented_cells)
      note += "; " + Plural(c.reoriented_cells, "inverted tet") + " re-oriented by the reader";
    uint64_t rays = 0, ambiguous = 0;
    for (const MethodOutcome& o : c.outcomes)
      if (o.verdict != StabilityVerdict::kSkipped)
        rays = std::max(rays, o.rays_hit), ambiguous = std::max(ambiguous, o.ambiguous_rays);
    note += "; " + std::to_string(rays) + " rays hit the mesh, up to " + std::to_string(ambiguous) +
            " ambiguous";
    notes.push_back(note);
  }
  s << "\nexact: no audited ray sees cells out of order and the sort reported nothing; "
       "reported: the sort reported a visibility cycle or bad data (facet pairs that touch or "
       "intersect); failed: violating rays, nothing reported. Rays grazing an edge or running "
       "in a face's plane are ambiguous and not judged.\n\n";
  for (const std::string& n : notes) s << "- " << n << "\n";
  return s.str();
}

std::string StabilityCsv(const StabilityReport& report) {
  std::ostringstream s;
  s << "case,mesh,cells,degenerate_cells,reoriented_cells,nonhull_facets,method,verdict,rays,"
       "rays_hit,violating_rays,ambiguous_rays,cycles,cycle_cells,undecided_pairs,sort_ms\n";
  static const char* kVerdict[] = {"exact", "reported", "failed", "skipped"};
  for (const StabilityCaseResult& c : report.cases)
    for (const MethodOutcome& o : c.outcomes)
      s << c.info.name << ",\"" << c.mesh_source << "\"," << c.cells << "," << c.degenerate_cells
        << "," << c.reoriented_cells << "," << c.nonhull_facets << "," << o.method << ","
        << kVerdict[int(o.verdict)] << "," << o.rays << "," << o.rays_hit << "," << o.violating_rays
        << "," << o.ambiguous_rays << "," << o.cycles << "," << o.cycle_cells << ","
        << o.undecided_pairs << "," << Num(o.sort_ms) << "\n";
  return s.str();
}

}  // namespace xmpvo
