#include "studies/sweep_mpi.hpp"

#include <dlfcn.h>
#include <mpi.h>

#include <chrono>
#include <condition_variable>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <thread>

#include "magmas/core/error.hpp"

namespace magmas::studies {

namespace {

constexpr int kTagReady = 1, kTagResult = 2, kTagTask = 3, kTagStop = 4;

/// MPI_Init_thread on construction, MPI_Finalize on destruction (also when unwinding).
class MpiSession {
 public:
  MpiSession() {
    check_binding();
    int provided = MPI_THREAD_SINGLE;
    MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided);
    funneled_ = provided >= MPI_THREAD_FUNNELED;
    MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
    MPI_Comm_size(MPI_COMM_WORLD, &size_);
  }
  ~MpiSession() { MPI_Finalize(); }
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;
  /// Throws InputError when MPI_Init_thread is not OpenMPI's: Debian's sequential MUMPS (a
  /// dependency of Ipopt) exports stub MPI_* functions, and the first library that defines a
  /// symbol wins (experiments/CMakeLists.txt links libmpi first for this reason).
  static void check_binding() {
    Dl_info info{};
    if (dladdr(reinterpret_cast<void*>(&MPI_Init_thread), &info) == 0 || info.dli_fname == nullptr) return;
    const std::string lib = info.dli_fname;
    if (lib.find("mumps") != std::string::npos || lib.find("mpiseq") != std::string::npos)
      throw InputError("MPI_Init_thread resolves to " + lib +
                       " (sequential MUMPS's MPI stub), not OpenMPI's libmpi: magmas was linked with libmpi after "
                       "MUMPS; rebuild with experiments/CMakeLists.txt's link order");
  }
  int rank() const { return rank_; }
  int size() const { return size_; }
  bool funneled() const { return funneled_; }

