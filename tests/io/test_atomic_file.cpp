#include "io/atomic_file.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "core/error.h"

namespace fs = std::filesystem;
using hairlod::InputError;
using hairlod::io::readFile;
using hairlod::io::writeFileAtomic;

namespace {

// A fresh, empty scratch folder for one test.
fs::path scratch(const std::string& name) {
  const fs::path dir = fs::path(HAIRLOD_TEST_TMP) / "atomic_file" / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// Files in `dir` other than `keep` (leftover temporaries).
int strayFiles(const fs::path& dir, const std::string& keep = "") {
  int n = 0;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().filename() != keep) ++n;
  return n;
}

}  // namespace

TEST(AtomicFile, RoundTripKeepsEveryByte) {
  const fs::path dir = scratch("round_trip");
  std::string bytes;
  for (int i = 0; i < 100000; ++i) bytes.push_back(static_cast<char>(i * 7 % 256));  // NULs too
  const std::string path = (dir / "data.bin").string();
  writeFileAtomic(path, bytes);
  EXPECT_EQ(readFile(path), bytes);
  EXPECT_EQ(strayFiles(dir, "data.bin"), 0);
}

TEST(AtomicFile, EmptyFileRoundTrips) {
  const fs::path dir = scratch("empty");
  const std::string path = (dir / "empty.bin").string();
  writeFileAtomic(path, "");
  EXPECT_TRUE(fs::exists(path));
  EXPECT_EQ(readFile(path), "");
}

TEST(AtomicFile, OverwriteReplacesWholeFile) {
  const fs::path dir = scratch("overwrite");
  const std::string path = (dir / "f.txt").string();
  writeFileAtomic(path, std::string(5000, 'a'));
  writeFileAtomic(path, "short");
  EXPECT_EQ(readFile(path), "short");
  EXPECT_EQ(fs::file_size(path), 5u);
  EXPECT_EQ(strayFiles(dir, "f.txt"), 0);
}

TEST(AtomicFile, MissingFolderThrowsWithPath) {
  const fs::path dir = scratch("missing_folder");
  const std::string path = (dir / "no" / "such" / "f.txt").string();
  try {
    writeFileAtomic(path, "x");
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()).rfind(path + ": cannot write: ", 0), 0u) << e.what();
  }
  EXPECT_EQ(strayFiles(dir), 0);
}

TEST(AtomicFile, FolderThatIsAFileThrows) {
  const fs::path dir = scratch("not_a_folder");
  std::ofstream(dir / "plain") << "x";
  const std::string path = (dir / "plain" / "f.txt").string();
  EXPECT_THROW(writeFileAtomic(path, "x"), std::runtime_error);
  EXPECT_EQ(strayFiles(dir, "plain"), 0);
}

TEST(AtomicFile, FailedRenameRemovesTemporary) {
  // the temporary is written, then renaming it over a non-empty folder fails
  const fs::path dir = scratch("rename_fails");
  fs::create_directories(dir / "target" / "child");
  const std::string path = (dir / "target").string();
  try {
    writeFileAtomic(path, "payload");
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path + ": cannot write: "), std::string::npos);
  }
  EXPECT_EQ(strayFiles(dir, "target"), 0);
  EXPECT_TRUE(fs::is_directory(dir / "target" / "child"));
}

TEST(AtomicFile, ReadMissingFileNamesIt) {
  const fs::path dir = scratch("read_missing");
  const std::string path = (dir / "absent.hair").string();
  try {
    readFile(path);
    FAIL() << "expected an error";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind(path + ": open: cannot read file: ", 0), 0u) << e.what();
  }
}

TEST(AtomicFile, ReadRefusesFileOverLimit) {
  const fs::path dir = scratch("read_limit");
  const std::string path = (dir / "big.bin").string();
  writeFileAtomic(path, std::string(1000, 'x'));
  EXPECT_EQ(readFile(path, 1000).size(), 1000u);
  EXPECT_THROW(readFile(path, 999), InputError);
}

TEST(AtomicFile, ReadFolderThrows) {
  const fs::path dir = scratch("read_folder");
  EXPECT_THROW(readFile(dir.string()), InputError);
}
