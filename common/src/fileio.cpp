#include "uavcov/fileio.h"

#include <atomic>
#include <cstring>

#include <fcntl.h>
#include <stdio.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>

namespace uavcov {
namespace fs = std::filesystem;

namespace {
std::string err() { return std::strerror(errno); }

class Fd {
 public:
  explicit Fd(int fd) : fd_(fd) {}
  ~Fd() {
    if (fd_ >= 0) ::close(fd_);
  }
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  int get() const { return fd_; }
  int release() {
    const int f = fd_;
    fd_ = -1;
    return f;
  }

 private:
  int fd_;
};

std::string kind_of(mode_t m) {
  if (S_ISDIR(m)) return "a directory";
  if (S_ISFIFO(m)) return "a FIFO";
  if (S_ISCHR(m)) return "a character device";
  if (S_ISBLK(m)) return "a block device";
  if (S_ISSOCK(m)) return "a socket";
  return "not a regular file";
}
}  // namespace

std::string read_file(const std::string& path, const std::string& what, std::size_t max_bytes) {
  // O_NONBLOCK: opening a FIFO must not wait for a writer; it is refused below.
  Fd fd(::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY));
  if (fd.get() < 0) throw FileReadError(path + ": cannot open " + what + ": " + err());
  struct stat st {};
  if (::fstat(fd.get(), &st) != 0) throw FileReadError(path + ": cannot read " + what + ": " + err());
  if (!S_ISREG(st.st_mode)) throw FileReadError(path + ": cannot read " + what + ": it is " + kind_of(st.st_mode));
  if (static_cast<unsigned long long>(st.st_size) > max_bytes)
    throw FileReadError(path + ": " + what + " too large (" + std::to_string(st.st_size) + " bytes, at most " +
                        std::to_string(max_bytes) + ")");
  // Files under /proc report size 0 and may hold anything: read up to the limit, no further.
  std::string out;
  out.resize(std::min<std::size_t>(max_bytes + 1, static_cast<std::size_t>(st.st_size) + 4096));
  std::size_t got = 0;
  for (;;) {
    if (got == out.size()) {
      if (out.size() > max_bytes) break;
      out.resize(std::min(max_bytes + 1, out.size() * 2));
    }
    const ssize_t n = ::read(fd.get(), &out[got], out.size() - got);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw FileReadError(path + ": cannot read " + what + ": " + err());
    }
    if (n == 0) break;
    got += static_cast<std::size_t>(n);
  }
  if (got > max_bytes)
    throw FileReadError(path + ": " + what + " too large (more than " + std::to_string(max_bytes) + " bytes)");
  out.resize(got);
  return out;
}

void sync_folder(const std::string& dir) {
  Fd d(::open(dir.empty() ? "." : dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC));
  if (d.get() < 0 || ::fsync(d.get()) != 0) throw std::runtime_error(dir + ": cannot sync folder: " + err());
}

namespace {
// The temporary file under way, for remove_temporary_file(): written before `g_tmp_set` is
// set, cleared after it is reset, so that a signal handler never reads half a path.
char g_tmp[4096];
std::atomic<bool> g_tmp_set{false};
struct TemporaryFile {
  explicit TemporaryFile(const std::string& p) {
    if (p.size() >= sizeof g_tmp) return;
    std::memcpy(g_tmp, p.c_str(), p.size() + 1);
    g_tmp_set.store(true);
  }
  ~TemporaryFile() { g_tmp_set.store(false); }
};
}  // namespace

void remove_temporary_file() noexcept {
  if (g_tmp_set.load()) ::unlink(g_tmp);
}

void write_file_atomic(const std::string& path, const std::string& data, unsigned mode) {
  const fs::path target(path);
  const std::string dir = target.has_parent_path() ? target.parent_path().string() : std::string(".");
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw std::runtime_error(path + ": cannot create folder: " + ec.message());
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  const TemporaryFile under_way(tmp);
  {
    // The final mode from the start (a key is never readable by others, not even for a moment;
    // the umask may only restrict it further).
    Fd fd(::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, static_cast<mode_t>(mode)));
    if (fd.get() < 0) throw std::runtime_error(tmp + ": cannot create: " + err());
    std::size_t done = 0;
    while (done < data.size()) {
      const ssize_t w = ::write(fd.get(), data.data() + done, data.size() - done);
      if (w < 0) {
        if (errno == EINTR) continue;
        const std::string e = err();
        ::unlink(tmp.c_str());
        throw std::runtime_error(tmp + ": write failed: " + e);
      }
      done += static_cast<std::size_t>(w);
    }
    if (::fsync(fd.get()) != 0 || ::close(fd.release()) != 0) {
      const std::string e = err();
      ::unlink(tmp.c_str());
      throw std::runtime_error(tmp + ": cannot flush: " + e);
    }
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string e = err();
    ::unlink(tmp.c_str());
    throw std::runtime_error(path + ": cannot rename into place: " + e);
  }
  sync_folder(dir);
}

void check_writable_folder(const std::string& dir, const std::string& what) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw std::invalid_argument(what + " " + dir + ": cannot create folder: " + ec.message());
  if (!fs::is_directory(dir, ec)) throw std::invalid_argument(what + " " + dir + ": not a folder");
  const std::string probe = dir + "/.uavcov-probe." + std::to_string(::getpid());
  Fd fd(::open(probe.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644));
  if (fd.get() < 0) throw std::invalid_argument(what + " " + dir + ": cannot write there: " + err());
  ::unlink(probe.c_str());
}

}  // namespace uavcov
