// SPDX-License-Identifier: Apache-2.0
#include "engine/io/plot3d_format.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <optional>
#include <vector>

#include "engine/io/byte_reader.h"
#include "engine/io/file_bytes.h"
#include "engine/io/parse_error.h"
#include "engine/mesh/structured_grid.h"

namespace xmpvo {

namespace {

struct Layout {
  bool big = false, dbl = false, records = false, iblank = false, multi = false;
  int real() const { return dbl ? 8 : 4; }
  std::string Describe() const {
    return std::string(big ? "big" : "little") + "-endian, " + (dbl ? "double" : "single") +
           " precision, " + (records ? "Fortran record markers" : "no record markers") + ", " +
           (iblank ? "IBlank" : "no IBlank") + ", " + (multi ? "multi-block" : "single block");
  }
};

using Dims = std::array<uint64_t, 3>;

// The block count and dimensions a layout reads from the header; false when they are not
// plausible for a file of `file_size` bytes. `bytes` is the file or only its first bytes:
// when the header runs past them, `*past_end` is set (the header cannot be judged yet).
// `pos` is left after the header.
bool ReadHeader(std::string_view bytes, uint64_t file_size, const Layout& l, std::vector<Dims>& dims,
                size_t& pos, bool* past_end = nullptr) {
  auto int_at = [&](size_t at, int64_t& v) {
    if (at + 4 > bytes.size()) {
      if (past_end && at + 4 <= file_size) *past_end = true;
      return false;
    }
    uint32_t u;
    std::memcpy(&u, bytes.data() + at, 4);
    if (l.big != (std::endian::native == std::endian::big)) u = ByteReader::ByteSwap(u);
    v = static_cast<int32_t>(u);
    return true;
  };
  pos = 0;
  int64_t nb = 1, m = 0;
  if (l.multi) {
    if (l.records && (!int_at(pos, m) || m != 4)) return false;
    pos += l.records ? 4 : 0;
    if (!int_at(pos, nb) || nb < 1 || static_cast<uint64_t>(nb) > file_size / 12) return false;
    pos += 4;
    if (l.records && (!int_at(pos, m) || m != 4)) return false;
    pos += l.records ? 4 : 0;
  }
  if (l.records && (!int_at(pos, m) || m != 12 * nb)) return false;
  pos += l.records ? 4 : 0;
  dims.assign(static_cast<size_t>(nb), Dims{});
  for (auto& d : dims)
    for (uint64_t& n : d) {
      int64_t v;
      if (!int_at(pos, v) || v < 1 || static_cast<uint64_t>(v) > file_size) return false;
      n = static_cast<uint64_t>(v);
      pos += 4;
    }
  if (l.records && (!int_at(pos, m) || m != 12 * nb)) return false;
  pos += l.records ? 4 : 0;
  return true;
}

uint64_t Points(const Dims& d) { return d[0] * d[1] * d[2]; }

// Bytes of a grid file with these blocks under layout `l` (saturating).
uint64_t GridBytes(const Layout& l, size_t header, const std::vector<Dims>& dims) {
  uint64_t total = header;
  for (const Dims& d : dims) {
    const uint64_t n = Points(d);
    if (n > (uint64_t(1) << 40)) return UINT64_MAX;
    total += n * (3 * l.real() + (l.iblank ? 4 : 0)) + (l.records ? 8 : 0);
  }
  return total;
}

std::vector<Layout> Candidates(const Plot3dOptions& o) {
  std::vector<Layout> out;
  for (int multi : {0, 1})
    for (int records : {0, 1})
      for (int big : {1, 0})
        for (int dbl : {0, 1})
          for (int iblank : {0, 1}) {
            Layout l{big != 0, dbl != 0, records != 0, iblank != 0, multi != 0};
            if ((o.big_endian && *o.big_endian != l.big) ||
                (o.double_precision && *o.double_precision != l.dbl) ||
                (o.records && *o.records != l.records) || (o.iblank && *o.iblank != l.iblank) ||
                (o.multi_grid && *o.multi_grid != l.multi))
              continue;
            out.push_back(l);
          }
  return out;
}

std::string DimsText(const std::vector<Dims>& dims);

// The layout whose header describes a grid of exactly `file_size` bytes, judged from the
// file's first bytes `head` (the whole file, or its start): nullopt after throwing nothing
// when the header runs past `head` and cannot be judged yet; throws when no layout fits.
std::optional<Layout> FindLayout(std::string_view head, uint64_t file_size, const std::string& name,
                                 const Plot3dOptions& o, std::vector<Dims>* dims_out,
                                 size_t* header_out) {
  std::string plausible;
  bool undecided = false;
  for (const Layout& l : Candidates(o)) {
    std::vector<Dims> dims;
    size_t header = 0;
    bool past_end = false;
    if (!ReadHeader(head, file_size, l, dims, header, &past_end)) {
      undecided = undecided || past_end;
      continue;
    }
    const uint64_t need = GridBytes(l, header, dims);
    if (need == file_size) {
      if (dims_out) *dims_out = dims;
      if (header_out) *header_out = header;
      return l;
    }
    if (plausible.empty())
      plausible = "read as " + l.Describe() + ", its header gives " + std::to_string(dims.size()) +
                  " block(s) of " + DimsText(dims) + " points, which need " +
                  std::to_string(need) + " bytes";
  }
  if (undecided) return std::nullopt;
  throw ParseError(
      name + ": byte 0: not a whole 3-D binary PLOT3D grid that xmpvo can read: " +
      (plausible.empty() ? std::string("no layout gives a plausible header")
                         : plausible + ", but the file has " + std::to_string(file_size)) +
      ". Force the layout with options after the file name, e.g. " + name +
      ",endian=big,precision=single,records=no,iblank=no,blocks=single (ASCII and 2-D "
      "PLOT3D are not read)");
}

std::string DimsText(const std::vector<Dims>& dims) {
  std::string s;
  for (size_t b = 0; b < dims.size() && b < 4; ++b)
    s += (b ? ", " : "") + std::to_string(dims[b][0]) + " x " + std::to_string(dims[b][1]) + " x " +
         std::to_string(dims[b][2]);
  if (dims.size() > 4) s += ", ...";
  return s;
}

class Plot3dReader {
 public:
  Plot3dReader(std::string_view grid, const std::string& grid_name, std::string_view q,
               const std::string& q_name, const Plot3dOptions& o)
      : grid_(grid), grid_name_(grid_name), q_(q), q_name_(q_name), o_(o) {}

