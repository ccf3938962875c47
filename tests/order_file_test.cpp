// SPDX-License-Identifier: Apache-2.0
// Order files: round trip by input cell index, and every error with its line.
#include "engine/sort/order_file.h"

#include <algorithm>
#include <fstream>
#include <numeric>
#include <random>

#include <gtest/gtest.h>

#include "engine/io/mesh_io.h"
#include "engine/mesh/raw_mesh.h"

namespace xmpvo {
namespace {

bool Contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

std::string TempFile(const std::string& name, const std::string& text) {
  const std::string path = testing::TempDir() + "/" + name;
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

// Three tets sharing vertex 0; input cell 1 repeats a vertex (degenerate).
TetMesh SmallMeshWithADegenerateCell() {
  RawMesh raw;
  raw.source = "small";
  raw.positions = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 1, 1};
  raw.tets = {0, 1, 2, 3, 0, 1, 1, 2, 1, 2, 3, 4};
  Result<TetMesh> mesh = FinishMesh(std::move(raw));
  EXPECT_TRUE(mesh.ok()) << mesh.message();
  return std::move(mesh).value();
}

TEST(OrderFile, RoundTripKeepsTheOrderOfAReorderedMesh) {
  Result<TetMesh> mesh =
      LoadMesh("builtin:box,cells=1000");  // Hilbert-reordered: tet != input index
  ASSERT_TRUE(mesh.ok()) << mesh.message();
  std::vector<uint32_t> order(mesh->num_tets());
  std::iota(order.begin(), order.end(), 0u);
  std::shuffle(order.begin(), order.end(), std::mt19937(7));
  const std::string path = testing::TempDir() + "/order_roundtrip.txt";
  ASSERT_TRUE(WriteOrderFile(mesh.value(), order, path).ok());
  Result<std::vector<uint32_t>> back = ReadOrderFile(mesh.value(), path);
  ASSERT_TRUE(back.ok()) << back.message();
  EXPECT_EQ(back.value(), order);

  // The file names input indices: the first line after the header is tet_input[order[0]].
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line) && line[0] == '#') {
  }
  EXPECT_EQ(line, std::to_string(mesh->tet_input[order[0]]));
}

TEST(OrderFile, CommentsBlankLinesAndSpacesAreAccepted) {
  TetMesh mesh = SmallMeshWithADegenerateCell();
  ASSERT_EQ(mesh.num_tets(), 2u);
  Result<std::vector<uint32_t>> order =
      ParseOrder(mesh, "# header\n\n  2 \r\n# more\n0\n", "o.txt");
  ASSERT_TRUE(order.ok()) << order.message();
  ASSERT_EQ(order->size(), 2u);
  EXPECT_EQ(mesh.tet_input[order.value()[0]], 2u);
  EXPECT_EQ(mesh.tet_input[order.value()[1]], 0u);
}

TEST(OrderFile, DegenerateCellsAreAcceptedAndDropped) {
  TetMesh mesh = SmallMeshWithADegenerateCell();
  ASSERT_EQ(mesh.degenerate_cells.size(), 1u);
  ASSERT_EQ(mesh.degenerate_cells[0].input_index, 1u);
  Result<std::vector<uint32_t>> order = ParseOrder(mesh, "2\n1\n0\n", "o.txt");
  ASSERT_TRUE(order.ok()) << order.message();
  EXPECT_EQ(order->size(), 2u);
}

TEST(OrderFile, MissingCellsAreAllowed) {
  TetMesh mesh = SmallMeshWithADegenerateCell();
  Result<std::vector<uint32_t>> order = ParseOrder(mesh, "2\n", "o.txt");
  ASSERT_TRUE(order.ok()) << order.message();
  EXPECT_EQ(order->size(), 1u);
  EXPECT_TRUE(ParseOrder(mesh, "", "o.txt").ok());
}

TEST(OrderFile, NotANumberNamesFileAndLine) {
  TetMesh mesh = SmallMeshWithADegenerateCell();
  for (const char* bad : {"0\n# ok\nx7\n", "0\n\n-1\n", "0\n\n2 2\n", "0\n\n1.5\n"}) {
    Result<std::vector<uint32_t>> r = ParseOrder(mesh, bad, "o.txt");
    ASSERT_FALSE(r.ok()) << bad;
    EXPECT_TRUE(Contains(r.message(), "o.txt:3:")) << r.message();
    EXPECT_TRUE(Contains(r.message(), "expected a cell index")) << r.message();
  }
}

TEST(OrderFile, OutOfRangeSaysHowManyCells) {
  TetMesh mesh = SmallMeshWithADegenerateCell();
  for (const char* bad : {"0\n3\n", "0\n99999999999999999999999\n"}) {
    Result<std::vector<uint32_t>> r = ParseOrder(mesh, bad, "o.txt");
    ASSERT_FALSE(r.ok());
    EXPECT_TRUE(Contains(r.message(), "o.txt:2:")) << r.message();
    EXPECT_TRUE(Contains(r.message(), "out of range")) << r.message();
    EXPECT_TRUE(Contains(r.message(), "has 3 cells")) << r.message();
  }
}

TEST(OrderFile, DuplicateNamesBothLines) {
  TetMesh mesh = SmallMeshWithADegenerateCell();
  Result<std::vector<uint32_t>> r = ParseOrder(mesh, "# h\n2\n0\n2\n", "o.txt");
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(Contains(r.message(), "o.txt:4:")) << r.message();
  EXPECT_TRUE(Contains(r.message(), "lines 2 and 4")) << r.message();
  // A degenerate cell listed twice is a duplicate too.
  EXPECT_FALSE(ParseOrder(mesh, "1\n1\n", "o.txt").ok());
}

TEST(OrderFile, FileErrorsNameTheFile) {
  TetMesh mesh = SmallMeshWithADegenerateCell();
  Result<std::vector<uint32_t>> r = ReadOrderFile(mesh, "/nonexistent/order.txt");
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(Contains(r.message(), "/nonexistent/order.txt")) << r.message();
  const std::string path = TempFile("order_bad.txt", "0\nzz\n");
  r = ReadOrderFile(mesh, path);
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(Contains(r.message(), path + ":2:")) << r.message();
}

TEST(OrderFile, WriteRefusesABadOrder) {
  TetMesh mesh = SmallMeshWithADegenerateCell();
  const std::string path = testing::TempDir() + "/order_refused.txt";
  EXPECT_FALSE(WriteOrderFile(mesh, {0, 0}, path).ok());
  EXPECT_FALSE(WriteOrderFile(mesh, {5}, path).ok());
  EXPECT_FALSE(WriteOrderFile(mesh, {0}, "/nonexistent/dir/order.txt").ok());
}

}  // namespace
}  // namespace xmpvo
