#!/usr/bin/python3
"""The paper's simulation study (Sec. V, Fig. 5 and 6) from Python: 2 scenarios x 3 controllers on a
system file, the metrics table, and the tip deflection and thrust plotted with matplotlib.

  PYTHONPATH=build/python /usr/bin/python3 python/examples/paper_study.py [--config FILE]
      [--duration 30] [--out results/python-paper]

Scenario 1 tracks the eight-shaped end-effector reference; scenario 2 adds tip force pulses of
(5, 15) N for 0.05 s at t = 8 s and 16 s. Controllers: 'proposed' (workspace control (12) + LQR
(19)), 'feedforward' ((12) + (15)), 'pd' (PD of [18] + (15)). The numbers are those of
`magmas paper` (python/tests/test_control.py checks it); the figures: fig6_tip_deflection.png,
thrust.png in --out.
"""
import argparse
import os
import pathlib

import numpy as np

import magmas

REPO = pathlib.Path(__file__).resolve().parents[2]
KINDS = ("proposed", "feedforward", "pd")


def run_study(system, duration):
    """{(scenario, kind): SimulationResult} of the study on `system`."""
    pulses = [{"position": system.load_length, "force": [5.0, 15.0], "start": t, "duration": 0.05}
              for t in (8.0, 16.0) if t < duration]
    runs = {}
    for scenario, p in ((1, []), (2, pulses)):
        for kind in KINDS:
            c = magmas.PaperController(system, kind)
            r = system.simulate(duration, controller=c, pulses=p, **c.initial_state())
            if not r.success:
                print(f"warning: scenario {scenario}, {kind}: {r.status}: {r.message}")
            runs[scenario, kind] = r
    return runs


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--config", default=str(REPO / "experiments/configs/paper.yaml"), help="system file (YAML)")
    ap.add_argument("--duration", type=float, default=30.0, help="s per run (default 30)")
    ap.add_argument("--out", default="results/python-paper", help="directory of the figures")
    a = ap.parse_args()
    os.environ.setdefault("MPLBACKEND", "Agg")
    import matplotlib.pyplot as plt

    system = magmas.System.from_yaml(a.config)
    print(f"{system}: modes at {', '.join(f'{f:.4g}' for f in system.frequencies_hz)} Hz")
    runs = run_study(system, a.duration)

    print(f"\n{'scenario':>8s} {'controller':>12s} {'status':>10s} {'RMS w(L) mm':>12s} {'peak w(L) mm':>13s} "
          f"{'peak thrust N':>14s}")
    for (scenario, kind), r in runs.items():
        w = r.tip_deflection[:-1]
        print(f"{scenario:8d} {kind:>12s} {r.status:>10s} {1e3 * np.sqrt(np.mean(w**2)):12.4f} "
              f"{1e3 * np.abs(w).max():13.4f} {r.thrust[:-1].max():14.3f}")

    out = pathlib.Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(figsize=(8, 4))
    for kind in KINDS:
        r = runs[2, kind]
        ax.plot(r.t, 1e3 * r.tip_deflection, label=kind, lw=1)
    ax.set(xlabel="t (s)", ylabel="tip deflection w(L) (mm)",
           title="Scenario 2: tracking with tip force pulses (cf. the paper's Fig. 6)")
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(out / "fig6_tip_deflection.png", dpi=120)

    fig, axes = plt.subplots(system.k, 1, figsize=(8, 2.5 * system.k), squeeze=False)
    for j, ax in enumerate(axes[:, 0]):
        for kind in KINDS:
            r = runs[2, kind]
            ax.plot(r.t, r.thrust[:, j], label=kind, lw=1)
        ax.axhline(system.thrust_max[j], color="gray", ls="--", lw=0.8)
        ax.set(ylabel=f"thrust robot {j + 1} (N)")
        ax.grid(alpha=0.3)
    axes[-1, 0].set(xlabel="t (s)")
    axes[0, 0].legend()
    fig.tight_layout()
    fig.savefig(out / "thrust.png", dpi=120)
    print(f"\nWrote {out / 'fig6_tip_deflection.png'} and {out / 'thrust.png'}")


if __name__ == "__main__":
    main()
