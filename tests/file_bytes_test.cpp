// SPDX-License-Identifier: Apache-2.0
// Whole-file reading and the durable atomic writer: a full disk, a folder under the final
// name, devices, FIFOs and huge sparse files are refused with a message naming the file,
// and nothing half-written is ever left under a final name or as a temporary file.
#include "engine/io/file_bytes.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "small_disk.h"
#include "test_folder.h"

namespace xmpvo {
namespace {

namespace fs = std::filesystem;

std::string Slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

TEST(FileBytes, WriteThenReadRoundTrips) {
  const std::string dir = test::Folder("file_bytes_round_trip");
  const std::string path = dir + "/a.txt";
  std::string bytes(100000, 'x');
  bytes[5] = '\0';
  ASSERT_TRUE(WriteFileAtomic(path, bytes).ok());
  Result<std::string> back = ReadFileBytes(path);
  ASSERT_TRUE(back.ok()) << back.message();
  EXPECT_EQ(back.value(), bytes);
  // With a head check that passes, the whole file still comes back.
  Result<std::string> checked =
      ReadFileBytes(path, [](std::string_view head) {
        EXPECT_EQ(head.size(), kHeadBytes);
        return Status::Ok();
      });
  ASSERT_TRUE(checked.ok());
  EXPECT_EQ(checked.value(), bytes);
  EXPECT_EQ(fs::directory_iterator(dir)->path().filename(), "a.txt");  // no temporaries
}

TEST(FileBytes, FullDiskFailsNamesThePathAndLeavesNothing) {
  test::SmallDisk disk("file_bytes_full_disk", 256);
  if (!disk.mounted()) GTEST_SKIP() << disk.why_not();
  const std::string path = disk.File("order.txt");
  ASSERT_TRUE(WriteFileAtomic(path, "old contents\n").ok());
  const Status s = WriteFileAtomic(path, std::string(1 << 20, 'y'));  // 1 MiB into 256 KiB
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.message().rfind(path + ": write failed", 0), 0u) << s.message();
  EXPECT_NE(s.message().find("No space left on device"), std::string::npos) << s.message();
  EXPECT_EQ(disk.Entries(), std::vector<std::string>{"order.txt"});  // temporary removed
  EXPECT_EQ(Slurp(path), "old contents\n");                          // old file kept
  // Space is back: the next write succeeds.
  EXPECT_TRUE(WriteFileAtomic(path, "new\n").ok());
  EXPECT_EQ(Slurp(path), "new\n");
}

// A pair (TetGen's .node and .ele): the first fits, the second does not. Both names keep
// their old contents (once the new .node stayed beside the old .ele: another mesh).
TEST(FileBytes, FullDiskWhileWritingAPairChangesNeitherFile) {
  test::SmallDisk disk("file_bytes_full_pair", 256);
  if (!disk.mounted()) GTEST_SKIP() << disk.why_not();
  const std::string node = disk.File("m.node"), ele = disk.File("m.ele");
  ASSERT_TRUE(WriteFilesAtomic({{node, "old node\n"}, {ele, "old ele\n"}}).ok());
  const std::string big_node(64 << 10, 'n'), huge_ele(1 << 20, 'e');
  const Status s = WriteFilesAtomic({{node, big_node}, {ele, huge_ele}});
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.message().rfind(ele + ": write failed", 0), 0u) << s.message();
  EXPECT_EQ(Slurp(node), "old node\n");
  EXPECT_EQ(Slurp(ele), "old ele\n");
  std::vector<std::string> names = disk.Entries();
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names, (std::vector<std::string>{"m.ele", "m.node"}));  // no temporaries
  ASSERT_TRUE(WriteFilesAtomic({{node, big_node}, {ele, "small\n"}}).ok());
  EXPECT_EQ(Slurp(node), big_node);
  EXPECT_EQ(Slurp(ele), "small\n");
}

TEST(FileBytes, RenameOntoAFolderSaysWhyNotSuccess) {
  const std::string dir = test::Folder("file_bytes_onto_folder");
  fs::create_directories(dir + "/out");
  const Status s = WriteFileAtomic(dir + "/out", "x");
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("a folder has that name"), std::string::npos) << s.message();
  EXPECT_EQ(s.message().find("Success"), std::string::npos) << s.message();
  const Status missing = WriteFileAtomic(dir + "/nope/x.txt", "x");
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.message().find("does not exist (create it first)"), std::string::npos);
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 1);
}

TEST(FileBytes, RefusesDevicesFifosAndFolders) {
  for (const char* dev : {"/dev/zero", "/dev/null", "/dev/urandom"}) {
    Result<std::string> r = ReadFileBytes(dev);
    ASSERT_FALSE(r.ok()) << dev;
    EXPECT_NE(r.message().find("not a regular file"), std::string::npos) << r.message();
    EXPECT_FALSE(ReadFileHead(dev, 16).ok()) << dev;
  }
  const std::string dir = test::Folder("file_bytes_fifo");
  const std::string fifo = dir + "/pipe.vtk";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  Result<std::string> r = ReadFileBytes(fifo);  // would block forever if opened
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.message().rfind(fifo + ": not a regular file", 0), 0u) << r.message();
  Result<std::string> folder = ReadFileBytes(dir);
  ASSERT_FALSE(folder.ok());
  EXPECT_NE(folder.message().find("is a folder"), std::string::npos);
}

TEST(FileBytes, HeadCheckRefusesAHugeSparseFileWithoutReadingIt) {
  const std::string path = test::Folder("file_bytes_sparse") + "/zeros.vtk";
  {
    const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ASSERT_GE(fd, 0);
    ASSERT_EQ(::ftruncate(fd, off_t(3) << 30), 0);  // 3 GiB, no disk used
    ::close(fd);
  }
  // The check sees the first kHeadBytes only, and its refusal ends the read there.
  size_t seen = 0;
  Result<std::string> r = ReadFileBytes(path, [&](std::string_view head) {
    seen = head.size();
    return Status::Error(path + ":1: not a mesh");
  });
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.message(), path + ":1: not a mesh");
  EXPECT_EQ(seen, kHeadBytes);
  fs::remove(path);
}

}  // namespace
}  // namespace xmpvo
