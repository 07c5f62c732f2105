// Whole-file writes and reads: the write is atomic and creates folders, a read of a missing file names it,
// and the "or empty" read tells a file not written yet from one that cannot be read.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <string>

#include "twinrig/perception/atomic_file.hpp"

using namespace twinrig::perception;
namespace fs = std::filesystem;

TEST(AtomicFile, WritesReadBackAndMissingFilesAreNamed) {
  const fs::path d = fs::temp_directory_path() / ("twinrig_atomic_file_" + std::to_string(::getpid()));
  fs::remove_all(d);
  atomic_write_file(d / "sub" / "a.txt", std::string_view("one\ntwo\0three", 13));
  EXPECT_EQ(read_file(d / "sub" / "a.txt"), std::string("one\ntwo\0three", 13)) << "bytes, not text lines";
  EXPECT_EQ(read_file_or_empty(d / "sub" / "a.txt").size(), 13u);
  EXPECT_EQ(read_file_or_empty(d / "nothing.txt"), "");
  try {
    read_file(d / "nothing.txt");
    ADD_FAILURE() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), (d / "nothing.txt").string() + ": cannot open");
  }
  // A folder is there but is no file: an error for both reads.
  EXPECT_THROW(read_file_or_empty(d / "sub"), std::runtime_error);
  for (const auto& f : fs::directory_iterator(d / "sub")) EXPECT_EQ(f.path().filename(), "a.txt") << "no temporary file left";
  fs::remove_all(d);
}
