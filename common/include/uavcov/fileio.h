// Files the core reads and writes: bounded reads that refuse what is not a regular file,
// and writes that a crash can never leave half done.
#pragma once
#include <cstddef>
#include <stdexcept>
#include <string>

namespace uavcov {

// A file that cannot be read as asked: missing, not a regular file (a directory, a FIFO, a
// device), unreadable, or larger than allowed. what() names the path and the reason.
class FileReadError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The whole content of the regular file `path`, at most `max_bytes`. `what` names the kind
// of file in messages ("scenario file", "Q-table file"). Never blocks on a FIFO and never
// reads without end (/dev/zero, /proc files).
std::string read_file(const std::string& path, const std::string& what, std::size_t max_bytes);

// Writes `data` to `path` through `<path>.tmp.<pid>` in the same folder, created with `mode`:
// written, fsync'd, renamed over `path`, and the folder fsync'd. A crash leaves the old file
// or the new one. Creates missing parent folders. Throws std::runtime_error naming the path.
void write_file_atomic(const std::string& path, const std::string& data, unsigned mode = 0644);
// Removes the temporary file a write_file_atomic of this process has under way, if any.
// Async-signal-safe: a signal handler calls it before the process ends (the command line's
// in-process commands), so that a stop leaves no `.tmp.<pid>` behind.
void remove_temporary_file() noexcept;

// fsync of a folder (after files in it were renamed into place).
void sync_folder(const std::string& dir);

// A folder that can be written: created if missing, and a file can be made and removed in
// it. Throws std::invalid_argument (bad input) naming the folder and the reason. `what` names its use
// ("--out", "--save").
void check_writable_folder(const std::string& dir, const std::string& what);

}  // namespace uavcov
