// SPDX-License-Identifier: Apache-2.0
// Shared helpers of the mesh-reader tests: reading a real mesh, checking a RawMesh is
// self-consistent, finding notes and lines, editing hand-made files, and a fuzz driver that
// feeds truncated and garbled variants of a file to a reader.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <random>
#include <string>
#include <string_view>
#include <vector>

#include <gtest/gtest.h>

#include "engine/io/file_bytes.h"
#include "engine/mesh/raw_mesh.h"
#include "test_paths.h"

namespace xmpvo::test {

// The bytes of SharedMesh(name); a failed read is a test failure and gives "".
inline std::string ReadShared(const std::string& name) {
  Result<std::string> bytes = ReadFileBytes(SharedMesh(name));
  EXPECT_TRUE(bytes.ok()) << bytes.message();
  return bytes.ok() ? bytes.value() : std::string();
}

// Every index in range, every field the right size.
inline void ExpectConsistent(const RawMesh& raw) {
  const uint64_t nv = raw.num_vertices();
  ASSERT_EQ(raw.positions.size() % 3, 0u);
  ASSERT_EQ(raw.tets.size() % 4, 0u);
  for (uint32_t v : raw.tets) ASSERT_LT(v, nv);
  for (uint32_t v : raw.cell_vertex) ASSERT_LT(v, nv);
  if (!raw.tet_cell.empty()) {
    ASSERT_EQ(raw.tet_cell.size(), raw.tets.size() / 4);
  }
  for (const ScalarField& f : raw.fields) ASSERT_EQ(f.values.size(), nv) << f.name;
  // Cell fields: one value per volume cell read (a structured grid's: per grid cell).
  if (raw.tet_cell.empty() || !raw.cell_shape.empty()) {
    const uint64_t cells = raw.cell_shape.empty() ? raw.num_tets() : raw.cell_shape.size();
    for (const ScalarField& f : raw.cell_fields) ASSERT_EQ(f.values.size(), cells) << f.name;
  }
}

// The corners of every tetrahedron a reader read, in file order, whether it kept them in
// raw.tets or, beside cells of other shapes, in raw.cell_vertex.
inline std::vector<uint32_t> TetCorners(const RawMesh& raw) {
  if (raw.cell_shape.empty()) return raw.tets;
  std::vector<uint32_t> out;
  size_t at = 0;
  for (CellShape s : raw.cell_shape) {
    if (IsTet(s))
      out.insert(out.end(), raw.cell_vertex.begin() + long(at),
                 raw.cell_vertex.begin() + long(at + 4));
    at += static_cast<size_t>(CornerCount(s));
  }
  return out;
}

// How many volume cells of shape `s` a reader read by their corners.
inline uint64_t CellCount(const RawMesh& raw, CellShape s) {
  if (raw.cell_shape.empty()) return IsTet(s) ? raw.num_tets() : 0;
  return static_cast<uint64_t>(std::count(raw.cell_shape.begin(), raw.cell_shape.end(), s));
}

// Whether some note contains `part`.
inline bool HasNote(const RawMesh& raw, const std::string& part) {
  for (const std::string& n : raw.notes)
    if (n.find(part) != std::string::npos) return true;
  return false;
}

// 1-based line of the first occurrence of `what` in `text` (which must contain it).
inline int LineOf(const std::string& text, const std::string& what) {
  size_t at = text.find(what);
  return 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<long>(at), '\n'));
}

// `s` with the first `from` replaced by `to`; a missing `from` is a test failure.
inline std::string Replace(std::string s, const std::string& from, const std::string& to) {
  size_t at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) s.replace(at, from.size(), to);
  return s;
}

