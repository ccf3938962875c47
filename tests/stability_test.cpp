// SPDX-License-Identifier: Apache-2.0
// The stability suite: on every case, the exact methods (xmpvo at every grid, brute) are
// exact or report why they cannot be; never silently wrong. The approximate methods do
// fail somewhere, so the suite can tell the difference.
#include "jobs/bench/stability_suite.h"

#include <algorithm>
#include <map>
#include <string>

#include <gtest/gtest.h>

#include "test_paths.h"

namespace xmpvo {
namespace {

const MethodOutcome* Find(const StabilityReport& report, const std::string& c,
                          const std::string& method) {
  for (const StabilityCaseResult& r : report.cases)
    if (r.info.name == c)
      for (const MethodOutcome& o : r.outcomes)
        if (o.method == method) return &o;
  return nullptr;
}

void ExpectEveryCaseRanEveryMethodOnRaysThatHitTheMesh(const StabilityReport& report) {
  ASSERT_EQ(report.cases.size(), StabilityCases().size());
  for (const StabilityCaseResult& c : report.cases) {
    EXPECT_TRUE(c.error.empty()) << c.info.name << ": " << c.error;
    ASSERT_EQ(c.outcomes.size(), DefaultBenchMethods().size()) << c.info.name;
    for (const MethodOutcome& o : c.outcomes) {
      EXPECT_NE(o.verdict, StabilityVerdict::kSkipped) << c.info.name << " " << o.method;
      // Without rays through the mesh a verdict would mean nothing.
      EXPECT_GT(o.rays_hit, 100u) << c.info.name << " " << o.method << " (" << c.view << ")";
      // Ambiguous rays are not judged: they must stay a small minority.
      EXPECT_LT(o.ambiguous_rays, o.rays_hit / 10 + 1) << c.info.name << " " << o.method;
    }
  }
}

void ExpectExactMethodsNeverFailSilently(const StabilityReport& report) {
  for (const StabilityCaseResult& c : report.cases)
    for (const MethodOutcome& o : c.outcomes) {
      if (!o.exact_method) continue;
      EXPECT_NE(o.verdict, StabilityVerdict::kFailed)
          << c.info.name << " (" << c.mesh_source << "; " << c.view << "): " << o.method << " "
          << o.Text();
      if (c.info.expect == CaseExpectation::kExact) {
        EXPECT_EQ(o.verdict, StabilityVerdict::kExact)
            << c.info.name << " (" << c.view << "): " << o.method << " " << o.Text();
      }
      if (c.info.expect == CaseExpectation::kReported) {
        EXPECT_EQ(o.verdict, StabilityVerdict::kReported)
            << c.info.name << ": " << o.method << " " << o.Text();
      }
    }
  std::string all;
  for (const std::string& v : StabilityContractViolations(report)) all += v + "\n";
  EXPECT_TRUE(all.empty()) << all;
}

void ExpectCyclesAndCorruptDataReportedAsSuch(const StabilityReport& report) {
  for (const char* method : {"xmpvo-g20", "brute"}) {
    const MethodOutcome* cycle = Find(report, "cycle", method);
    ASSERT_NE(cycle, nullptr);
    EXPECT_GT(cycle->cycles, 0u) << method;
    EXPECT_EQ(cycle->cycle_cells, 3u) << method;
    // No order is right for every ray of a true cycle.
    EXPECT_GT(cycle->violating_rays, 0u) << method;
    const MethodOutcome* bad = Find(report, "intersecting", method);
    ASSERT_NE(bad, nullptr);
    EXPECT_GT(bad->undecided_pairs, 0u) << method;
  }
}

void ExpectApproximateMethodsFailSomewhere(const StabilityReport& report) {
  std::map<std::string, int> failures;
  for (const StabilityCaseResult& c : report.cases)
    for (const MethodOutcome& o : c.outcomes)
      if (!o.exact_method && o.verdict == StabilityVerdict::kFailed) ++failures[o.method];
  for (const char* method : {"centroid", "mpvo", "mpvonc"})
    EXPECT_GT(failures[method], 0) << method << " never failed: the suite cannot tell it apart";
  const MethodOutcome* centroid = Find(report, "cheese-outside", "centroid");
  ASSERT_NE(centroid, nullptr);
  EXPECT_EQ(centroid->verdict, StabilityVerdict::kFailed) << centroid->Text();
  // MPVO is exact on a convex mesh, even from degenerate viewpoints.
  const MethodOutcome* mpvo = Find(report, "box-face-planes", "mpvo");
  ASSERT_NE(mpvo, nullptr);
  EXPECT_EQ(mpvo->verdict, StabilityVerdict::kExact) << mpvo->Text();
}

void ExpectTablesListEveryCaseAndMethod(const StabilityReport& report) {
  const std::string md = StabilityMarkdown(report);
  for (const StabilityCase& c : StabilityCases())
    EXPECT_NE(md.find("| `" + c.name + "` |"), std::string::npos) << c.name;
  for (const BenchMethod& m : DefaultBenchMethods())
    EXPECT_NE(md.find(" " + m.label + " |"), std::string::npos) << m.label;
  EXPECT_NE(md.find("**failed ("), std::string::npos);
  const std::string csv = StabilityCsv(report);
  EXPECT_EQ(size_t(std::count(csv.begin(), csv.end(), '\n')),
            1 + StabilityCases().size() * DefaultBenchMethods().size());
}

// One test, so the suite (~15 s on 2 busy cores) runs once: CTest runs every test in a
// process of its own.
TEST(StabilityTest, ExactMethodsAreExactOrReportAndApproximateOnesFail) {
  StabilityOptions options;
  options.shared_meshes = test::SharedMesh("");
  Result<StabilityReport> r = RunStabilitySuite(options);
  ASSERT_TRUE(r.ok()) << r.message();
  {
    SCOPED_TRACE("every case ran");
    ExpectEveryCaseRanEveryMethodOnRaysThatHitTheMesh(r.value());
  }
  {
    SCOPED_TRACE("exact methods");
    ExpectExactMethodsNeverFailSilently(r.value());
  }
  {
    SCOPED_TRACE("cycles and corrupt data");
    ExpectCyclesAndCorruptDataReportedAsSuch(r.value());
  }
  {
    SCOPED_TRACE("approximate methods");
    ExpectApproximateMethodsFailSomewhere(r.value());
  }
  {
    SCOPED_TRACE("tables");
    ExpectTablesListEveryCaseAndMethod(r.value());
  }
}

TEST(StabilityOutcomeTest, TextSaysWhatHappened) {
  MethodOutcome o;
  o.verdict = StabilityVerdict::kExact;
  EXPECT_EQ(o.Text(), "exact");
  o.verdict = StabilityVerdict::kFailed;
  o.violating_rays = 812;
  EXPECT_EQ(o.Text(), "failed (812 violating rays)");
  o.verdict = StabilityVerdict::kReported;
  o.cycles = 1;
  o.cycle_cells = 3;
  o.violating_rays = 1;
  EXPECT_EQ(o.Text(), "reported (cycle, 3 cells; 1 violating ray)");
  o.cycles = 0;
  o.undecided_pairs = 2;
  o.violating_rays = 0;
  EXPECT_EQ(o.Text(), "reported (bad data, 2 undecided pairs; 0 violating rays)");
}

TEST(StabilityOptionsTest, BadOptionsAreRefused) {
  StabilityOptions o;
  o.cases = {"box-face-planes", "no-such-case"};
  EXPECT_NE(ValidateStabilityOptions(o).message().find("unknown stability case 'no-such-case'"),
            std::string::npos);
  o.cases.clear();
  o.methods.push_back(ParseBenchMethod("vtk").value());
  EXPECT_FALSE(ValidateStabilityOptions(o).ok());
  EXPECT_FALSE(RunStabilitySuite(o).ok());
}

TEST(StabilityOptionsTest, AMissingSharedMeshIsNotedAndTheRestRuns) {
  StabilityOptions o;
  o.cases = {"torus-hole", "cycle"};
  o.methods = {ParseBenchMethod("xmpvo").value()};
  o.shared_meshes = "/nonexistent/folder";
  Result<StabilityReport> r = RunStabilitySuite(o);
  ASSERT_TRUE(r.ok()) << r.message();
  ASSERT_EQ(r->cases.size(), 2u);
  EXPECT_NE(r->cases[0].error.find("torus.vtk"), std::string::npos) << r->cases[0].error;
  EXPECT_TRUE(r->cases[1].error.empty());
  EXPECT_EQ(r->cases[1].outcomes.size(), 1u);
  EXPECT_NE(StabilityMarkdown(r.value()).find("not run"), std::string::npos);
}

}  // namespace
}  // namespace xmpvo