  RawMesh Read() {
    raw_.source = grid_name_;
    DetectLayout();
    ReadGrid();
    if (!q_.empty()) ReadSolution();
    return std::move(raw_);
  }

 private:
  void DetectLayout() {
    // The whole file is here, so the header never runs past it: a layout or a throw.
    layout_ = FindLayout(grid_, grid_.size(), grid_name_, o_, &dims_, &pos_).value();
  }

  template <class T>
  T Int(ByteReader& r, const char* what) {
    return static_cast<T>(r.Read<int32_t>(layout_.big, what));
  }
  double Real(ByteReader& r, const char* what) {
    return layout_.dbl ? r.Read<double>(layout_.big, what)
                       : static_cast<double>(r.Read<float>(layout_.big, what));
  }
  void Marker(ByteReader& r, uint64_t expected, const char* what) {
    if (!layout_.records) return;
    const size_t at = r.offset();
    const int32_t m = r.Read<int32_t>(layout_.big, what);
    if (static_cast<uint64_t>(m) != expected)
      throw ParseError(r.file_name() + ": byte " + std::to_string(at) + ": " + what + " is " +
                       std::to_string(m) + ", expected " + std::to_string(expected));
  }

  void ReadGrid() {
    uint64_t total = 0;
    for (const Dims& d : dims_) total += Points(d);
    if (total >= kNoCell)
      throw ParseError(grid_name_ + ": " + std::to_string(total) +
                       " points are more than 32-bit indices can address");
    ByteReader r(grid_.substr(pos_), grid_name_, pos_);
    raw_.positions.reserve(3 * total);
    GridSplit split{o_.tets_per_hex};
    uint64_t first_cell = 0, blanked_cells = 0;
    for (size_t b = 0; b < dims_.size(); ++b) {
      const uint64_t n = Points(dims_[b]);
      const auto first_vertex = static_cast<uint32_t>(raw_.num_vertices());
      Marker(r, n * (3 * layout_.real() + (layout_.iblank ? 4 : 0)), "record marker");
      raw_.positions.resize(raw_.positions.size() + 3 * n);
      double* p = raw_.positions.data() + 3 * size_t(first_vertex);
      for (int axis = 0; axis < 3; ++axis)
        for (uint64_t i = 0; i < n; ++i) {
          const size_t at = r.offset();
          const double v = Real(r, "coordinate");
          if (!std::isfinite(v))
            throw ParseError(grid_name_ + ": byte " + std::to_string(at) + ": block " +
                             std::to_string(b + 1) + ", point " + std::to_string(i) +
                             ": coordinate is not finite (NaN or infinity)");
          p[3 * i + axis] = v;
        }
      std::vector<uint8_t> blanked;
      if (layout_.iblank) {
        blanked.resize(n);
        for (uint64_t i = 0; i < n; ++i) {
          const size_t at = r.offset();
          const int32_t v = r.Read<int32_t>(layout_.big, "IBlank");
          if (v < 0 || v > 2)
            throw ParseError(grid_name_ + ": byte " + std::to_string(at) + ": block " +
                             std::to_string(b + 1) + ", point " + std::to_string(i) + ": IBlank " +
                             std::to_string(v) +
                             " (expected 0 blanked, 1 in use, 2 interpolated); if the file has "
                             "no IBlank, say so with ,iblank=no");
          blanked[i] = v == 0;
        }
      }
      Marker(r, n * (3 * layout_.real() + (layout_.iblank ? 4 : 0)), "closing record marker");
      const Dims& d = dims_[b];
      const uint64_t cells =
          (d[0] > 1 && d[1] > 1 && d[2] > 1) ? (d[0] - 1) * (d[1] - 1) * (d[2] - 1) : 0;
      const uint64_t kept = AddGridBlock(raw_, d, first_vertex, blanked, first_cell, split);
      blanked_cells += cells - kept;
      first_cell += cells;
    }
    if (first_cell >= kNoCell)
      throw ParseError(grid_name_ + ": " + std::to_string(first_cell) +
                       " cells are more than 32-bit indices can address");
    raw_.notes.push_back("PLOT3D grid: " + layout_.Describe() + "; " +
                         std::to_string(dims_.size()) + " block(s) of " + DimsText(dims_) +
                         " points; hexahedra split into " + std::to_string(o_.tets_per_hex) +
                         " tetrahedra");
    if (blanked_cells > 0)
      raw_.notes.push_back("left out " + std::to_string(blanked_cells) +
                           " hexahedra with a blanked point (IBlank 0)");
  }