// Whether `r` is an error whose message starts with `prefix` (the file name, maybe with
// its line) and contains `part`; for EXPECT_TRUE, which then prints what was wrong.
inline ::testing::AssertionResult FailsWith(const Result<RawMesh>& r, const std::string& prefix,
                                            const std::string& part) {
  if (r.ok())
    return ::testing::AssertionFailure() << "parsed; expected an error with '" << part << "'";
  if (r.message().rfind(prefix, 0) != 0)
    return ::testing::AssertionFailure()
           << "does not start with '" << prefix << "': " << r.message();
  if (r.message().find(part) == std::string::npos)
    return ::testing::AssertionFailure() << "does not contain '" << part << "': " << r.message();
  return ::testing::AssertionSuccess();
}

// A string literal as a view of all its characters, embedded NULs included.
template <size_t N>
constexpr std::string_view AllChars(const char (&s)[N]) {
  return std::string_view(s, N - 1);
}

// How FuzzReader makes its variants and what it demands of each parse: one per format.
struct FuzzStyle {
  // Where cuts fall: every other cut, or the first quarter of them, lands in the first
  // `cut_head` bytes (where the headers are); the rest anywhere in the file.
  enum class HeadCuts { kEveryOther, kFirstQuarter } head_cuts = HeadCuts::kEveryOther;
  size_t cut_head = 2048;
  size_t garble_head = 2048;  // odd-numbered garbles stay in the first garble_head bytes
  // Half the overwritten bytes are random, half drawn from these (NUL may be among them).
  std::string_view noise;
  // A failed parse's message must start with one of these; empty: with the file name.
  std::vector<std::string> prefixes = {};
  bool expect_consistent = true;  // a successful parse must pass ExpectConsistent
};

// Parses `cuts` truncated variants of `bytes` and `garbles` variants with 1 to 8 bytes
// overwritten, as `parse(std::string_view variant, name) -> Result<RawMesh>`; each must
// succeed or fail with a message that starts with an accepted prefix (a crash, hang or
// exception fails the test). All positions and bytes come from std::mt19937(seed), so the
// same arguments give the same variants.
template <class Parse>
void FuzzReader(std::string_view bytes, const std::string& name, int cuts, int garbles,
                uint32_t seed, const FuzzStyle& style, Parse&& parse) {
  ASSERT_FALSE(bytes.empty()) << name << ": nothing to fuzz";
  ASSERT_FALSE(style.noise.empty()) << name;
  const std::vector<std::string> prefixes =
      style.prefixes.empty() ? std::vector<std::string>{name} : style.prefixes;
  auto check = [&](std::string_view variant, const char* kind, size_t where) {
    Result<RawMesh> r = parse(variant, name);
    if (r.ok()) {
      if (style.expect_consistent) ExpectConsistent(r.value());
      return;
    }
    const bool named = std::any_of(prefixes.begin(), prefixes.end(), [&](const std::string& p) {
      return r.message().rfind(p, 0) == 0;
    });
    ASSERT_TRUE(named) << name << ": " << kind << " at " << where << ": " << r.message();
  };
  std::mt19937 rng(seed);
  const size_t cut_head = std::min(bytes.size(), style.cut_head);
  const size_t garble_head = std::min(bytes.size(), style.garble_head);
  for (int i = 0; i < cuts; ++i) {
    const bool in_head =
        style.head_cuts == FuzzStyle::HeadCuts::kEveryOther ? i % 2 != 0 : i < cuts / 4;
    const size_t cut = in_head ? rng() % cut_head : rng() % bytes.size();
    check(bytes.substr(0, cut), "cut", cut);
  }
  for (int i = 0; i < garbles; ++i) {
    std::string variant(bytes);
    const int n = 1 + static_cast<int>(rng() % 8);
    size_t first = 0;
    for (int k = 0; k < n; ++k) {
      const size_t at = (i % 2 != 0) ? rng() % garble_head : rng() % bytes.size();
      if (k == 0) first = at;
      // The draw order (position, random or noise, value) is part of what fixes the inputs.
      variant[at] =
          (rng() % 2) ? static_cast<char>(rng()) : style.noise[rng() % style.noise.size()];
    }
    check(variant, "garble", first);
  }
}

}  // namespace xmpvo::test
