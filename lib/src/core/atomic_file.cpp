#include "magmas/core/atomic_file.hpp"

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <system_error>

#include "magmas/core/error.hpp"

namespace magmas {

AtomicFile::AtomicFile(std::string path) : path_(std::move(path)) {
  tmp_ = path_ + ".tmp." + std::to_string(::getpid());
  out_.open(tmp_, std::ios::out | std::ios::trunc);
  if (!out_) throw InputError(path_ + ": cannot create the file (is the directory writable?)");
  out_.precision(12);
}

AtomicFile::~AtomicFile() {
  if (done_) return;
  try {
    commit();
  } catch (...) {
    // A destructor must not throw; the temporary stays for inspection.
  }
}

void AtomicFile::commit() {
  if (done_) return;
  done_ = true;
  out_.flush();
  const bool ok = static_cast<bool>(out_);
  out_.close();
  if (!ok) throw InputError(path_ + ": writing failed (disk full?)");
  if (std::rename(tmp_.c_str(), path_.c_str()) != 0)
    throw InputError(path_ + ": cannot rename the temporary file " + tmp_ + " onto it");
}

void AtomicFile::discard() {
  if (done_) return;
  done_ = true;
  out_.close();
  std::remove(tmp_.c_str());
}

void write_file_atomic(const std::string& path, const std::string& content) {
  AtomicFile f(path);
  f.stream() << content;
  f.commit();
}

void make_directories(const std::string& path) {
  std::error_code ec;
  std::filesystem::create_directories(path, ec);
  if (ec) throw InputError(path + ": cannot create the directory: " + ec.message());
}

}  // namespace magmas
