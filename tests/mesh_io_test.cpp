// SPDX-License-Identifier: Apache-2.0
// LoadMesh's check of a file's first bytes (each reader's Check*Head) against the readers
// themselves: the real meshes pass it, and a seeded fuzz of their first bytes shows it
// never refuses a file its reader would accept, so checking early changes no verdict.
#include "engine/io/mesh_io.h"

#include <functional>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "engine/io/file_bytes.h"
#include "engine/io/gmsh_format.h"
#include "engine/io/tetgen_format.h"
#include "engine/io/ucd_format.h"
#include "engine/io/vtk_legacy_format.h"
#include "engine/io/vtu_format.h"
#include "reader_test_util.h"

namespace xmpvo {
namespace {

using Check = Status (*)(std::string_view, const std::string&);
using Parse = std::function<Result<RawMesh>(std::string_view, const std::string&)>;

struct Format {
  const char* file;
  Check check;
  Parse parse;
};

std::vector<Format> Formats() {
  const std::string ele = test::ReadShared("hinge.ele");
  return {{"post.vtk", CheckVtkLegacyHead, ParseVtkLegacy},
          {"ossicles.vtu", CheckVtuHead, ParseVtu},
          {"t5_voids_50k.msh", CheckGmshHead, ParseGmsh},
          {"spx.inp", CheckUcdHead, ParseUcd},
          {"hinge.node", CheckTetGenHead,
           [ele](std::string_view node, const std::string& name) {
             return ParseTetGen(node, name, ele, "hinge.ele");
           }}};
}

TEST(MeshHeadCheck, RealMeshesPassAndTheReaderAgreesWithEveryRefusal) {
  std::mt19937 rng(4096);
  int refused = 0;
  for (const Format& f : Formats()) {
    const std::string bytes = test::ReadShared(f.file);
    ASSERT_FALSE(bytes.empty()) << f.file;
    const std::string_view head = std::string_view(bytes).substr(0, kHeadBytes);
    ASSERT_TRUE(f.check(head, f.file).ok()) << f.check(head, f.file).message();
    for (int i = 0; i < 30; ++i) {
      std::string variant = bytes;
      // 1 to 3 bytes of the first 48 (the magic, the first line) overwritten.
      const int n = 1 + int(rng() % 3);
      for (int k = 0; k < n; ++k) variant[rng() % 48] = "\0 #<$x9-\n"[rng() % 9];
      const Status s = f.check(std::string_view(variant).substr(0, kHeadBytes), f.file);
      if (s.ok()) continue;
      ++refused;
      EXPECT_EQ(s.message().rfind(f.file, 0), 0u) << s.message();
      const Result<RawMesh> r = f.parse(variant, f.file);
      EXPECT_FALSE(r.ok()) << f.file << " variant " << i << ": the head check refused ("
                           << s.message() << ") what the reader accepts";
    }
  }
  EXPECT_GT(refused, 20);
}

}  // namespace
}  // namespace xmpvo