 private:
  int rank_ = 0, size_ = 1;
  bool funneled_ = false;
};

void send_task(int to, const SweepTask& t) {
  long msg[3] = {t.case_index, t.scenario, t.controller};
  MPI_Send(msg, 3, MPI_LONG, to, kTagTask, MPI_COMM_WORLD);
}

SweepOutput decode(const std::string& payload) {
  const std::size_t nl = payload.find('\n');
  return {payload.substr(0, nl), nl == std::string::npos ? std::string() : payload.substr(nl + 1)};
}

bool failed(const SweepOutput& out) { return nlohmann::json::parse(out.record).value("status", "") != "success"; }

/// A worker rank: asks, runs, returns, until told to stop.
void work(const SweepSpec& spec, int rank) {
  MPI_Send(nullptr, 0, MPI_CHAR, 0, kTagReady, MPI_COMM_WORLD);
  for (;;) {
    MPI_Status st;
    MPI_Probe(0, MPI_ANY_TAG, MPI_COMM_WORLD, &st);
    if (st.MPI_TAG == kTagStop) {
      MPI_Recv(nullptr, 0, MPI_CHAR, 0, kTagStop, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
      return;
    }
    long msg[3];
    MPI_Recv(msg, 3, MPI_LONG, 0, kTagTask, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    const SweepOutput out =
        run_sweep_task(spec, {msg[0], static_cast<int>(msg[1]), static_cast<int>(msg[2])}, rank);
    const std::string payload = out.record + "\n" + out.timing;
    MPI_Send(payload.data(), static_cast<int>(payload.size()), MPI_CHAR, 0, kTagResult, MPI_COMM_WORLD);
  }
}

/// Rank 0: hands out `todo`, runs tasks on a local thread, appends every result to the store.
long serve(const SweepSpec& spec, const std::vector<SweepTask>& todo, const MpiSession& mpi, SweepStore& store,
           const SweepRunOptions& o, long& failures) {
  const auto t0 = std::chrono::steady_clock::now();
  auto last = t0;
  std::size_t next = 0;
  long done = 0, in_flight = 0;
  int workers = mpi.size() - 1;  // remote ranks not yet stopped

  // The local worker: one task at a time through a one-slot mailbox.
  std::mutex mu;
  std::condition_variable cv;
  std::optional<SweepTask> inbox;
  std::optional<SweepOutput> outbox;
  bool stop = false, local_busy = false;
  const bool local = mpi.funneled() || mpi.size() == 1;
  std::thread local_worker;
  if (local)
    local_worker = std::thread([&] {
      for (;;) {
        std::unique_lock<std::mutex> lk(mu);
        cv.wait(lk, [&] { return stop || inbox.has_value(); });
        if (!inbox) return;
        const SweepTask t = *inbox;
        inbox.reset();
        lk.unlock();
        SweepOutput out = run_sweep_task(spec, t, 0);
        lk.lock();
        outbox = std::move(out);
      }
    });
  auto record = [&](const SweepOutput& out) {
    store.append(out);
    ++done;
    if (failed(out)) ++failures;
    const auto now = std::chrono::steady_clock::now();
    if (o.progress && (now - last > std::chrono::seconds(1) || done == static_cast<long>(todo.size()))) {
      last = now;
      o.progress(sweep_progress_line(done, static_cast<long>(todo.size()), failures,
                                     std::chrono::duration<double>(now - t0).count()));
    }
  };
  long backoff_us = 100;
  try {
    for (;;) {
      bool idle = true;
      if (local) {
        std::optional<SweepOutput> finished;
        {
          std::lock_guard<std::mutex> lk(mu);
          if (outbox) {
            finished = std::move(outbox);
            outbox.reset();
            local_busy = false;
          }
          if (!local_busy && next < todo.size()) {
            inbox = todo[next++];
            local_busy = true;
            cv.notify_one();
          }
        }
        if (finished) {
          record(*finished);
          idle = false;
        }
      }
      int flag = 0;
      MPI_Status st;
      MPI_Iprobe(MPI_ANY_SOURCE, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &st);
      if (flag) {
        idle = false;
        int len = 0;
        MPI_Get_count(&st, MPI_CHAR, &len);
        std::string payload(static_cast<std::size_t>(len), '\0');
        MPI_Recv(payload.data(), len, MPI_CHAR, st.MPI_SOURCE, st.MPI_TAG, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
        if (st.MPI_TAG == kTagResult) {
          --in_flight;
          record(decode(payload));
        }
        if (next < todo.size()) {
          send_task(st.MPI_SOURCE, todo[next++]);
          ++in_flight;
        } else {
          MPI_Send(nullptr, 0, MPI_CHAR, st.MPI_SOURCE, kTagStop, MPI_COMM_WORLD);
          --workers;
        }
      }
      if (next == todo.size() && !local_busy && workers == 0 && in_flight == 0) break;
      // Idle: back off from 0.1 to 5 ms (a task takes >= 50 ms; waking every 0.5 ms cost a
      // rank sharing its core with the local worker ~15 % of a 1-rank run, measured).
      if (idle) {
        std::this_thread::sleep_for(std::chrono::microseconds(backoff_us));
        backoff_us = std::min(2 * backoff_us, 5000L);
      } else {
        backoff_us = 100;
      }
    }
  } catch (const std::exception& e) {
    // The store failed (disk full, ...): what is written stays; the job cannot go on.
    std::cerr << "magmas: failed: " << e.what() << std::endl;
    MPI_Abort(MPI_COMM_WORLD, 1);
  }
  if (local) {
    {
      std::lock_guard<std::mutex> lk(mu);
      stop = true;
    }
    cv.notify_one();
    local_worker.join();
  }
  return done;
}

}  // namespace

bool launched_by_mpi() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK", "PMI_SIZE"})
    if (std::getenv(v)) return true;
  return false;
}

std::optional<SweepReport> run_sweep_mpi(const std::string& spec_path, const SweepRunOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  MpiSession mpi;
  std::optional<SweepSpec> spec;
  std::string error;
  try {
    spec = load_sweep_spec(spec_path);
  } catch (const std::exception& e) {
    error = e.what();
  }
  // Rank 0 opens the folder; its verdict and hash go to every rank.
  std::unique_ptr<SweepStore> store;
  char hash[17] = {0};
  int ok0 = 0;
  if (mpi.rank() == 0 && spec) {
    try {
      store = std::make_unique<SweepStore>(o.out_dir, *spec);
      std::snprintf(hash, sizeof hash, "%s", spec->hash.c_str());
      ok0 = 1;
    } catch (const std::exception& e) {
      error = e.what();
    }
  }
  MPI_Bcast(&ok0, 1, MPI_INT, 0, MPI_COMM_WORLD);
  MPI_Bcast(hash, sizeof hash, MPI_CHAR, 0, MPI_COMM_WORLD);
  if (!ok0) {
    if (mpi.rank() == 0) throw InputError(error);
    return std::nullopt;  // rank 0 reports it
  }
  int ok = spec && spec->hash == hash;
  if (spec && !ok)
    error = "rank " + std::to_string(mpi.rank()) + " read " + spec_path + " as spec " + spec->hash + ", rank 0 as " +
            hash + ": every rank needs the same files";
  int all_ok = 0;
  MPI_Allreduce(&ok, &all_ok, 1, MPI_INT, MPI_MIN, MPI_COMM_WORLD);
  if (!all_ok) {
    if (!ok) throw InputError("rank " + std::to_string(mpi.rank()) + ": " + error);
    if (mpi.rank() == 0) throw InputError("another rank could not read the same spec (see its message)");
    return std::nullopt;
  }
  if (mpi.rank() != 0) {
    work(*spec, mpi.rank());
    return std::nullopt;
  }
  SweepReport rep;
  rep.ranks = mpi.size();
  const auto todo = remaining_tasks(*spec, store->done());
  rep.tasks = static_cast<long>(sweep_tasks(*spec).size());
  rep.skipped = rep.tasks - static_cast<long>(todo.size());
  rep.dropped_torn = store->dropped_torn();
  long failures = 0;
  rep.ran = serve(*spec, todo, mpi, *store, o, failures);
  rep.files = write_sweep_summary(*spec, o.out_dir, o.figures, o.report, rep.summary);
  rep.wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return rep;
}

}  // namespace magmas::studies
