/* Profiling aid (not built by CMake): times every MUMPS call Ipopt makes, by phase, and
 * prints MUMPS's own statistics of each factorisation. Used for the README's "The linear
 * solver at N = 400" table ("Plan", Speed). Build and use (Linux, glibc):
 *
 *   gcc -O2 -shared -fPIC -o /tmp/mumps_call_timer.so tests/ocp/mumps_call_timer.c \
 *       -I/usr/include/mumps_seq -ldl
 *   MUMPS_TIMER_VERBOSE=1 LD_PRELOAD=/tmp/mumps_call_timer.so build/experiments/magmas plan \
 *       --task experiments/tasks/rest_to_rest.yaml --intervals 400 --out /tmp/plan400
 *
 * At exit it prints "MUMPS-TIMER cpu: analysis .. s (calls), factor .. s (calls), solve .. s
 * (calls)" (process CPU time); with MUMPS_TIMER_VERBOSE=1 also one line per factorisation:
 * the ordering used (INFOG(7)), factor entries (INFOG(29)), flops (RINFOG(3)), delayed pivots
 * (INFOG(13)), negative pivots (INFOG(12)) and the largest front (INFOG(11)). An ipopt.opt
 * in the working directory (e.g. "print_timing_statistics yes", "print_level 5",
 * "mumps_scaling 77") overrides solve_collocation's settings, for such experiments. */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <dmumps_c.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

static double cpu_s(void) {
  struct timespec t;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static double phase_s[4];
static long phase_calls[4];
static int verbose;

static void report(void) {
  fprintf(stderr, "MUMPS-TIMER cpu: analysis %.3f s (%ld), factor %.3f s (%ld), solve %.3f s (%ld)\n", phase_s[1],
          phase_calls[1], phase_s[2], phase_calls[2], phase_s[3], phase_calls[3]);
}

void dmumps_c(DMUMPS_STRUC_C *id) {
  static void (*real)(DMUMPS_STRUC_C *) = 0;
  if (!real) {
    real = (void (*)(DMUMPS_STRUC_C *))dlsym(RTLD_NEXT, "dmumps_c");
    if (!real) {
      fprintf(stderr, "MUMPS-TIMER: dmumps_c not found (is Ipopt linked with MUMPS?)\n");
      exit(1);
    }
    verbose = getenv("MUMPS_TIMER_VERBOSE") ? atoi(getenv("MUMPS_TIMER_VERBOSE")) : 0;
    atexit(report);
  }
  const int job = id->job;
  const double t0 = cpu_s();
  real(id);
  const double dt = cpu_s() - t0;
  if (job >= 1 && job <= 3) {
    phase_s[job] += dt;
    phase_calls[job]++;
  }
  if (verbose && job == 2)
    fprintf(stderr,
            "MUMPS-TIMER factor: n = %d, ordering INFOG(7) = %d, factor entries %d, flops %.3g, delayed pivots %d, "
            "negative pivots %d, largest front %d, %.4f s\n",
            id->n, id->infog[6], id->infog[28], id->rinfog[2], id->infog[12], id->infog[11], id->infog[10], dt);
}
