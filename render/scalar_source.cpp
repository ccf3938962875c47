#include "render/scalar_source.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace xmpvo {

namespace {

constexpr const char* kDerived[] = {"x", "y", "z", "distance"};

}  // namespace

double BoundingDiagonal(const TetMesh& mesh) {
  const auto [lo, hi] = VertexBounds(mesh);
  return std::sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
                   (hi[2] - lo[2]) * (hi[2] - lo[2]));
}

Result<ScalarSource> ResolveScalar(const TetMesh& mesh, const std::string& name) {
  ScalarSource out;
  const ScalarField* field = nullptr;
  if (name.empty()) {
    if (!mesh.fields.empty()) field = &mesh.fields.front();
  } else {
    field = mesh.field(name);
  }
  const uint32_t nv = mesh.num_vertices();
  if (field) {
    out.name = field->name;
    out.values = field->values;
    if (out.values.size() != nv)
      return Status::Error(mesh.source + ": field '" + field->name + "' has " +
                           std::to_string(out.values.size()) + " values for " + std::to_string(nv) +
                           " vertices");
  } else {
    const std::string derived = name.empty() ? "distance" : name;
    const int axis = derived == "x" ? 0 : derived == "y" ? 1 : derived == "z" ? 2 : -1;
    if (axis < 0 && derived != "distance") {
      std::string names;
      for (const ScalarField& f : mesh.fields) names += (names.empty() ? "" : ", ") + f.name;
      for (const char* d : kDerived)
        names += (names.empty() ? "" : ", ") + std::string(d) + " (derived)";
      return Status::Error(mesh.source + " has no scalar field '" + name +
                           "'; available: " + names);
    }
    out.name = derived;
    out.derived = true;
    out.values.resize(nv);
    const auto [lo, hi] = VertexBounds(mesh);
    const double c[3] = {(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, (lo[2] + hi[2]) / 2};
    for (uint32_t v = 0; v < nv; ++v) {
      const double* p = mesh.position(v);
      out.values[v] = static_cast<float>(axis >= 0 ? p[axis]
                                                   : std::sqrt((p[0] - c[0]) * (p[0] - c[0]) +
                                                               (p[1] - c[1]) * (p[1] - c[1]) +
                                                               (p[2] - c[2]) * (p[2] - c[2])));
    }
  }
  out.lo = std::numeric_limits<double>::infinity();
  out.hi = -out.lo;
  for (float x : out.values) {
    if (!std::isfinite(x))
      return Status::Error(mesh.source + ": scalar '" + out.name +
                           "' has a non-finite value; pick another with --field");
    out.lo = std::min(out.lo, double(x));
    out.hi = std::max(out.hi, double(x));
  }
  if (out.values.empty()) out.lo = out.hi = 0;
  return out;
}

}  // namespace xmpvo
