#include "studies/output_folder.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <system_error>

#include "magmas/core/atomic_file.hpp"
#include "magmas/core/error.hpp"
#include "magmas/io/input_file.hpp"

namespace magmas::studies {

namespace fs = std::filesystem;

namespace {

constexpr const char* kMarker = ".magmas-output";

/// `dir` without trailing '/' (but "/" stays "/").
std::string strip_slashes(std::string dir) {
  while (dir.size() > 1 && dir.back() == '/') dir.pop_back();
  return dir;
}

/// `name` is `stem` + ".tmp." or ".old." + digits.
bool is_stale_name(const std::string& name, const std::string& stem) {
  for (const char* kind : {".tmp.", ".old."}) {
    const std::string prefix = stem + kind;
    if (name.size() > prefix.size() && name.compare(0, prefix.size(), prefix) == 0 &&
        name.find_first_not_of("0123456789", prefix.size()) == std::string::npos)
      return true;
  }
  return false;
}

std::string utc_now() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

}  // namespace

std::string folder_lock_path(const std::string& dir) { return strip_slashes(dir) + ".lock"; }

bool is_published_folder(const std::string& dir) {
  std::error_code ec;
  return fs::is_regular_file(fs::path(dir) / kMarker, ec);
}

FolderLock::FolderLock(const std::string& lock_path, const std::string& folder) : path_(lock_path) {
  // The holder removes the file when it ends; a lock taken on a file that was removed (or
  // replaced) meanwhile is no lock: take it again on the file now at the path.
  for (;;) {
    fd_ = ::open(lock_path.c_str(), O_CREAT | O_RDWR | O_CLOEXEC, 0644);
    if (fd_ < 0) throw InputError(lock_path + ": cannot create the lock file: " + std::strerror(errno));
    if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
      char buf[32] = {0};
      const ssize_t n = ::pread(fd_, buf, sizeof buf - 1, 0);
      ::close(fd_);
      fd_ = -1;
      std::string pid = n > 0 ? std::string(buf, static_cast<std::size_t>(n)) : "";
      while (!pid.empty() && (pid.back() == '\n' || pid.back() == ' ')) pid.pop_back();
      throw InputError(folder + " is in use by another magmas run (PID " + (pid.empty() ? "unknown" : pid) +
                       ", lock " + lock_path + "): wait for it to end or use another --out");
    }
    struct stat held {}, now {};
    if (::fstat(fd_, &held) == 0 && ::stat(lock_path.c_str(), &now) == 0 && held.st_dev == now.st_dev &&
        held.st_ino == now.st_ino)
      break;
    ::close(fd_);
  }
  const std::string pid = std::to_string(::getpid()) + "\n";
  if (::ftruncate(fd_, 0) != 0 || ::pwrite(fd_, pid.data(), pid.size(), 0) != static_cast<ssize_t>(pid.size())) {
    // The PID is only for the message of a refused run: not worth failing this one.
  }
}

FolderLock::~FolderLock() {
  if (fd_ < 0) return;
  ::unlink(path_.c_str());  // while still holding it (see the constructor)
  ::close(fd_);
}

OutputFolder::OutputFolder(const std::string& dir, const std::string& verb) : dir_(dir), verb_(verb) {
  if (dir_.empty()) return;
  base_ = strip_slashes(dir_);
  const fs::path base(base_);
  const fs::path parent = base.parent_path();
  const std::string stem = base.filename().string();
  if (stem.empty() || stem == "." || stem == ".." || base_ == "/")
    throw InputError("--out " + dir_ + ": name a folder of its own (magmas replaces an --out folder whole)");
  std::error_code ec;
  const fs::path here = fs::weakly_canonical(fs::current_path(ec), ec);
  const fs::path target = fs::weakly_canonical(fs::absolute(base, ec), ec);
  const auto rel = here.lexically_relative(target);
  if (!rel.empty() && *rel.begin() != "..")
    throw InputError("--out " + dir_ + ": is the current directory or one above it (magmas replaces an --out folder "
                     "whole): name a folder below it");
  if (!parent.empty()) make_directories(parent.string());
  lock_ = std::make_unique<FolderLock>(folder_lock_path(base_), dir_);
  // Holding the lock: any temporary of D is a dead run's.
  for (const auto& e : fs::directory_iterator(parent.empty() ? fs::path(".") : parent, ec))
    if (is_stale_name(e.path().filename().string(), stem)) fs::remove_all(e.path(), ec);
  if (fs::exists(fs::symlink_status(base, ec))) {
    if (!fs::is_directory(fs::symlink_status(base, ec)))
      throw InputError("--out " + dir_ + ": exists and is not a folder (a file or a link): remove it or use another --out");
    if (!fs::is_empty(base, ec) && !is_published_folder(base_))
      throw InputError("--out " + dir_ + ": exists and holds files that no magmas run published (no " + kMarker +
                       "); magmas replaces an --out folder whole: use another --out, or remove it");
  }
  staging_ = base_ + ".tmp." + std::to_string(::getpid());
  fs::remove_all(staging_, ec);
  make_directories(staging_);
}