  void ReadSolution() {
    ByteReader r(q_, q_name_, 0);
    if (layout_.multi) {
      Marker(r, 4, "record marker");
      const int32_t nb = r.Read<int32_t>(layout_.big, "number of blocks");
      if (nb < 0 || static_cast<size_t>(nb) != dims_.size())
        r.Fail("the solution has " + std::to_string(nb) + " blocks, the grid " +
               std::to_string(dims_.size()));
      Marker(r, 4, "closing record marker");
    }
    Marker(r, 12 * dims_.size(), "record marker");
    for (size_t b = 0; b < dims_.size(); ++b) {
      Dims d;
      const size_t at = r.offset();
      for (uint64_t& n : d) {
        const int32_t v = r.Read<int32_t>(layout_.big, "dimension");
        n = v < 0 ? 0 : static_cast<uint64_t>(v);
      }
      if (d != dims_[b])
        throw ParseError(q_name_ + ": byte " + std::to_string(at) + ": block " +
                         std::to_string(b + 1) + " has " + DimsText({d}) +
                         " points but the grid's has " + DimsText({dims_[b]}) +
                         " (a solution of another grid, or another layout?)");
    }
    Marker(r, 12 * dims_.size(), "closing record marker");
    const size_t nv = raw_.num_vertices();
    ScalarField density{"density", {}}, momentum{"momentum_magnitude", {}}, energy{"energy", {}},
        pressure{"pressure", {}};
    for (ScalarField* f : {&density, &momentum, &energy, &pressure}) f->values.reserve(nv);
    double mach = 0, alpha = 0, re = 0, time = 0;
    for (size_t b = 0; b < dims_.size(); ++b) {
      const uint64_t n = Points(dims_[b]);
      Marker(r, 4 * uint64_t(layout_.real()), "record marker");
      mach = Real(r, "Mach number"), alpha = Real(r, "angle of attack");
      re = Real(r, "Reynolds number"), time = Real(r, "time");
      Marker(r, 4 * uint64_t(layout_.real()), "closing record marker");
      Marker(r, 5 * n * layout_.real(), "record marker");
      r.Need(5 * n * layout_.real(), ("block " + std::to_string(b + 1) + "'s solution").c_str());
      std::vector<double> q(5 * n);
      for (double& v : q) v = Real(r, "solution value");
      for (uint64_t i = 0; i < n; ++i) {
        const double rho = q[i], mx = q[n + i], my = q[2 * n + i], mz = q[3 * n + i],
                     e = q[4 * n + i];
        const double m2 = mx * mx + my * my + mz * mz;
        density.values.push_back(static_cast<float>(rho));
        momentum.values.push_back(static_cast<float>(std::sqrt(m2)));
        energy.values.push_back(static_cast<float>(e));
        pressure.values.push_back(
            static_cast<float>(rho != 0 ? (o_.gamma - 1) * (e - 0.5 * m2 / rho) : 0.0));
      }
      Marker(r, 5 * n * layout_.real(), "closing record marker");
    }
    for (ScalarField* f : {&density, &momentum, &energy, &pressure})
      raw_.fields.push_back(std::move(*f));
    char line[256];
    std::snprintf(line, sizeof line,
                  "PLOT3D solution %s: Mach %.4g, alpha %.4g, Re %.4g, time %.4g; pressure "
                  "with gamma %.3g",
                  q_name_.c_str(), mach, alpha, re, time, o_.gamma);
    raw_.notes.push_back(line);
    if (r.remaining() > 0)
      raw_.notes.push_back("ignored " + std::to_string(r.remaining()) +
                           " bytes after the solution in " + q_name_);
  }

