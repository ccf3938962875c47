// SPDX-License-Identifier: Apache-2.0
#include "engine/io/tetgen_format.h"

#include <charconv>
#include <cstdint>
#include <new>
#include <stdexcept>
#include <string>
#include <vector>

#include "engine/io/file_bytes.h"
#include "engine/io/parse_error.h"
#include "engine/io/text_scanner.h"
#include "engine/util/check.h"

namespace xmpvo {

namespace {

constexpr uint64_t kMaxCount = 0xFFFFFFFEu;  // 32-bit indices

// TetGen allows '#' comments anywhere on a line; blanking them keeps offsets and lines.
std::string WithoutComments(std::string_view bytes) {
  std::string text(bytes);
  for (size_t i = 0; i < text.size(); ++i) {
    if (text[i] != '#') continue;
    while (i < text.size() && text[i] != '\n') text[i++] = ' ';
  }
  return text;
}

// Fails unless `count` lines of `values_each` whitespace-separated values fit in `left` bytes.
void CheckFits(const TextScanner& ts, uint64_t count, uint64_t values_each, uint64_t left,
               const char* what) {
  const uint64_t min_bytes = 2 * values_each;  // one digit and one separator per value
  if (values_each > left || (count > 0 && min_bytes > 0 && count > left / min_bytes + 1))
    ts.Fail("the header declares " + std::to_string(count) + " " + what + " of " +
            std::to_string(values_each) +
            " values each, more than the rest of the file can hold (truncated or corrupt file?)");
  if (count > kMaxCount) ts.Fail(std::string("too many ") + what + " for 32-bit indices");
}

void ExpectNothingMore(TextScanner& ts, uint64_t count, const char* what) {
  if (!ts.AtEnd())
    ts.Fail("unexpected '" + Printable(ts.PeekToken()) + "' after the " + std::to_string(count) +
            " " + what + " the header declares");
}

RawMesh ReadTetGen(std::string_view node_bytes, const std::string& node_name,
                   std::string_view ele_bytes, const std::string& ele_name) {
  RawMesh raw;
  raw.source = node_name;

  // .node: "n dim nattr nmarkers", then "id x y z attr... [marker]".
  const std::string node_text = WithoutComments(node_bytes);
  TextScanner ns(node_text, node_name);
  if (ns.AtEnd())
    ns.Fail("empty file; expected the TetGen .node header 'points 3 attributes markers'");
  const uint64_t n = ns.Unsigned("number of points");
  const uint64_t dim = ns.Unsigned("dimension");
  const uint64_t nattr = ns.Unsigned("number of attributes");
  const uint64_t nmark = ns.Unsigned("number of boundary markers");
  if (dim != 3) ns.Fail("dimension is " + std::to_string(dim) + "; xmpvo reads 3D meshes only");
  if (nmark > 1)
    ns.Fail("number of boundary markers is " + std::to_string(nmark) + "; TetGen writes 0 or 1");
  CheckFits(ns, n, 4 + nattr + nmark, node_text.size() - ns.pos(), "points");
  raw.positions.reserve(3 * n);
  for (uint64_t a = 0; a < nattr; ++a)
    raw.fields.push_back({"attr" + std::to_string(a), std::vector<float>(n, 0.0f)});
  int64_t base = 0;
  for (uint64_t i = 0; i < n; ++i) {
    int64_t id = ns.Int("point number");
    if (i == 0) {
      if (id != 0 && id != 1)
        ns.Fail("the first point is numbered " + std::to_string(id) +
                "; TetGen numbers points from 0 or 1");
      base = id;
    } else if (id != base + static_cast<int64_t>(i)) {
      ns.Fail("point number " + std::to_string(id) + " out of sequence; expected " +
              std::to_string(base + static_cast<int64_t>(i)));
    }
    raw.positions.push_back(ns.FiniteDouble("x coordinate"));
    raw.positions.push_back(ns.FiniteDouble("y coordinate"));
    raw.positions.push_back(ns.FiniteDouble("z coordinate"));
    for (uint64_t a = 0; a < nattr; ++a)
      raw.fields[a].values[i] = static_cast<float>(ns.Double("point attribute"));
    for (uint64_t m = 0; m < nmark; ++m) ns.Int("boundary marker");
  }
  ExpectNothingMore(ns, n, "points");

  // .ele: "n nodes_per_tet nattr", then "id v0 v1 v2 v3 [6 more] [attr...]".
  const std::string ele_text = WithoutComments(ele_bytes);
  TextScanner es(ele_text, ele_name);
  if (es.AtEnd()) es.Fail("empty file; expected the TetGen .ele header 'tetrahedra 4 attributes'");
  const uint64_t ntet = es.Unsigned("number of tetrahedra");
  const uint64_t per = es.Unsigned("nodes per tetrahedron");
  const uint64_t eattr = es.Unsigned("number of attributes");
  if (per != 4 && per != 10)
    es.Fail("nodes per tetrahedron is " + std::to_string(per) + "; TetGen writes 4 or 10");
  CheckFits(es, ntet, 1 + per + eattr, ele_text.size() - es.pos(), "tetrahedra");
  raw.tets.reserve(4 * ntet);
  for (uint64_t t = 0; t < ntet; ++t) {
    int64_t id = es.Int("tetrahedron number");
    for (uint64_t k = 0; k < per; ++k) {
      int64_t v = es.Int("point number");
      if (v < base || v - base >= static_cast<int64_t>(n))
        es.Fail("tetrahedron " + std::to_string(id) + " uses point " + std::to_string(v) +
                ", but " + node_name + " numbers its " + std::to_string(n) + " points from " +
                std::to_string(base) + " to " + std::to_string(base + static_cast<int64_t>(n) - 1));
      if (k < 4) raw.tets.push_back(static_cast<uint32_t>(v - base));
    }
    for (uint64_t a = 0; a < eattr; ++a) es.Double("tetrahedron attribute");
  }
  ExpectNothingMore(es, ntet, "tetrahedra");
  if (per == 10)
    raw.notes.push_back("read " + std::to_string(ntet) + " 10-node tetrahedra as their 4 corners");
  if (eattr > 0)
    raw.notes.push_back("ignored " + std::to_string(eattr) +
                        " region attribute(s) per tetrahedron in " + ele_name);
  return raw;
}

void AppendNumber(std::string& out, double v) {
  char buf[32];
  auto [end, ec] = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general, 17);
  XMPVO_CHECK(ec == std::errc());
  out.append(buf, end);
}

void AppendNumber(std::string& out, float v) {
  char buf[32];
  auto [end, ec] = std::to_chars(buf, buf + sizeof buf, v);  // shortest that round-trips
  XMPVO_CHECK(ec == std::errc());
  out.append(buf, end);
}

void AppendNumber(std::string& out, uint64_t v) {
  char buf[24];
  auto [end, ec] = std::to_chars(buf, buf + sizeof buf, v);
  XMPVO_CHECK(ec == std::errc());
  out.append(buf, end);
}

// One line of printable text, for comments.
std::string OneLine(const std::string& s) {
  std::string out;
  for (char c : s) out += (c >= 32 && c < 127) ? c : '?';
  return out;
}

}  // namespace

