#pragma once
/// \file output_folder.hpp
/// An --out folder that is all or nothing, per run.
///
/// Each file of a study is atomic (core/atomic_file.hpp), but a folder of files is not: a
/// killed run would leave the files written so far next to those of an earlier run, and two
/// runs into one folder would interleave. An OutputFolder makes a run's folder D one unit:
///
///  - **Staged, then published whole.** The run writes into a fresh sibling `D.tmp.PID`
///    (same file system, so a rename moves it). publish() writes `D.tmp.PID/.magmas-output`
///    (the verb, the PID, the time) and renames the folder onto D. An earlier run's D is
///    replaced by one atomic exchange (Linux renameat2 RENAME_EXCHANGE), then removed; where
///    the file system cannot exchange, D is renamed to `D.old.PID` first, so D is absent for
///    the moment between two renames, never half of one run and half of another.
///    So at any instant D is absent, the complete earlier run, or the complete new one: a run
///    killed (even by SIGKILL) or failed with an error leaves D as it was. What is not
///    promised: durability across a power loss (nothing is fsync'd).
///  - **Chosen over a manifest** (files written in place, then a list of sizes and hashes
///    written last): a manifest tells a reader that a folder is incomplete, but the folder
///    still is, and every reader (scripts, the report, gnuplot) would have to check it. A
///    rename needs no reader to cooperate.
///  - **One run at a time.** The constructor takes an exclusive flock on `D.lock` (beside D,
///    so that it outlives the replacement of D) and writes its PID there; a second run on D
///    is refused (InputError, exit 2) naming D and the holder's PID. The kernel releases the
///    lock of a killed run; a run that ends removes `D.lock`. `magmas sweep`, which appends to its folder instead (resumable),
///    takes the same lock (FolderLock).
///  - **Stale temporaries cleaned.** Holding the lock, the constructor removes every
///    `D.tmp.<digits>` and `D.old.<digits>` (only a dead run can have left them).
///  - **Never someone else's folder.** D is replaced only if it is absent, an empty directory
///    or an earlier run's (it holds `.magmas-output`); anything else (a folder of the user's
///    own files, a sweep's folder, a file) is refused before the work starts, as is D being
///    the current directory or one above it.
///
/// A study writes into staging(); the verb publishes (and maps the file list back onto D).
#include <memory>
#include <string>
#include <vector>

namespace magmas::studies {

/// An exclusive flock on `lock_path` (created if missing) holding this process's PID, for the
/// life of the object; the file is removed when the object ends (a killed holder's stays, empty
/// of meaning: the kernel released its lock). Throws InputError "FOLDER is in use by another magmas run (PID N,
/// lock LOCK_PATH): wait for it to end or use another --out" if another process holds it.
class FolderLock {
 public:
  FolderLock(const std::string& lock_path, const std::string& folder);
  ~FolderLock();
  FolderLock(const FolderLock&) = delete;
  FolderLock& operator=(const FolderLock&) = delete;

 private:
  std::string path_;
  int fd_ = -1;
};

/// The lock file of folder `dir`: `dir.lock` beside it (trailing '/' ignored).
std::string folder_lock_path(const std::string& dir);

/// True when `dir` holds `.magmas-output`: it was published by an OutputFolder.
bool is_published_folder(const std::string& dir);

class OutputFolder {
 public:
  /// `dir` empty: inactive (staging() is "", publish() does nothing). Otherwise locks `dir`,
  /// removes stale temporaries, checks that `dir` may be replaced and creates the staging
  /// folder (with its parents). `verb` is written into the marker. Throws InputError.
  OutputFolder(const std::string& dir, const std::string& verb);
  /// Without publish(): removes the staging folder (a run that threw publishes nothing).
  ~OutputFolder();
  OutputFolder(const OutputFolder&) = delete;
  OutputFolder& operator=(const OutputFolder&) = delete;

  const std::string& path() const { return dir_; }         ///< D as given
  const std::string& staging() const { return staging_; }  ///< where the run writes
  /// Publishes the staging folder onto D (see the file comment); every path of `files` that
  /// starts with staging() is rewritten to start with D. Throws InputError on failure.
  void publish(std::vector<std::string>* files = nullptr);
  /// `p` with a leading staging() replaced by D.
  std::string final_path(const std::string& p) const;
  /// `text` with every staging() replaced by D (a report naming its files).
  std::string relocated(std::string text) const;

 private:
  std::string dir_, base_, staging_, verb_;
  std::unique_ptr<FolderLock> lock_;
  bool published_ = false;
};

/// A study's result published: folder.publish(&r.files), `out_dir` (the options' field that was
/// set to folder.staging()) back to D, and each run's `log_file` onto D.
template <typename Result>
void publish_study(OutputFolder& folder, Result& r, std::string& out_dir) {
  folder.publish(&r.files);
  out_dir = folder.path();
  for (auto& m : r.runs) m.log_file = folder.final_path(m.log_file);
}

/// The same for a study whose result has `files` and a JSON `report` naming them.
template <typename Result>
void publish_report(OutputFolder& folder, Result& r, std::string& out_dir) {
  folder.publish(&r.files);
  out_dir = folder.path();
  r.report = decltype(r.report)::parse(folder.relocated(r.report.dump()));
}

}  // namespace magmas::studies
