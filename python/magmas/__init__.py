"""magmas: optimal control of aerial-ground co-manipulation of flexible loads (MAGMaS).

A ground arm (n links) and k aerial robots carry a flexible Euler-Bernoulli load (m modes):
    System           a system file (YAML or dict), its model: frequencies_hz, mode_shapes(x),
                     dynamics(q, qd, u) (every term of eq. (10)), simulate(...), controllability()
    PaperController  the paper's controllers ('proposed', 'feedforward', 'pd')
    LinearMpc, NonlinearMpc, RtiMpc
                     the MPCs of `magmas bench lqr-vs-mpc`, as controllers with step(t, q, qd)
    identify, spectrum   EI and rhoA of a load from vibration records (numpy arrays or CSV files)
    attach           where k aerial robots attach (Theorem 1's measures, NLopt)
    plan             an optimal load-tip trajectory by direct collocation (Ipopt)
    sweep            a robustness campaign (Monte Carlo over the plant, resumable, bootstrap
                     intervals), serially; `mpirun magmas sweep` runs the same spec on MPI
    vibration_lqr    the LQR of (19)

Conventions: SI units, radians. q = [theta (n, rad; theta_1 from the world x axis, the others
relative); delta (m, modal)], u = [tau (n, N m); lambda (k, N)]; vectors are 1-D float64 numpy
arrays, time series (samples, size) arrays. Bad input raises ValueError with the library's
message (the key or argument, the value, what is expected); solver outcomes (a simulation that
may be inaccurate, a plan that failed, a fit that is not identifiable) are results with `status`
and `message`, never exceptions. Numerical preconditions that fail raise magmas.NumericalError.
"""
import os as _os

from ._magmas import *  # noqa: F401,F403
from ._magmas import __version__, _share_dir, _source_dir  # noqa: F401


def shipped(name="configs/paper.yaml"):
    """Path of a file shipped with magmas: 'configs/paper.yaml', 'configs/two_robots.yaml',
    'tasks/rest_to_rest.yaml', 'data/tap_tip1kg.csv', 'sweeps/tiny.yaml' (the source tree's experiments/, or the
    installed share/magmas/). Raises ValueError if it is in neither."""
    for root in (_os.path.join(_source_dir, "experiments"), _share_dir):
        path = _os.path.join(root, name)
        if _os.path.exists(path):
            return path
    raise ValueError(f"shipped: no file '{name}' in {_source_dir}/experiments or {_share_dir}")


def paper_system():
    """The paper's system (experiments/configs/paper.yaml): 3 links, 2 modes, one robot at the tip."""
    return System.from_yaml(shipped("configs/paper.yaml"))  # noqa: F405