Status CheckTetGenHead(std::string_view head, const std::string& name) {
  const std::string_view first = FirstHeadToken(head, true);
  if (first.empty() || LooksNumeric(first)) return Status::Ok();
  return Status::Error(name + ":1: not a TetGen file: expected its header line of numbers, found '" +
                       Printable(first) + "'");
}

Result<RawMesh> ParseTetGen(std::string_view node_bytes, const std::string& node_name,
                            std::string_view ele_bytes, const std::string& ele_name) {
  return CatchParseErrors(node_name, [&]() -> Result<RawMesh> {
    return ReadTetGen(node_bytes, node_name, ele_bytes, ele_name);
  });
}

Status WriteTetGen(const TetMesh& mesh, const std::string& prefix) {
  const uint64_t nv = mesh.num_vertices();
  const uint64_t nt = mesh.num_tets();
  for (const ScalarField& f : mesh.fields) XMPVO_CHECK_EQ(f.values.size(), nv);

  std::string node;
  node.reserve(nv * (20 * 3 + 12 * mesh.fields.size() + 10) + 256);
  node += "# written by xmpvo from " + OneLine(mesh.source) + "\n";
  if (!mesh.fields.empty()) {
    node += "# attributes:";
    for (const ScalarField& f : mesh.fields) {
      node += ' ';
      node += OneLine(f.name);
    }
    node += "\n";
  }
  AppendNumber(node, nv);
  node += " 3 ";
  AppendNumber(node, static_cast<uint64_t>(mesh.fields.size()));
  node += " 0\n";
  for (uint64_t v = 0; v < nv; ++v) {
    AppendNumber(node, v);
    for (int k = 0; k < 3; ++k) {
      node += ' ';
      AppendNumber(node, mesh.positions[3 * v + k]);
    }
    for (const ScalarField& f : mesh.fields) {
      node += ' ';
      AppendNumber(node, f.values[v]);
    }
    node += '\n';
  }

  std::string ele;
  ele.reserve(nt * 48 + 256);
  ele += "# written by xmpvo from " + OneLine(mesh.source) + "\n";
  AppendNumber(ele, nt);
  ele += " 4 0\n";
  for (uint64_t t = 0; t < nt; ++t) {
    AppendNumber(ele, t);
    for (int k = 0; k < 4; ++k) {
      ele += ' ';
      AppendNumber(ele, static_cast<uint64_t>(mesh.tet_vertex[4 * t + k]));
    }
    ele += '\n';
  }

  // Both or neither: a .node beside a stale or missing .ele would be a different mesh.
  return WriteFilesAtomic({{prefix + ".node", node}, {prefix + ".ele", ele}});
}

}  // namespace xmpvo