  std::string_view grid_;
  const std::string& grid_name_;
  std::string_view q_;
  const std::string& q_name_;
  const Plot3dOptions& o_;
  Layout layout_;
  std::vector<Dims> dims_;
  size_t pos_ = 0;
  RawMesh raw_;
};

bool Yes(std::string_view v, bool& out) {
  if (v == "yes" || v == "true" || v == "1") return out = true, true;
  if (v == "no" || v == "false" || v == "0") return out = false, true;
  return false;
}

std::string Lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

}  // namespace

const char* Plot3dOptionsHelp() {
  return "  q=FILE|none          the solution file (default: NAMEq.bin beside NAMExyz.bin, NAME.q\n"
         "                       beside NAME.xyz; none: the grid alone); relative to the working\n"
         "                       directory, or in a job to the job file's folder\n"
         "  endian=big|little    byte order\n"
         "  precision=single|double\n"
         "  records=yes|no       Fortran record markers\n"
         "  iblank=yes|no        an IBlank per point (0 leaves out the cells it touches)\n"
         "  blocks=single|multi  a block count before the dimensions\n"
         "  split=5|6            tets per hexahedron (default 5)\n"
         "  gamma=G              ratio of specific heats for pressure (default 1.4)\n"
         "Settings not given are detected from the file sizes.";
}

Status SetPlot3dOption(std::string_view key, std::string_view value, Plot3dOptions& o) {
  bool b = false;
  const std::string bad = "PLOT3D option '" + std::string(key) + "=" + std::string(value) + "': ";
  if (key == "q") {
    o.q_file = std::string(value);
  } else if (key == "endian") {
    if (value != "big" && value != "little") return Status::Error(bad + "use endian=big or little");
    o.big_endian = value == "big";
  } else if (key == "precision") {
    if (value != "single" && value != "double")
      return Status::Error(bad + "use precision=single or double");
    o.double_precision = value == "double";
  } else if (key == "records" || key == "iblank") {
    if (!Yes(value, b)) return Status::Error(bad + "use " + std::string(key) + "=yes or no");
    (key == "records" ? o.records : o.iblank) = b;
  } else if (key == "blocks") {
    if (value != "single" && value != "multi")
      return Status::Error(bad + "use blocks=single or multi");
    o.multi_grid = value == "multi";
  } else if (key == "split") {
    if (value != "5" && value != "6") return Status::Error(bad + "use split=5 or 6");
    o.tets_per_hex = value == "5" ? 5 : 6;
  } else if (key == "gamma") {
    char* end = nullptr;
    const std::string v(value);
    const double g = std::strtod(v.c_str(), &end);
    if (v.empty() || *end != '\0' || !(g > 1.0) || !std::isfinite(g))
      return Status::Error(bad + "gamma must be a number above 1 (air: 1.4)");
    o.gamma = g;
  } else {
    return Status::Error(bad +
                         "unknown option; PLOT3D grids take q=FILE|none, endian=big|little, "
                         "precision=single|double, records=yes|no, iblank=yes|no, "
                         "blocks=single|multi, split=5|6, gamma=G");
  }
  return Status::Ok();
}

Result<Plot3dSpec> ParsePlot3dSpec(const std::string& spec) {
  std::error_code ec;
  size_t comma = std::filesystem::exists(spec, ec) ? std::string::npos : spec.find(',');
  Plot3dSpec out;
  out.grid = spec.substr(0, comma);
  while (comma != std::string::npos) {
    const size_t next = spec.find(',', comma + 1);
    const std::string item = spec.substr(comma + 1, next - comma - 1);
    const size_t eq = item.find('=');
    if (eq == std::string::npos)
      return Status::Error(spec + ": PLOT3D option '" + item +
                           "' is not key=value (e.g. " + out.grid + ",endian=big,q=FILE)");
    const std::string key = item.substr(0, eq), value = item.substr(eq + 1);
    if (Status s = SetPlot3dOption(key, value, out.options); !s.ok())
      return Status::Error(out.grid + ": " + s.message());
    if (key == "q" && value.empty())
      return Status::Error(out.grid + ": PLOT3D option 'q=' names no file; give q=FILE, or " +
                           "q=none for the grid alone");
    out.items.emplace_back(key, value);
    comma = next;
  }
  return out;
}

Result<std::string> ResolvePlot3dSpecPaths(const std::string& spec, const std::string& dir) {
  Result<Plot3dSpec> parsed = ParsePlot3dSpec(spec);
  if (!parsed.ok()) return parsed.status();
  auto resolve = [&](const std::string& path) {
    std::filesystem::path p(path);
    if (p.is_relative() && !dir.empty()) p = std::filesystem::path(dir) / p;
    return p.lexically_normal().string();
  };
  std::string out = resolve(parsed->grid);
  for (const auto& [key, value] : parsed->items)
    out += "," + key + "=" + (key == "q" && value != "none" ? resolve(value) : value);
  return out;
}

bool IsPlot3dGridName(const std::string& path) {
  const std::string ext = Lower(std::filesystem::path(path).extension().string());
  return ext == ".xyz" || ext == ".bin" || ext == ".x" || ext == ".g" || ext == ".p3d";
}

std::string Plot3dSolutionBeside(const std::string& grid_path) {
  const std::filesystem::path p(grid_path);
  const std::string stem = p.stem().string(), ext = p.extension().string();
  const std::filesystem::path dir = p.parent_path();
  std::vector<std::string> names;
  const std::string lower = Lower(stem);
  if (lower.size() > 3 && lower.compare(lower.size() - 3, 3, "xyz") == 0) {
    const std::string base = stem.substr(0, stem.size() - 3);
    names.push_back(base + "q" + ext);
    names.push_back(base + ".q");
  }
  names.push_back(stem + ".q");
  names.push_back(stem + "q" + ext);
  std::error_code ec;
  for (const std::string& n : names) {
    const std::filesystem::path q = dir / n;
    if (q != p && std::filesystem::is_regular_file(q, ec)) return q.string();
  }
  return {};
}

Result<RawMesh> ParsePlot3d(std::string_view grid, const std::string& grid_name, std::string_view q,
                            const std::string& q_name, const Plot3dOptions& options) {
  return CatchParseErrors(grid_name, [&]() -> Result<RawMesh> {
    return Plot3dReader(grid, grid_name, q, q_name, options).Read();
  });
}

Result<RawMesh> ReadPlot3d(const std::string& grid_path, const Plot3dOptions& options) {
  // PLOT3D has no magic: the header's dimensions must give the file's size exactly, which
  // the first bytes and the size decide, so a huge file of zeros is refused unread.
  std::error_code ec;
  const uintmax_t size = std::filesystem::file_size(grid_path, ec);
  Result<std::string> grid = ReadFileBytes(grid_path, [&](std::string_view head) {
    if (ec) return Status::Ok();  // not a regular file: ReadFileBytes says so
    return CatchParseErrors(grid_path, [&]() -> Status {
      FindLayout(head, size, grid_path, options, nullptr, nullptr);
      return Status::Ok();
    });
  });
  if (!grid.ok()) return grid.status();
  std::string q_path = options.q_file == "none" ? std::string()
                       : options.q_file.empty() ? Plot3dSolutionBeside(grid_path)
                                                : options.q_file;
  std::string q_bytes;
  if (!q_path.empty()) {
    Result<std::string> q = ReadFileBytes(q_path);
    if (!q.ok()) return q.status();
    q_bytes = std::move(q).value();
    if (q_bytes.empty()) return Status::Error(q_path + ": byte 0: empty PLOT3D solution file");
  }
  return ParsePlot3d(grid.value(), grid_path, q_bytes, q_path, options);
}

}  // namespace xmpvo
