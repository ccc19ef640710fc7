#pragma once
/// \file sweep_mpi.hpp
/// The sweep of sweep.hpp across MPI ranks (OpenMPI; `mpirun -np K magmas sweep ...`,
/// `srun magmas sweep ...`). Compiled into its own library (magmas_sweep_mpi) so that only
/// the CLI links MPI.
///
/// Dynamic scheduling: rank 0 holds the output folder (SweepStore) and hands out one task at
/// a time to whichever rank asks; it also runs tasks itself, on a second thread, so a
/// 2-rank job has two workers (the scheduling thread sleeps between messages rather than
/// spinning: MPI_Iprobe with a back-off from 0.1 to 5 ms while idle). Only rank 0's main thread calls MPI
/// (MPI_THREAD_FUNNELED). Each rank reads the spec itself (a shared file system, as on any
/// cluster); a task travels as three integers, a result as its two JSON lines.
#include <optional>
#include <string>

#include "studies/sweep.hpp"

namespace magmas::studies {

/// True when this process was started by an MPI launcher (mpirun, mpiexec, srun): one of
/// OMPI_COMM_WORLD_SIZE, PMIX_RANK, PMI_RANK, PMI_SIZE is set. Otherwise `magmas sweep`
/// runs serially without initialising MPI.
bool launched_by_mpi();

/// The MPI sweep: initialises and finalises MPI. Reads the spec at `spec_path` on every rank;
/// rank 0 returns the report, the other ranks nullopt. An error of rank 0 (a bad spec,
/// another spec's folder) stops every rank and is thrown there as InputError; a rank whose
/// spec differs from rank 0's (another file system) is an error too.
std::optional<SweepReport> run_sweep_mpi(const std::string& spec_path, const SweepRunOptions& options);

}  // namespace magmas::studies
