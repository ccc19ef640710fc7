#pragma once
/// \file atomic_file.hpp
/// Files that are never half-written: content goes to `PATH.tmp.PID` and is
/// renamed onto PATH only when complete (rename is atomic on POSIX). A failed
/// run keeps what it already wrote under the final names.
#include <fstream>
#include <string>

namespace magmas {

/// An output stream onto a temporary file beside `path`. `commit()` flushes,
/// closes and renames it onto `path`; the destructor without commit() also
/// flushes and renames (so a log written up to an error stays readable) unless
/// `discard()` was called. Throws InputError if the file cannot be created.
class AtomicFile {
 public:
  explicit AtomicFile(std::string path);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  std::ofstream& stream() { return out_; }
  template <typename T>
  AtomicFile& operator<<(const T& v) {
    out_ << v;
    return *this;
  }
  /// Flush, close and rename onto the final path. Throws InputError on failure.
  void commit();
  /// Remove the temporary file; the final path is left as it was.
  void discard();
  const std::string& path() const { return path_; }

 private:
  std::string path_, tmp_;
  std::ofstream out_;
  bool done_ = false;
};

/// Writes `content` to `path` atomically.
void write_file_atomic(const std::string& path, const std::string& content);

/// Creates a directory and its parents (like mkdir -p); throws InputError on failure.
void make_directories(const std::string& path);

}  // namespace magmas
