// Reading refuses what is not a regular file or too large; writing never leaves half a file
// or half a folder behind.
#include <catch2/catch.hpp>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "uavcov/fileio.h"

using namespace uavcov;
using Catch::Matchers::Contains;
namespace fs = std::filesystem;

namespace {
std::string tmpdir(const char* tag) {
  const std::string d = "/tmp/uavcov-fileio-" + std::to_string(::getpid()) + "-" + tag;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}
std::string read_error(const std::string& path, std::size_t max = 1 << 20) {
  try {
    read_file(path, "test file", max);
  } catch (const FileReadError& e) {
    return e.what();
  }
  return "";
}
std::string slurp(const std::string& p) {
  std::ifstream in(p);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}
}  // namespace

TEST_CASE("read_file refuses directories, FIFOs, devices, unreadable and oversized files", "[fileio][bad-input]") {
  const std::string d = tmpdir("read");
  CHECK(read_error(d) == d + ": cannot read test file: it is a directory");
  const std::string fifo = d + "/fifo";
  REQUIRE(::mkfifo(fifo.c_str(), 0600) == 0);
  CHECK(read_error(fifo) == fifo + ": cannot read test file: it is a FIFO");  // and it did not block
  CHECK(read_error("/dev/zero") == "/dev/zero: cannot read test file: it is a character device");
  CHECK(read_error("/proc/self/mem") == "/proc/self/mem: cannot read test file: Input/output error");
  CHECK(read_error(d + "/missing") == d + "/missing: cannot open test file: No such file or directory");
  {
    std::ofstream(d + "/big") << std::string(100, 'x');
  }
  CHECK(read_error(d + "/big", 99) == d + "/big: test file too large (100 bytes, at most 99)");
  CHECK(read_file(d + "/big", "test file", 100) == std::string(100, 'x'));
  // /proc files report size 0: the limit holds while reading.
  CHECK_THAT(read_error("/proc/self/maps", 10), Contains("too large (more than 10 bytes)"));
  CHECK_FALSE(read_file("/proc/self/status", "test file", 1 << 20).empty());
  fs::remove_all(d);
}

TEST_CASE("write_file_atomic replaces a file whole and leaves no temporary", "[fileio]") {
  const std::string d = tmpdir("write");
  write_file_atomic(d + "/sub/a.txt", "one");
  CHECK(slurp(d + "/sub/a.txt") == "one");
  write_file_atomic(d + "/sub/a.txt", "two, longer");
  CHECK(slurp(d + "/sub/a.txt") == "two, longer");
  int files = 0;
  for (const auto& e : fs::directory_iterator(d + "/sub")) files += e.is_regular_file();
  CHECK(files == 1);
  // A folder where the file should go: refused, naming the path; the folder is untouched.
  fs::create_directories(d + "/sub/dir.txt");
  CHECK_THROWS_WITH(write_file_atomic(d + "/sub/dir.txt", "x"), Contains(d + "/sub/dir.txt: cannot rename into place"));
  CHECK(fs::is_directory(d + "/sub/dir.txt"));
  fs::remove_all(d);
}

TEST_CASE("check_writable_folder creates a folder or names why it cannot", "[fileio][bad-input]") {
  const std::string d = tmpdir("writable");
  CHECK_NOTHROW(check_writable_folder(d + "/a/b", "--out"));
  CHECK(fs::is_directory(d + "/a/b"));
  CHECK(fs::is_empty(d + "/a/b"));  // the probe is gone
  std::ofstream(d + "/file") << "x";
  CHECK_THROWS_WITH(check_writable_folder(d + "/file", "--out"), Contains("--out " + d + "/file: cannot create folder"));
  CHECK_THROWS_WITH(check_writable_folder(d + "/file/x", "--save"), Contains("--save " + d + "/file/x: cannot create folder"));
  fs::remove_all(d);
}
