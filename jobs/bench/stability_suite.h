// SPDX-License-Identifier: Apache-2.0
// The stability suite: viewpoints and meshes where sorting methods break, each method run
// on each case and its order proved right or wrong by the Embree audit (OrderAudit).
//
// A method's outcome on a case is one of
//   exact     no audited ray sees two cells out of order, and the sort reported nothing;
//   reported  the sort said the frame cannot be exact: a visibility cycle (stats.cycles > 0)
//             or bad data (stats.undecided_pairs > 0: facets that touch or intersect where
//             they overlap); the violating rays, if any, are counted too;
//   failed    violating rays and no report: the method was silently wrong.
// The exact methods (xmpvo at any grid, brute) must never fail; on the cases marked
// kExact (acyclic, valid data) they must be exact. Degenerate cells that the reader left
// out of sorting are noted per case, as are re-oriented cells and ambiguous rays (rays
// grazing an edge or running in a face's plane, which the audit does not judge).
//
// The cases (StabilityCases() lists them with their meshes and views):
//  * builtin:box with integer eyes: outside on grid planes, on an interior vertex, on a hull
//    corner, on a hull face, inside a cell;
//  * builtin:cheese: outside, inside a cavity, inside a cavity exactly on the plane of one
//    of its wall facets (found with exact Orient3d), far away (1000 x the mesh's diagonal:
//    near-orthographic; the audit's tests are eye-relative, so the farther the eye the more
//    rays it leaves ambiguous, see docs/design-notes.md);
//  * builtin:slivers (slivers and needles) from outside and from just off a sliver's facet;
//    builtin:rings offset to 1e6 (non-integer coordinates far from the origin);
//    builtin:cheese scaled to 1e-6, with zero-volume cells, and cracked along duplicated
//    vertices; builtin:box with unreferenced duplicate vertices; torus.vtk (about half of
//    its tets inverted in the file) from outside and from the hole;
//  * builtin:cycle (a true visibility cycle) and builtin:intersecting (two cells that
//    pass through each other), where an exact method can only report.
// Cost: 96 x 72 cameras, 20,000 sphere rays; most of the time goes to brute and the audits
// (docs/design-notes.md).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "engine/audit/order_audit.h"
#include "engine/util/status.h"
#include "jobs/bench/bench_method.h"

namespace xmpvo {

enum class CaseExpectation : uint8_t {
  kExact,            // valid, acyclic: the exact methods must be exact
  kExactOrReported,  // e.g. a crack of coincident facets: exact, or reported
  kReported,         // a cycle or corrupt data: the exact methods must report
};

struct StabilityCase {
  std::string name;          // e.g. "box-face-planes"
  std::string mesh;          // builtin spec, or a file name in the shared meshes folder
  bool shared_mesh = false;  // `mesh` is a file in StabilityOptions::shared_meshes
  std::string description;   // one line, for the table
  CaseExpectation expect = CaseExpectation::kExact;
};

const std::vector<StabilityCase>& StabilityCases();

struct StabilityOptions {
  std::vector<BenchMethod> methods = DefaultBenchMethods();  // no "vtk"
  std::vector<std::string> cases;                  // names from StabilityCases(); empty = all
  uint32_t width = 96, height = 72;                // cameras of the views from outside
  uint64_t sphere_rays = 20000;                    // rays of the views from inside (no camera)
  std::string shared_meshes = "../shared/meshes";  // where torus.vtk is
  uint32_t brute_limit = 20000;             // brute is skipped above this many non-hull facets
  bool progress = false;                    // one line per case on stderr
  AuditMode audit_mode = AuditMode::kWalk;  // kAllHits: the cross-check (same verdicts)
};

// Checks names (cases, and no "vtk" among the methods); the error lists what is accepted.
Status ValidateStabilityOptions(const StabilityOptions& options);

enum class StabilityVerdict : uint8_t { kExact, kReported, kFailed, kSkipped };

struct MethodOutcome {
  std::string method;
  bool exact_method = false;  // xmpvo or brute
  StabilityVerdict verdict = StabilityVerdict::kSkipped;
  uint64_t rays = 0, rays_hit = 0, violating_rays = 0, ambiguous_rays = 0;
  uint32_t cycles = 0, cycle_cells = 0;
  uint64_t undecided_pairs = 0;
  double sort_ms = 0;
  std::string skipped_why;
  // "exact", "reported (cycle of 3 cells; 120 violating rays)", "failed (812 violating rays)".
  std::string Text() const;
};

struct StabilityCaseResult {
  StabilityCase info;
  std::string mesh_source;  // as loaded
  std::string view;  // "eye (14, 3, 7), 96x72 camera to (5, 5, 5)" or "... 20000 sphere rays"
  uint32_t cells = 0, degenerate_cells = 0, reoriented_cells = 0;
  uint32_t nonhull_facets = 0;
  std::string error;  // the case could not run (e.g. torus.vtk missing); outcomes empty
  std::vector<MethodOutcome> outcomes;
};

struct StabilityReport {
  std::vector<std::string> methods;
  std::vector<StabilityCaseResult> cases;
  double total_ms = 0;
};

// Runs the cases. Fails only on bad options or an internal error (an audit that cannot
// run); a case whose mesh cannot be loaded gets its `error` and the others still run.
Result<StabilityReport> RunStabilitySuite(const StabilityOptions& options);

// Where an exact method failed silently, or was not exact on a kExact case, or did not
// report on a kReported case: one line each (empty when the contract holds).
std::vector<std::string> StabilityContractViolations(const StabilityReport& report);

// The table, cases as rows and methods as columns, with a legend and per-case notes.
std::string StabilityMarkdown(const StabilityReport& report);
// One row per (case, method) with every number.
std::string StabilityCsv(const StabilityReport& report);

}  // namespace xmpvo