OutputFolder::~OutputFolder() {
  if (dir_.empty() || published_ || staging_.empty()) return;
  std::error_code ec;
  fs::remove_all(staging_, ec);
}

std::string OutputFolder::final_path(const std::string& p) const {
  if (staging_.empty() || p.compare(0, staging_.size(), staging_) != 0) return p;
  if (p.size() > staging_.size() && p[staging_.size()] != '/') return p;
  return base_ + p.substr(staging_.size());
}

std::string OutputFolder::relocated(std::string text) const {
  if (staging_.empty()) return text;
  for (std::size_t p = text.find(staging_); p != std::string::npos; p = text.find(staging_, p + base_.size()))
    text.replace(p, staging_.size(), base_);
  return text;
}

void OutputFolder::publish(std::vector<std::string>* files) {
  if (dir_.empty() || published_) return;
  // The text files that name staging() (a log's path in metrics.json, a kept gnuplot script's
  // data files, the report's inputs) name D after the rename. Data (CSV, PNG, .dat) holds no
  // path and is not read.
  for (const auto& e : fs::recursive_directory_iterator(staging_)) {
    const std::string ext = e.path().extension().string();
    if (!e.is_regular_file() || !(ext == ".json" || ext == ".md" || ext == ".html" || ext == ".yaml" || ext == ".gp"))
      continue;
    const std::string path = e.path().string(), text = io::read_input_file(path, "a file of the run");
    if (text.find(staging_) != std::string::npos) write_file_atomic(path, relocated(text));
  }
  write_file_atomic(staging_ + "/" + kMarker, "magmas " + verb_ + "\npid " + std::to_string(::getpid()) +
                                                  "\npublished " + utc_now() + "\n");
  std::error_code ec;
  const bool replace = fs::exists(fs::symlink_status(base_, ec));
  if (replace && !fs::is_empty(base_, ec) && !is_published_folder(base_))
    throw InputError("--out " + dir_ + ": files that no magmas run published appeared in it during the run; "
                     "not replaced (this run's files are lost)");
  if (!replace) {
    if (std::rename(staging_.c_str(), base_.c_str()) != 0)
      throw InputError(dir_ + ": cannot rename " + staging_ + " onto it: " + std::strerror(errno));
  } else if (::renameat2(AT_FDCWD, staging_.c_str(), AT_FDCWD, base_.c_str(), RENAME_EXCHANGE) == 0) {
    fs::remove_all(staging_, ec);  // now the earlier run's folder
  } else {
    // No atomic exchange on this file system: aside, in, remove (D absent in between).
    const std::string old = base_ + ".old." + std::to_string(::getpid());
    if (std::rename(base_.c_str(), old.c_str()) != 0)
      throw InputError(dir_ + ": cannot move the earlier run's folder aside: " + std::strerror(errno));
    if (std::rename(staging_.c_str(), base_.c_str()) != 0) {
      const int err = errno;
      std::rename(old.c_str(), base_.c_str());
      throw InputError(dir_ + ": cannot rename " + staging_ + " onto it: " + std::strerror(err));
    }
    fs::remove_all(old, ec);
  }
  published_ = true;
  if (files)
    for (auto& f : *files) f = final_path(f);
}

}  // namespace magmas::studies
