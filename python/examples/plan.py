#!/usr/bin/python3
"""Plan the shipped rest-to-rest task on the paper's system and plot it (what `magmas plan` draws).

    PYTHONPATH=build/python /usr/bin/python3 python/examples/plan.py [--out DIR] [--intervals N]

Writes DIR/plan.png (default results/plan_py): the load-tip path (m, world), the tip deflection
w(L) (mm) and the thrust of each robot with its bound (N), and prints the solver's outcome.
Runs headless (matplotlib's Agg backend unless MPLBACKEND says otherwise).
"""
import argparse
import os
import pathlib
import sys

import matplotlib

if "MPLBACKEND" not in os.environ:
    matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import magmas  # noqa: E402

REPO = pathlib.Path(__file__).resolve().parents[2]


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", default="results/plan_py", help="output directory (created if missing)")
    p.add_argument("--config", default=str(REPO / "experiments" / "configs" / "paper.yaml"))
    p.add_argument("--task", default=str(REPO / "experiments" / "tasks" / "rest_to_rest.yaml"))
    p.add_argument("--intervals", type=int, default=None, help="collocation intervals (default: the task's)")
    a = p.parse_args()

    system = magmas.System.from_yaml(a.config)
    r = magmas.plan(system, a.task, intervals=a.intervals)
    print(f"{r.status}: {r.message}")
    print(f"objective {r.objective:.8g}, {r.iterations} iterations, {r.solve_time_s:.3f} s; "
          f"peak thrust {r.peak_thrust:.4g} N, peak torque {r.peak_torque:.4g} N m, "
          f"largest |w(L)| {1e3 * r.max_tip_deflection:.3g} mm")
    if not r.success:
        print(f"no plan: {r.diagnosis}", file=sys.stderr)

    fig, ax = plt.subplots(1, 3, figsize=(15, 4.5))
    ax[0].plot(r.tip_position[:, 0], r.tip_position[:, 1], ".-")
    ax[0].plot(*r.tip_position[0], "go", label="start")
    ax[0].plot(*r.tip_position[-1], "rs", label="end")
    ax[0].set(title="load-tip path", xlabel="x (m)", ylabel="y (m)")
    ax[0].set_aspect("equal", adjustable="datalim")
    ax[0].legend()
    ax[1].plot(r.t, 1e3 * r.tip_deflection)
    ax[1].set(title="tip deflection w(L)", xlabel="t (s)", ylabel="w (mm)")
    for j in range(system.k):
        line, = ax[2].plot(r.t, r.thrust[:, j], label=f"robot {j + 1}")
        ax[2].axhline(r.thrust_max[j], color=line.get_color(), ls="--", lw=0.8)
    ax[2].set(title="thrust (dashed: bound)", xlabel="t (s)", ylabel="N")
    if system.k:
        ax[2].legend()
    for x in ax:
        x.grid(True)
    fig.suptitle(f"{pathlib.Path(a.task).name} on {pathlib.Path(a.config).name}: {r.status}, "
                 f"{r.transcription}, N = {r.intervals}")
    fig.tight_layout()
    out = pathlib.Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    png = out / "plan.png"
    fig.savefig(png, dpi=110)
    print(f"wrote {png}")
    return 0 if r.success else 1


if __name__ == "__main__":
    sys.exit(main())
