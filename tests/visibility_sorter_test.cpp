// SPDX-License-Identifier: Apache-2.0
// The visibility sorters against the reference behind relation (MPVO's face arcs plus
// brute-force boundary arcs) and against the independent ray-casting audit: exact methods
// give linear extensions with no violating ray from outside, inside the hull, inside a
// cell, in voids, with a camera and from degenerate eyes; the approximate methods are
// caught where they should be; cycles are reported; orders are deterministic.
#include "engine/sort/visibility_sorter.h"

#include <algorithm>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include "sort_test_util.h"

namespace xmpvo {
namespace {

using test::Arc;
using test::AuditText;
using test::EyeText;
using test::GetMesh;
using test::IsCompleteOrder;
using test::IsLinearExtension;
using test::LoadedMesh;
using test::Params;
using test::ParamsText;
using test::RunAudit;

// The exact sorter variants a relation check runs; `all` adds the slow ones (brute, and
// grid 1 whose six boxes hold every facet). Box limit 8 splits nearly every box of these
// small meshes, many times over (the path graded meshes take at the default 1024); 0 is
// the paper's plain grid.
std::vector<SortParams> ExactVariants(bool all) {
  std::vector<SortParams> v = {Params(SortMethod::kXmpvo, 20), Params(SortMethod::kXmpvo, 20, true),
                               Params(SortMethod::kXmpvo, 64),
                               Params(SortMethod::kXmpvo, 20, false, 8),
                               Params(SortMethod::kXmpvo, 20, false, 0)};
  if (all) {
    v.push_back(Params(SortMethod::kXmpvo, 1));
    v.push_back(Params(SortMethod::kBrute));
  }
  return v;
}

struct NamedView {
  std::string what;
  View view;
};

// Seeded views of every kind the relation check covers.
std::vector<NamedView> RandomViews(const LoadedMesh& m, uint64_t seed, int outside) {
  test::TestRng rng(seed);
  std::vector<NamedView> views;
  for (int i = 0; i < outside; ++i) {
    View v;
    v.eye = Add(m.Centre(), Scale(rng.UnitVector(), rng.Uniform(1.5, 3) * m.Diagonal()));
    views.push_back({"outside", v});
  }
  View hull;
  for (int k = 0; k < 3; ++k) hull.eye[k] = rng.Uniform(m.lo[k], m.hi[k]);
  views.push_back({"inside the bounding box", hull});
  View cell;
  cell.eye = test::TetCentroid(m.mesh, uint32_t(rng.Below(m.mesh.num_tets())));
  views.push_back({"at a tet centroid", cell});
  if (std::optional<Vec3> gap = test::EyeInVoid(m, rng.Next())) {
    View v;
    v.eye = *gap;
    views.push_back({"in a void, just off a non-hull boundary facet", v});
  }
  return views;
}

// Checks every exact variant for `view`: complete, a linear extension of the reference
// relation, and no violating audit ray.
void CheckExactAt(const LoadedMesh& m, const std::string& what, const View& view,
                  uint64_t sphere_rays, bool all_variants) {
  const test::Reference ref = test::ReferenceRelation(m, view);
  const std::string where = m.spec + " eye " + EyeText(view.eye) + " (" + what + ")";
  for (const SortParams& p : ExactVariants(all_variants)) {
    SCOPED_TRACE(where + ", " + ParamsText(p));
    const std::unique_ptr<VisibilitySorter> sorter = MakeSorter(m.mesh, m.topo, p);
    const SortResult r = sorter->Sort(view);
    ASSERT_TRUE(IsCompleteOrder(r.order, m.mesh.num_tets()));
    EXPECT_EQ(r.stats.cycles, 0u);
    EXPECT_EQ(r.stats.mpvo_arcs, ref.mpvo_arcs);
    EXPECT_TRUE(IsLinearExtension(r.order, ref.arcs, m.mesh.num_tets()));
    const std::optional<AuditResult> a =
        RunAudit(m, r.order, test::RaysFor(m, view.eye, sphere_rays));
    ASSERT_TRUE(a.has_value());
    EXPECT_EQ(a->violating_rays, 0u) << AuditText(*a);
    EXPECT_EQ(a->missing_cells, 0u);
    EXPECT_GT(a->rays_hit, 0u);
  }
}

struct MeshCase {
  const char* name;
  std::string spec;
  int outside_views;
  bool heavy = false;  // brute force is slow here: the slow variants run from the first view only
};

void PrintTo(const MeshCase& c, std::ostream* os) { *os << c.spec; }

class ExactSorterTest : public testing::TestWithParam<MeshCase> {};

TEST_P(ExactSorterTest, LinearExtensionOfTheReferenceAndAuditCleanFromSeededViews) {
  const LoadedMesh* m = GetMesh(GetParam().spec);
  ASSERT_NE(m, nullptr);
  const std::vector<NamedView> views = RandomViews(*m, 1234567, GetParam().outside_views);
  for (size_t i = 0; i < views.size(); ++i)
    CheckExactAt(*m, views[i].what, views[i].view, 6000, i == 0 || !GetParam().heavy);
}

TEST_P(ExactSorterTest, CameraViewsAuditCleanInTheFrustum) {
  const LoadedMesh* m = GetMesh(GetParam().spec);
  ASSERT_NE(m, nullptr);
  test::TestRng rng(99);
  std::vector<Camera> cameras;
  // Outside, aimed at the mesh.
  cameras.push_back(
      test::AimedCamera(*m, Add(m->Centre(), Scale(rng.UnitVector(), 2 * m->Diagonal())), 128));
  // Inside the bounding box, looking in a seeded direction with a narrow field of view, so
  // that much of the mesh is outside the frustum.
  Camera inside;
  for (int k = 0; k < 3; ++k) inside.eye[k] = rng.Uniform(m->lo[k], m->hi[k]);
  inside.target =
      test::TetCentroid(m->mesh, uint32_t(rng.Below(m->mesh.num_tets())));  // some ray hits
  inside.up = std::abs(Sub(inside.target, inside.eye)[2]) > 0.9 ? Vec3{0, 1, 0} : Vec3{0, 0, 1};
  inside.fov_deg = 50;
  inside.width = inside.height = 128;
  cameras.push_back(inside);
  for (const Camera& c : cameras) {
    View view;
    view.eye = c.eye;
    view.camera = c;
    std::vector<SortParams> variants = {Params(SortMethod::kXmpvo, 20),
                                        Params(SortMethod::kXmpvo, 20, true)};
    if (!GetParam().heavy) variants.push_back(Params(SortMethod::kBrute));
    for (const SortParams& p : variants) {
      SCOPED_TRACE(m->spec + " camera eye " + EyeText(c.eye) + " target " + EyeText(c.target) +
                   ", " + ParamsText(p));
      const SortResult r = MakeSorter(m->mesh, m->topo, p)->Sort(view);
      ASSERT_TRUE(IsCompleteOrder(r.order, m->mesh.num_tets()));
      const std::optional<AuditResult> a = RunAudit(*m, r.order, AuditRays::ForCamera(c));
      ASSERT_TRUE(a.has_value());
      EXPECT_EQ(a->violating_rays, 0u) << AuditText(*a);
      EXPECT_GT(a->rays_hit, 0u);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(
    Meshes, ExactSorterTest,
    testing::Values(MeshCase{"box", "builtin:box,cells=3000", 2},
                    MeshCase{"cheese", "builtin:cheese,cells=5000", 2},
                    MeshCase{"islands", "builtin:islands,cells=3000", 2},
                    MeshCase{"rings", "builtin:rings,cells=2000", 2},
                    MeshCase{"graded", "builtin:graded,cells=3000", 2},
                    MeshCase{"spx", test::SharedMesh("spx.inp"), 2},
                    MeshCase{"torus", test::SharedMesh("torus.vtk"), 2},
                    MeshCase{"ossicles", test::SharedMesh("ossicles.vtu"), 1, true},
                    MeshCase{"post", test::SharedMesh("post.vtk"), 2},
                    // Prisms split into tets on load (cell_tetrahedralizer.h).
                    MeshCase{"pentahexa", test::SharedMesh("PentaHexa.vtk"), 2}),
    [](const testing::TestParamInfo<MeshCase>& p) { return std::string(p.param.name); });

TEST(VisibilitySorter, EveryMethodGivesACompleteOrder) {
  for (const char* spec : {"builtin:box,cells=2000", "builtin:cheese,cells=3000",
                           "builtin:islands,cells=2000", "builtin:cycle,cells=12"}) {
    const LoadedMesh* m = GetMesh(spec);
    ASSERT_NE(m, nullptr);
    const Vec3 eyes[2] = {Add(m->Centre(), Scale(Vec3{0.6, 0.48, 0.64}, 2 * m->Diagonal())),
                          m->Centre()};
    for (SortMethod method : {SortMethod::kCentroid, SortMethod::kMpvo, SortMethod::kMpvonc,
                              SortMethod::kXmpvo, SortMethod::kBrute})
      for (const Vec3& eye : eyes) {
        View view;
        view.eye = eye;
        const SortResult r = MakeSorter(m->mesh, m->topo, Params(method))->Sort(view);
        EXPECT_TRUE(IsCompleteOrder(r.order, m->mesh.num_tets()))
            << spec << " " << SortMethodName(method) << " eye " << EyeText(eye);
      }
  }
}

// Sums the violating rays of `method` over a few seeded outside views (camera audits);
// `first` gets the first view with violations.
uint64_t ViolationsFromOutside(const LoadedMesh& m, SortMethod method, int views,
                               std::string* first) {
  test::TestRng rng(2024);
  const std::unique_ptr<VisibilitySorter> sorter = MakeSorter(m.mesh, m.topo, Params(method));
  uint64_t total = 0;
  for (int i = 0; i < views; ++i) {
    View view;
    view.eye = Add(m.Centre(), Scale(rng.UnitVector(), rng.Uniform(1.5, 3) * m.Diagonal()));
    const SortResult r = sorter->Sort(view);
    EXPECT_TRUE(IsCompleteOrder(r.order, m.mesh.num_tets()));
    const std::optional<AuditResult> a =
        RunAudit(m, r.order, AuditRays::ForCamera(test::AimedCamera(m, view.eye, 128)));
    if (!a) return total;
    if (a->violating_rays > 0 && first->empty()) *first = EyeText(view.eye) + ": " + AuditText(*a);
    total += a->violating_rays;
  }
  return total;
}

// An eye in a closed cavity: in a void (no tet contains it) that every ray from it leaves
// through the mesh (no audit ray misses).
std::optional<Vec3> EyeInCavity(const LoadedMesh& m) {
  for (uint64_t seed = 1; seed <= 40; ++seed) {
    const std::optional<Vec3> eye = test::EyeInVoid(m, seed);
    if (!eye) return std::nullopt;
    std::vector<uint32_t> identity(m.mesh.num_tets());
    for (uint32_t t = 0; t < identity.size(); ++t) identity[t] = t;
    AuditRays rays = AuditRays::Sphere(*eye, 256);
    rays.keep_per_ray = true;
    const std::optional<AuditResult> a = RunAudit(m, identity, rays);
    if (!a) return std::nullopt;
    if (std::none_of(a->per_ray.begin(), a->per_ray.end(),
                     [](const RayOutcome& o) { return o.verdict == RayVerdict::kMiss; }))
      return eye;
  }
  return std::nullopt;
}

TEST(VisibilitySorter, CentroidOrderIsCaughtOnNonconvexMeshes) {
  for (const std::string& spec :
       {std::string("builtin:cheese,cells=5000"), test::SharedMesh("spx.inp"),
        test::SharedMesh("t5_voids_50k.msh")}) {
    const LoadedMesh* m = GetMesh(spec);
    ASSERT_NE(m, nullptr);
    std::string first;
    EXPECT_GT(ViolationsFromOutside(*m, SortMethod::kCentroid, 4, &first), 0u) << spec;
    if (!first.empty())
      std::printf("[ info ] centroid on %s, first violating view %s\n", spec.c_str(),
                  first.c_str());
  }
}

TEST(VisibilitySorter, MpvoIsCaughtOnCheeseAndExactOnTheBox) {
  const LoadedMesh* cheese = GetMesh("builtin:cheese,cells=5000");
  ASSERT_NE(cheese, nullptr);
  std::string first;
  // MPVO ignores the cavities: some ray through a cavity sees cells out of order.
  uint64_t cheese_violations = ViolationsFromOutside(*cheese, SortMethod::kMpvo, 6, &first);
  // From inside a cavity nearly every ray crosses the void.
  const std::optional<Vec3> cavity = EyeInCavity(*cheese);
  ASSERT_TRUE(cavity.has_value());
  View view;
  view.eye = *cavity;
  const SortResult r =
      MakeSorter(cheese->mesh, cheese->topo, Params(SortMethod::kMpvo))->Sort(view);
  const std::optional<AuditResult> a =
      RunAudit(*cheese, r.order, AuditRays::Sphere(view.eye, 8000));
  ASSERT_TRUE(a.has_value());
  if (a->violating_rays > 0 && first.empty()) first = EyeText(view.eye) + ": " + AuditText(*a);
  cheese_violations += a->violating_rays;
  EXPECT_GT(cheese_violations, 0u);
  if (!first.empty())
    std::printf("[ info ] mpvo on cheese, first violating view %s\n", first.c_str());

  const LoadedMesh* box = GetMesh("builtin:box,cells=6000");
  ASSERT_NE(box, nullptr);
  std::string none;
  EXPECT_EQ(ViolationsFromOutside(*box, SortMethod::kMpvo, 4, &none), 0u) << none;
  for (const Vec3& eye : {Vec3{3.3, 4.7, 5.1}, Vec3{0.01, 9.7, 0.4}}) {
    View inside;
    inside.eye = eye;
    const SortResult rb = MakeSorter(box->mesh, box->topo, Params(SortMethod::kMpvo))->Sort(inside);
    const std::optional<AuditResult> ab = RunAudit(*box, rb.order, AuditRays::Sphere(eye, 8000));
    ASSERT_TRUE(ab.has_value());
    EXPECT_EQ(ab->violating_rays, 0u) << EyeText(eye) << ": " << AuditText(*ab);
  }
}

// t5_voids_50k is too big for the brute reference: xmpvo is checked by the audit alone.
TEST(VisibilitySorter, XmpvoAuditCleanOnT5Voids) {
  const LoadedMesh* m = GetMesh(test::SharedMesh("t5_voids_50k.msh"));
  ASSERT_NE(m, nullptr);
  test::TestRng rng(77);
  std::vector<View> views(3);
  views[0].eye = Add(m->Centre(), Scale(rng.UnitVector(), 2 * m->Diagonal()));
  std::optional<Vec3> cavity = EyeInCavity(*m);
  ASSERT_TRUE(cavity.has_value());
  views[1].eye = *cavity;
  views[2].eye = Add(m->Centre(), Scale(rng.UnitVector(), 1.7 * m->Diagonal()));
  views[2].camera = test::AimedCamera(*m, views[2].eye, 128);
  for (const SortParams& p : {Params(SortMethod::kXmpvo, 20), Params(SortMethod::kXmpvo, 20, true)})
    for (const View& view : views) {
      SCOPED_TRACE(m->spec + " eye " + EyeText(view.eye) + (view.camera ? " (camera)" : "") + ", " +
                   ParamsText(p));
      const SortResult r = MakeSorter(m->mesh, m->topo, p)->Sort(view);
      ASSERT_TRUE(IsCompleteOrder(r.order, m->mesh.num_tets()));
      EXPECT_EQ(r.stats.cycles, 0u);
      const AuditRays rays =
          view.camera ? AuditRays::ForCamera(*view.camera) : test::RaysFor(*m, view.eye, 10000);
      const std::optional<AuditResult> a = RunAudit(*m, r.order, rays);
      ASSERT_TRUE(a.has_value());
      EXPECT_EQ(a->violating_rays, 0u) << AuditText(*a);
      EXPECT_GT(a->rays_hit, 0u);
    }
}

// Interior faces whose plane does not contain `eye`, counted with Orient3d.
uint64_t FacesNotThroughEye(const LoadedMesh& m, const Vec3& eye) {
  uint64_t n = 0;
  for (uint32_t f : m.topo.interior_faces) {
    const auto v = FacetVertices(m.mesh, f);
    n += Orient3d(m.mesh.position(v[0]), m.mesh.position(v[1]), m.mesh.position(v[2]),
                  eye.data()) != 0;
  }
  return n;
}

// Eyes on grid planes, edges and vertices of builtin:box (integer coordinates 0..10), and
// outside in the planes of hull facets: ClassifyFaces leaves faces through the eye
// unordered, and the order must still be right on every unambiguous ray.
TEST(VisibilitySorter, DegenerateEyesOnTheBox) {
  const LoadedMesh* m = GetMesh("builtin:box,cells=6000");
  ASSERT_NE(m, nullptr);
  ASSERT_EQ(m->hi, (Vec3{10, 10, 10}));  // the eyes below assume the 10 x 10 x 10 grid
  // The audit calls every ray from an eye on an edge or vertex ambiguous: those eyes are
  // checked against the relation, and only for no violating ray.
  const struct {
    Vec3 eye;
    bool on_edge;
  } eyes[] = {
      {{2.25, 3, 1.625}, false},  // inside a face in the grid plane y = 3
      {{2.5, 3, 1.5}, true},      // in y = 3 and x - z = 1: the middle of a face-diagonal edge
      {{2, 3, 1.5}, true},        // on a grid edge
      {{2, 3, 1}, true},          // on a vertex
      {{5, 5, 5}, true},          // on a vertex of many diagonal planes
      {{-3, 2, 2.5}, false},      // outside, in the grid plane y = 2
      {{-3, 0, 2.5}, false},      // outside, in the plane y = 0 of hull facets
      {{-3, -3, -3}, false},      // outside, on the line of the main diagonals
      {{13, 10, 10.5}, false},    // outside, in the hull plane y = 10 and the plane x - y = 3
  };
  for (const auto& [eye, on_edge] : eyes) {
    View view;
    view.eye = eye;
    const test::Reference ref = test::ReferenceRelation(*m, view);
    EXPECT_EQ(ref.mpvo_arcs, FacesNotThroughEye(*m, eye)) << EyeText(eye);
    EXPECT_LT(ref.mpvo_arcs, m->topo.interior_faces.size())
        << EyeText(eye) << " lies in some face plane";
    for (const SortParams& p :
         {Params(SortMethod::kXmpvo, 20), Params(SortMethod::kXmpvo, 20, true),
          Params(SortMethod::kBrute), Params(SortMethod::kMpvo)}) {
      SCOPED_TRACE(m->spec + " eye " + EyeText(eye) + ", " + ParamsText(p));
      const SortResult r = MakeSorter(m->mesh, m->topo, p)->Sort(view);
      ASSERT_TRUE(IsCompleteOrder(r.order, m->mesh.num_tets()));
      EXPECT_EQ(r.stats.mpvo_arcs, ref.mpvo_arcs);
      EXPECT_EQ(r.stats.boundary_arcs, 0u);
      EXPECT_EQ(r.stats.cycles, 0u);
      EXPECT_TRUE(IsLinearExtension(r.order, ref.arcs, m->mesh.num_tets()));
      const std::optional<AuditResult> a = RunAudit(*m, r.order, test::RaysFor(*m, eye, 8000));
      ASSERT_TRUE(a.has_value());
      EXPECT_EQ(a->violating_rays, 0u) << AuditText(*a);
      if (!on_edge) {
        EXPECT_GT(a->rays_hit, a->ambiguous_rays + a->rays_hit / 2);
      }
    }
  }
}

// An eye inside a cavity of builtin:cheese and exactly in the plane of one of the
// cavity's boundary facets (integer vertices, dyadic offsets: the point is exact).
TEST(VisibilitySorter, EyeInThePlaneOfACavityFacet) {
  const LoadedMesh* m = GetMesh("builtin:cheese,cells=5000");
  ASSERT_NE(m, nullptr);
  std::vector<Vec3> eyes;
  const double st[][2] = {{-0.5, 0.25},   {0.25, -0.5}, {0.75, 0.5},
                          {-0.25, -0.25}, {1.5, -0.25}, {-0.25, 1.5}};
  for (uint32_t i = 0; i < m->topo.num_boundary_facets() && eyes.size() < 2; ++i) {
    if (m->topo.boundary_on_hull[i]) continue;
    const auto v = FacetVertices(m->mesh, m->topo.boundary_facets[i]);
    const double *a = m->mesh.position(v[0]), *b = m->mesh.position(v[1]),
                 *c = m->mesh.position(v[2]);
    for (const auto& w : st) {
      Vec3 p;
      for (int k = 0; k < 3; ++k) p[k] = a[k] + w[0] * (b[k] - a[k]) + w[1] * (c[k] - a[k]);
      if (Orient3d(a, b, c, p.data()) != 0 || test::InAnyTet(m->mesh, p)) continue;
      eyes.push_back(p);
      i += m->topo.num_boundary_facets() / 3;  // the second eye from another facet
      break;
    }
  }
  ASSERT_FALSE(eyes.empty()) << "no facet plane reaches into a cavity";
  for (const Vec3& eye : eyes) {
    View view;
    view.eye = eye;
    const test::Reference ref = test::ReferenceRelation(*m, view);
    EXPECT_GT(ref.boundary_arcs, 0u) << "an eye in a cavity sees boundary arcs";
    for (const SortParams& p :
         {Params(SortMethod::kXmpvo, 20), Params(SortMethod::kXmpvo, 20, true),
          Params(SortMethod::kXmpvo, 1), Params(SortMethod::kBrute)}) {
      SCOPED_TRACE(m->spec + " eye " + EyeText(eye) + ", " + ParamsText(p));
      const SortResult r = MakeSorter(m->mesh, m->topo, p)->Sort(view);
      ASSERT_TRUE(IsCompleteOrder(r.order, m->mesh.num_tets()));
      EXPECT_EQ(r.stats.cycles, 0u);
      EXPECT_TRUE(IsLinearExtension(r.order, ref.arcs, m->mesh.num_tets()));
      const std::optional<AuditResult> a = RunAudit(*m, r.order, AuditRays::Sphere(eye, 8000));
      ASSERT_TRUE(a.has_value());
      EXPECT_EQ(a->violating_rays, 0u) << AuditText(*a);
    }
  }
}

// Two cubes of 6 Kuhn tets stacked along y, the lower one mirrored in x, so that their
// common square y = 0 is split along different diagonals on the two sides: a non-conforming
// crack, as post.vtk has. The four triangles there are the only non-hull boundary facets;
// each touches the two across (no gap between the cells), yet every ray through the square
// goes from a cell on the eye's side into one on the other side.
TEST(VisibilitySorter, NonconformingCrackIsOrdered) {
  static constexpr int kTet[6][4] = {{0, 1, 3, 7}, {0, 2, 6, 7}, {0, 4, 5, 7},
                                     {0, 1, 5, 7}, {0, 4, 6, 7}, {0, 2, 3, 7}};
  std::vector<Vec3> points;
  auto point = [&](const Vec3& p) {
    for (size_t i = 0; i < points.size(); ++i)
      if (points[i] == p) return i;
    points.push_back(p);
    return points.size() - 1;
  };
  std::ostringstream cells;
  for (int cube = 0; cube < 2; ++cube)  // 0: y in [0, 2]; 1: y in [-2, 0], mirrored in x
    for (const auto& tet : kTet) {
      cells << 4;
      for (int c : tet) {
        const double x = 2.0 * (c & 1), y = 2.0 * ((c >> 1) & 1), z = 2.0 * ((c >> 2) & 1);
        cells << " " << (cube == 0 ? point({x, y, z}) : point({2 - x, y - 2, z}));
      }
      cells << "\n";
    }
  const std::string path = testing::TempDir() + "/xmpvo_sort_crack.vtk";
  {
    std::ofstream f(path);
    f << "# vtk DataFile Version 3.0\ncrack\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS "
      << points.size() << " double\n";
    for (const Vec3& p : points) f << p[0] << " " << p[1] << " " << p[2] << "\n";
    f << "CELLS 12 60\n" << cells.str() << "CELL_TYPES 12\n";
    for (int i = 0; i < 12; ++i) f << "10\n";
  }
  const LoadedMesh* m = GetMesh(path, /*reorder=*/false);
  ASSERT_NE(m, nullptr);
  ASSERT_EQ(m->mesh.num_tets(), 12u);
  ASSERT_EQ(m->topo.num_boundary_facets() - m->topo.num_hull_facets, 4u);
  for (const Vec3& eye : {Vec3{0.7, 5, 0.9}, Vec3{1.3, -5, 0.6}, Vec3{0.75, 0.5, 1.25}}) {
    View view;
    view.eye = eye;
    for (const SortParams& p : {Params(SortMethod::kXmpvo), Params(SortMethod::kBrute)}) {
      SCOPED_TRACE(EyeText(eye) + ", " + ParamsText(p));
      const SortResult r = MakeSorter(m->mesh, m->topo, p)->Sort(view);
      ASSERT_TRUE(IsCompleteOrder(r.order, 12));
      const std::optional<AuditResult> a = RunAudit(*m, r.order, test::RaysFor(*m, eye, 4000, 64));
      ASSERT_TRUE(a.has_value());
      EXPECT_GT(a->rays_hit, 0u);
      EXPECT_EQ(a->violating_rays, 0u)
          << AuditText(*a) << "; " << r.stats.undecided_pairs << " undecided pairs";
    }
  }
}

// builtin:cycle: from (0, 0, 10) tet 0 hides part of 1, 1 of 2 and 2 of 0.
TEST(VisibilitySorter, CycleSceneReportsTheCycle) {
  const LoadedMesh* m = GetMesh("builtin:cycle", /*reorder=*/false);
  ASSERT_NE(m, nullptr);
  ASSERT_EQ(m->mesh.num_tets(), 3u);
  View view;
  view.eye = {0, 0, 10};
  const test::Reference ref = test::ReferenceRelation(*m, view);
  const std::set<Arc> rel(ref.arcs.begin(), ref.arcs.end());
  // The documented cycle: 1 before 0, 2 before 1, 0 before 2.
  EXPECT_TRUE(rel.count({1, 0}) && rel.count({2, 1}) && rel.count({0, 2}))
      << ref.arcs.size() << " arcs";
  for (const SortParams& p : {Params(SortMethod::kXmpvo, 20), Params(SortMethod::kXmpvo, 20, true),
                              Params(SortMethod::kXmpvo, 1), Params(SortMethod::kBrute)}) {
    SCOPED_TRACE(ParamsText(p));
    const SortResult r = MakeSorter(m->mesh, m->topo, p)->Sort(view);
    ASSERT_TRUE(IsCompleteOrder(r.order, 3));
    EXPECT_GE(r.stats.cycles, 1u);
    EXPECT_EQ(r.stats.cycle_cells, 3u);
    ASSERT_EQ(r.stats.cycle_example.size(), 3u);
    const std::set<uint32_t> cells(r.stats.cycle_example.begin(), r.stats.cycle_example.end());
    EXPECT_EQ(cells, (std::set<uint32_t>{0, 1, 2}));
    for (size_t i = 0; i < 3; ++i) {
      const Arc a{r.stats.cycle_example[i], r.stats.cycle_example[(i + 1) % 3]};
      EXPECT_TRUE(rel.count(a)) << "cycle_example: tet " << a.first
                                << " is not required before tet " << a.second;
    }
  }
}

TEST(VisibilitySorter, CycleSceneCopiesAndASideViewWithoutCycle) {
  // Four copies (cells=12): from above copy (0, 0) at least that copy is cyclic, and every
  // cycle found is one whole copy.
  const LoadedMesh* four = GetMesh("builtin:cycle,cells=12", false);
  ASSERT_NE(four, nullptr);
  ASSERT_EQ(four->mesh.num_tets(), 12u);
  View above;
  above.eye = {0, 0, 10};
  const SortResult r4 = MakeSorter(four->mesh, four->topo, Params(SortMethod::kXmpvo))->Sort(above);
  ASSERT_TRUE(IsCompleteOrder(r4.order, 12));
  EXPECT_GE(r4.stats.cycles, 1u);
  EXPECT_EQ(r4.stats.cycle_cells, 3u * r4.stats.cycles);

  const LoadedMesh* m = GetMesh("builtin:cycle", false);
  ASSERT_NE(m, nullptr);
  for (const Vec3& eye : {Vec3{40, 3, 0.5}, Vec3{-2, -45, 1}}) {
    View side;
    side.eye = eye;
    const test::Reference ref = test::ReferenceRelation(*m, side);
    for (const SortParams& p : {Params(SortMethod::kXmpvo), Params(SortMethod::kBrute)}) {
      SCOPED_TRACE(EyeText(eye) + ", " + ParamsText(p));
      const SortResult r = MakeSorter(m->mesh, m->topo, p)->Sort(side);
      ASSERT_TRUE(IsCompleteOrder(r.order, 3));
      EXPECT_EQ(r.stats.cycles, 0u);
      EXPECT_EQ(r.stats.cycle_cells, 0u);
      EXPECT_TRUE(r.stats.cycle_example.empty());
      EXPECT_TRUE(IsLinearExtension(r.order, ref.arcs, 3));
    }
  }
}

TEST(VisibilitySorter, XmpvoIsDeterministicAcrossThreadCountsAndCalls) {
  for (const std::string& spec :
       {std::string("builtin:cheese,cells=5000"), test::SharedMesh("spx.inp")}) {
    const LoadedMesh* m = GetMesh(spec);
    ASSERT_NE(m, nullptr);
    View outside, inside;
    outside.eye = Add(m->Centre(), Scale(Vec3{0.48, -0.6, 0.64}, 2 * m->Diagonal()));
    inside.eye = Add(m->Centre(), Vec3{0.013, -0.021, 0.017});
    for (const SortParams& p :
         {Params(SortMethod::kXmpvo, 20), Params(SortMethod::kXmpvo, 20, true),
          Params(SortMethod::kMpvonc), Params(SortMethod::kCentroid)})
      for (const View& view : {outside, inside}) {
        SCOPED_TRACE(spec + " eye " + EyeText(view.eye) + ", " + ParamsText(p));
        const std::unique_ptr<VisibilitySorter> sorter = MakeSorter(m->mesh, m->topo, p);
        SortResult one, two, again;
        {
          tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
          one = sorter->Sort(view);
        }
        {
          tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 2);
          two = sorter->Sort(view);
          again = sorter->Sort(view);
        }
        EXPECT_TRUE(one.order == two.order) << "1 thread and 2 threads differ";
        EXPECT_TRUE(two.order == again.order) << "repeated calls differ";
        EXPECT_EQ(one.stats.boundary_arcs, two.stats.boundary_arcs);
        EXPECT_EQ(one.stats.facet_pairs_tested, two.stats.facet_pairs_tested);
        EXPECT_EQ(one.stats.mpvo_arcs, two.stats.mpvo_arcs);
      }
  }
}

TEST(VisibilitySorter, CentroidOrderHasNonIncreasingDistance) {
  for (const std::string& spec :
       {std::string("builtin:cheese,cells=5000"), test::SharedMesh("spx.inp")}) {
    const LoadedMesh* m = GetMesh(spec);
    ASSERT_NE(m, nullptr);
    const Centroids centroids(m->mesh);
    for (const Vec3& eye :
         {Add(m->Centre(), Scale(Vec3{0, 0.6, -0.8}, 3 * m->Diagonal())), m->Centre()}) {
      View view;
      view.eye = eye;
      const SortResult r = MakeSorter(m->mesh, m->topo, Params(SortMethod::kCentroid))->Sort(view);
      ASSERT_TRUE(IsCompleteOrder(r.order, m->mesh.num_tets()));
      std::vector<float> d;
      centroids.SquaredDistances(eye, d);
      size_t bad = 0;
      for (size_t i = 0; i + 1 < r.order.size(); ++i) bad += d[r.order[i]] < d[r.order[i + 1]];
      EXPECT_EQ(bad, 0u) << spec << " eye " << EyeText(eye);
      // And by the exact double distances, up to float rounding of the centroids.
      double worst = 0;
      for (size_t i = 0; i + 1 < r.order.size(); ++i) {
        const Vec3 a = Sub(test::TetCentroid(m->mesh, r.order[i]), eye);
        const Vec3 b = Sub(test::TetCentroid(m->mesh, r.order[i + 1]), eye);
        worst = std::max(worst, Dot(b, b) - Dot(a, a));
      }
      EXPECT_LT(worst, 1e-4 * m->Diagonal() * m->Diagonal()) << spec << " eye " << EyeText(eye);
    }
  }
}

TEST(VisibilitySorter, StatsAreConsistent) {
  const LoadedMesh* cheese = GetMesh("builtin:cheese,cells=5000");
  const LoadedMesh* box = GetMesh("builtin:box,cells=3000");
  ASSERT_TRUE(cheese && box);
  View view;
  view.eye = {30.3, 27.1, 35.7};  // general position: no face plane through it
  for (const LoadedMesh* m : {cheese, box}) {
    ASSERT_EQ(FacesNotThroughEye(*m, view.eye), m->topo.interior_faces.size());
    SortResult brute;
    for (const SortParams& p : {Params(SortMethod::kBrute), Params(SortMethod::kXmpvo, 20),
                                Params(SortMethod::kXmpvo, 20, true), Params(SortMethod::kMpvo)}) {
      SCOPED_TRACE(m->spec + ", " + ParamsText(p));
      const SortResult r = MakeSorter(m->mesh, m->topo, p)->Sort(view);
      EXPECT_EQ(r.stats.mpvo_arcs, m->topo.interior_faces.size());
      EXPECT_EQ(r.stats.cycles, 0u);
      if (p.method == SortMethod::kBrute) brute = r;
      if (m == box || p.method == SortMethod::kMpvo) {
        EXPECT_EQ(r.stats.boundary_arcs, 0u);
        EXPECT_EQ(r.stats.facet_pairs_tested, 0u);
      } else {
        EXPECT_GT(r.stats.boundary_arcs, 0u);
        EXPECT_GT(r.stats.facet_pairs_tested, 0u);
        // Both search every overlapping pair: the same arcs, the grid testing fewer pairs.
        EXPECT_EQ(r.stats.boundary_arcs, brute.stats.boundary_arcs);
        EXPECT_LE(r.stats.facet_pairs_tested, brute.stats.facet_pairs_tested);
      }
    }
  }
}

// Crowded boxes are split: more, smaller boxes, and (the split grid owning each pair's
// reference point in one box) arcs that order the cells as the plain grid's do.
TEST(VisibilitySorter, CrowdedBoxesAreSplit) {
  const LoadedMesh* m = GetMesh("builtin:cheese,cells=5000");
  ASSERT_NE(m, nullptr);
  View view;
  view.eye = {30.3, 27.1, 35.7};
  const SortResult plain =
      MakeSorter(m->mesh, m->topo, Params(SortMethod::kXmpvo, 20, false, 0))->Sort(view);
  const SortResult split =
      MakeSorter(m->mesh, m->topo, Params(SortMethod::kXmpvo, 20, false, 8))->Sort(view);
  EXPECT_EQ(plain.stats.boxes, 400u);  // one view plane, 20 x 20
  EXPECT_GT(plain.stats.max_box_facets, 8u);
  EXPECT_GT(split.stats.boxes, plain.stats.boxes);
  EXPECT_LT(split.stats.max_box_facets, plain.stats.max_box_facets);
  const test::Reference ref = test::ReferenceRelation(*m, view);
  EXPECT_TRUE(IsLinearExtension(split.order, ref.arcs, m->mesh.num_tets()));
  EXPECT_GT(split.stats.boundary_arcs, 0u);
}

}  // namespace
}  // namespace xmpvo
