// SPDX-License-Identifier: Apache-2.0
// .npy orders: the exact bytes of the NumPy format 1.0 header, round trips by input index,
// NumPy itself reading the file (where /usr/bin/python3 has numpy), and every refusal of a
// damaged or foreign file with its byte offset.
#include <cstdlib>
#include <fstream>
#include <numeric>
#include <random>

#include <gtest/gtest.h>

#include "engine/io/file_bytes.h"
#include "engine/io/mesh_io.h"
#include "engine/mesh/raw_mesh.h"
#include "engine/sort/order_file.h"
#include "engine/util/fnv_hash.h"

namespace xmpvo {
namespace {

bool Contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

TetMesh ShuffledBox(std::vector<uint32_t>* order) {
  Result<TetMesh> mesh = LoadMesh("builtin:box,cells=1000");  // Hilbert-reordered
  EXPECT_TRUE(mesh.ok()) << mesh.message();
  order->resize(mesh->num_tets());
  std::iota(order->begin(), order->end(), 0u);
  std::shuffle(order->begin(), order->end(), std::mt19937(11));
  return std::move(mesh).value();
}

uint32_t Le32(const std::string& b, size_t at) {
  uint32_t v = 0;
  for (int k = 0; k < 4; ++k) v |= uint32_t(static_cast<unsigned char>(b[at + k])) << (8 * k);
  return v;
}

// A .npy file of `count` entries of `descr` holding `values` (little-endian, `item` bytes).
std::string Npy(const std::string& descr, const std::string& shape,
                const std::vector<int64_t>& values, int item) {
  std::string header = "{'descr': '";  // appended: GCC 12 warns falsely (-Wrestrict) on "..." +
  header += descr;
  header += "', 'fortran_order': False, 'shape': ";
  header += shape;
  header += ", }";
  header.append((64 - (10 + header.size() + 1) % 64) % 64, ' ');
  header += '\n';
  std::string b("\x93NUMPY", 6);
  for (char c : {char(1), char(0), char(header.size() & 0xff), char(header.size() >> 8)})
    b.push_back(c);
  b += header;
  for (int64_t v : values)
    for (int k = 0; k < item; ++k) b.push_back(char((uint64_t(v) >> (8 * k)) & 0xff));
  return b;
}

TEST(OrderNpy, HeaderIsNumpyFormat1WithInputIndices) {
  std::vector<uint32_t> order;
  const TetMesh mesh = ShuffledBox(&order);
  Result<std::string> bytes = OrderNpyBytes(mesh, order, "o.npy");
  ASSERT_TRUE(bytes.ok()) << bytes.message();
  const std::string& b = bytes.value();
  EXPECT_EQ(b.substr(0, 6), std::string("\x93NUMPY", 6));
  EXPECT_EQ(b[6], 1);
  EXPECT_EQ(b[7], 0);
  const size_t header_len =
      size_t(static_cast<unsigned char>(b[8])) | size_t(static_cast<unsigned char>(b[9])) << 8;
  const size_t data = 10 + header_len;
  EXPECT_EQ(data % 64, 0u);
  const std::string header = b.substr(10, header_len);
  EXPECT_EQ(header.rfind("{'descr': '<u4', 'fortran_order': False, 'shape': (" +
                             std::to_string(order.size()) + ",), }",
                         0),
            0u)
      << header;
  EXPECT_EQ(header.back(), '\n');
  ASSERT_EQ(b.size(), data + 4 * order.size());
  for (size_t i = 0; i < order.size(); ++i)
    ASSERT_EQ(Le32(b, data + 4 * i), mesh.tet_input[order[i]]);
  // The checksum made in the same pass (what a job's sidecar records) is Fnv1a of the bytes.
  uint64_t checksum = 0;
  Result<std::string> again = OrderNpyBytes(mesh, order, "o.npy", &checksum);
  ASSERT_TRUE(again.ok()) << again.message();
  EXPECT_EQ(again.value(), b);
  EXPECT_EQ(checksum, Fnv1a(b.data(), b.size()));
  EXPECT_NE(checksum, Fnv1a(b.data(), b.size() - 1));
}

// The bytes are made in one pass with the checks: a tet out of range or listed twice is
// refused, naming the entry, wherever it lies (also in the last entries, past the lookahead).
TEST(OrderNpy, BytesRefuseATetOutOfRangeOrListedTwice) {
  std::vector<uint32_t> order;
  const TetMesh mesh = ShuffledBox(&order);
  const uint32_t n = mesh.num_tets();
  for (size_t at : {size_t(0), size_t(n / 2), size_t(n - 1)}) {
    std::vector<uint32_t> bad = order;
    bad[at] = n + 5;
    Result<std::string> b = OrderNpyBytes(mesh, bad, "o.npy");
    ASSERT_FALSE(b.ok());
    EXPECT_TRUE(Contains(b.message(), "o.npy: cannot write order: entry " + std::to_string(at) +
                                          " is tet " + std::to_string(n + 5) + " but the mesh has " +
                                          std::to_string(n) + " tets"))
        << b.message();
    bad = order;
    const size_t first = at == 0 ? 1 : 0;
    bad[at] = order[first];
    b = OrderNpyBytes(mesh, bad, "o.npy");
    ASSERT_FALSE(b.ok());
    const size_t second = std::max(at, first);
    EXPECT_TRUE(Contains(b.message(), "tet " + std::to_string(order[first]) +
                                          " is listed twice (entry " + std::to_string(second) + ")"))
        << b.message();
  }
}

TEST(OrderNpy, RoundTripAndReadOrderFileKnowsItByItsMagic) {
  std::vector<uint32_t> order;
  const TetMesh mesh = ShuffledBox(&order);
  const std::string path = testing::TempDir() + "/order_roundtrip.npy";
  ASSERT_TRUE(WriteOrder(mesh, order, path).ok());
  Result<std::vector<uint32_t>> back = ReadOrderFile(mesh, path);
  ASSERT_TRUE(back.ok()) << back.message();
  EXPECT_EQ(back.value(), order);
  // By content, not by name: the same bytes under another name read the same.
  const std::string other = testing::TempDir() + "/order_roundtrip.bin";
  ASSERT_TRUE(WriteFileAtomic(other, ReadFileBytes(path).value()).ok());
  EXPECT_EQ(ReadOrderFile(mesh, other).value(), order);
  // WriteOrder picks the format by extension: text for other names.
  const std::string text = testing::TempDir() + "/order_roundtrip.txt";
  ASSERT_TRUE(WriteOrder(mesh, order, text).ok());
  EXPECT_EQ(ReadFileBytes(text).value()[0], '#');
  EXPECT_TRUE(IsNpyPath("a/B.NPY"));
  EXPECT_FALSE(IsNpyPath("a.npy.txt"));
}

TEST(OrderNpy, NumpyReadsIt) {
  if (std::system("/usr/bin/python3 -c 'import numpy' >/dev/null 2>&1") != 0)
    GTEST_SKIP() << "/usr/bin/python3 has no numpy (Debian's python3-numpy)";
  std::vector<uint32_t> order;
  const TetMesh mesh = ShuffledBox(&order);
  const std::string path = testing::TempDir() + "/order_numpy.npy";
  ASSERT_TRUE(WriteOrderNpy(mesh, order, path).ok());
  const std::string out = testing::TempDir() + "/order_numpy.txt";
  const std::string cmd = "/usr/bin/python3 -c \"import numpy as np; a = np.load('" + path +
                          "'); assert a.dtype == np.uint32 and a.ndim == 1; "
                          "open('" +
                          out + "', 'w').write('\\n'.join(map(str, a.tolist())))\"";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  std::ifstream in(out);
  for (size_t i = 0; i < order.size(); ++i) {
    uint64_t v = ~0ull;
    in >> v;
    ASSERT_EQ(v, mesh.tet_input[order[i]]) << "entry " << i;
  }
}

TEST(OrderNpy, OtherIntegerTypesFromNumpyAreRead) {
  std::vector<uint32_t> order;
  const TetMesh mesh = ShuffledBox(&order);
  std::vector<int64_t> input;
  for (uint32_t t : order) input.push_back(mesh.tet_input[t]);
  std::string shape(1, '(');  // appended: GCC 12 warns falsely (-Wrestrict) on "(" + ...
  shape += std::to_string(input.size());
  shape += ",)";
  for (auto [descr, item] : {std::pair{"<i8", 8}, {"<u8", 8}, {"<i4", 4}}) {
    Result<std::vector<uint32_t>> r = ParseOrderNpy(mesh, Npy(descr, shape, input, item), "o.npy");
    ASSERT_TRUE(r.ok()) << descr << ": " << r.message();
    EXPECT_EQ(r.value(), order) << descr;
  }
}

TEST(OrderNpy, DamagedOrForeignFilesAreRefusedWithTheOffset) {
  std::vector<uint32_t> order;
  const TetMesh mesh = ShuffledBox(&order);
  const std::string good = OrderNpyBytes(mesh, order, "o.npy").value();
  auto refused = [&](const std::string& bytes, const std::string& part) {
    Result<std::vector<uint32_t>> r = ParseOrderNpy(mesh, bytes, "o.npy");
    ASSERT_FALSE(r.ok()) << part;
    EXPECT_TRUE(Contains(r.message(), "o.npy: ")) << r.message();
    EXPECT_TRUE(Contains(r.message(), part)) << r.message();
  };
  refused(good.substr(0, good.size() - 3), "truncated");
  refused(good.substr(0, 40), "truncated");
  refused(good.substr(0, 5), "magic");
  refused(good + "xxxx", "trailing bytes");
  refused("hello", "magic");
  std::string v9 = good;
  v9[6] = 9;
  refused(v9, "version 9.0");
  refused(Npy(">u4", "(2,)", {0, 0}, 4), "'>u4'");
  refused(Npy("<f8", "(1,)", {0}, 8), "'<f8'");
  refused(Npy("<u4", "(1, 2)", {0, 1}, 4), "not one-dimensional");
  refused(Npy("<u4", "(2,)", {0, 1000000}, 4), "entry 1 (offset 132)");
  refused(Npy("<u4", "(2,)", {0, 1000000}, 4), "out of range");
  refused(Npy("<i8", "(2,)", {3, -1}, 8), "is negative");
  refused(Npy("<u4", "(3,)", {5, 7, 5}, 4), "entries 0 and 2");
  // A file too short for its header length.
  refused(good.substr(0, 12), "runs past the end");
}

TEST(OrderNpy, WriteRefusesABadOrder) {
  std::vector<uint32_t> order;
  const TetMesh mesh = ShuffledBox(&order);
  EXPECT_FALSE(WriteOrderNpy(mesh, {0, 0}, testing::TempDir() + "/o.npy").ok());
  EXPECT_FALSE(WriteOrderNpy(mesh, {mesh.num_tets()}, testing::TempDir() + "/o.npy").ok());
  EXPECT_FALSE(WriteOrderNpy(mesh, {0}, "/nonexistent/dir/o.npy").ok());
}

}  // namespace
}  // namespace xmpvo
