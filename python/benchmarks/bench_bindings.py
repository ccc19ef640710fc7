#!/usr/bin/python3
"""The cost of calling magmas from Python (issue targets: one System.dynamics call <= 3 us beyond
the C++ call; System.simulate of 20 s at 1 kHz <= 1.5x the C++ time).

  PYTHONPATH=build/python /usr/bin/python3 python/benchmarks/bench_bindings.py [--quick] [--json]

Measured in a Release build:
  dynamics  - timeit of System.dynamics(q, qd, u) on the paper's system, against the same C++
              evaluation timed in a C++ loop (System._cpp_dynamics_seconds: the copies of the
              arguments and of K, D included): the difference is the crossing of the boundary
              (argument conversion, the result object; its arrays are made on attribute access).
  simulate  - System.simulate(20 s, dt = 1 ms, controller at 1 kHz) timed from Python (recording
              20001 rows, converting them to numpy), against the C++ Simulator::run of the same
              run without recording (SimulationResult.wall_time of record=False), for the free
              response, the paper's proposed controller, and a Python callable controller
              (the interpreter at every tick: slower, and by how much is printed).
Best of `repeat` runs each (the minimum is the least disturbed by other load on the machine).
"""
import argparse
import json
import pathlib
import sys
import timeit

import numpy as np

import magmas

REPO = pathlib.Path(__file__).resolve().parents[2]


def best(f, number, repeat):
    return min(timeit.repeat(f, number=number, repeat=repeat)) / number


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--config", default=str(REPO / "experiments/configs/paper.yaml"))
    ap.add_argument("--quick", action="store_true", help="fewer repetitions (a smoke run, not a measurement)")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    a = ap.parse_args()
    number, repeat, duration = (200, 2, 2.0) if a.quick else (20000, 5, 20.0)

    s = magmas.System.from_yaml(a.config)
    rng = np.random.default_rng(1)
    q = np.concatenate([rng.uniform(-1, 1, s.n), rng.uniform(-0.05, 0.05, s.m)])
    qd = rng.uniform(-1, 1, s.nq)
    u = np.concatenate([rng.uniform(-10, 10, s.n), rng.uniform(0, 10, s.k)])
    py_call = best(lambda: s.dynamics(q, qd, u), number, repeat)
    cpp_call = min(s._cpp_dynamics_seconds(q, qd, u, number) for _ in range(repeat))
    out = {"config": a.config, "quick": a.quick,
           "dynamics": {"python_us": py_call * 1e6, "cpp_us": cpp_call * 1e6,
                        "overhead_us": (py_call - cpp_call) * 1e6, "target_overhead_us": 3.0}}

    runs = {}
    c = magmas.PaperController(s)
    ic = c.initial_state()
    q0 = np.zeros(s.nq)
    q0[s.n] = 0.02
    cases = {"free_response": dict(q0=q0), "proposed_controller": dict(controller=c, **ic)}
    for name, kw in cases.items():
        py_run = best(lambda: s.simulate(duration, **kw), 1, repeat)
        cpp_run = min(s.simulate(duration, record=False, **kw).wall_time for _ in range(repeat))
        runs[name] = {"python_s": py_run, "cpp_s": cpp_run, "ratio": py_run / cpp_run, "target_ratio": 1.5}
    tau, thrust = np.zeros(s.n), np.full(s.k, 5.0)
    law = lambda t, q, qd, th: (tau, thrust)
    py_law = best(lambda: s.simulate(duration, q0=q0, controller=law), 1, repeat)
    runs["python_callable_controller"] = {"python_s": py_law, "cpp_s": runs["free_response"]["cpp_s"],
                                          "ratio": py_law / runs["free_response"]["cpp_s"],
                                          "per_tick_us": (py_law - runs["free_response"]["python_s"]) /
                                          (duration * 1000) * 1e6}
    out["simulate"] = {"duration_s": duration, "dt_s": 1e-3, "control_rate_hz": 1000.0, "runs": runs}

    if a.json:
        json.dump(out, sys.stdout, indent=2)
        print()
        return
    d = out["dynamics"]
    print(f"System.dynamics on {pathlib.Path(a.config).name}: Python {d['python_us']:.2f} us per call, "
          f"C++ {d['cpp_us']:.2f} us: overhead {d['overhead_us']:.2f} us (target <= 3 us)")
    print(f"System.simulate, {duration:g} s at 1 kHz:")
    print(f"  {'run':28s} {'Python (s)':>11s} {'C++ (s)':>9s} {'ratio':>6s}")
    for name, r in runs.items():
        print(f"  {name:28s} {r['python_s']:11.4f} {r['cpp_s']:9.4f} {r['ratio']:6.2f}")
    print(f"  (target: ratio <= 1.5 for C++ controllers; a Python controller costs "
          f"{runs['python_callable_controller']['per_tick_us']:.1f} us per tick)")
    if a.quick:
        print("(--quick: a smoke run, not a measurement)")


if __name__ == "__main__":
    main()
