"""magmas.plan against the `magmas plan` CLI of the same build (ocp/include/magmas/ocp/magmas_plan.hpp).

Small interval counts keep every solve well under a second; the CLI runs the same C++ code, so the
numbers agree to the solver's own determinism (same machine, same build: to ~1e-9 relative).
"""
import csv
import pathlib
import re

import numpy as np
import pytest

import magmas
from conftest import BATTERY, PAPER_YAML, REPO

TASK_YAML = str(REPO / "experiments" / "tasks" / "rest_to_rest.yaml")
N = 12  # intervals of every plan here (the shipped task has 50)


def task_dict(**changes):
    """The shipped rest-to-rest task (experiments/tasks/rest_to_rest.yaml) as a dict, with top-level
    keys replaced (written out here: test_dict_task_equals_file checks it is the file's task)."""
    d = {
        "transcription": "hermite-simpson",
        "intervals": 50,
        "horizon": {"final_time": 3.0},
        "initial": {"tip": [3.0, 0.2, 0.0]},
        "target": {"tip": [3.0, 0.7, 0.0], "tip_deflection": 0.0},
        "weights": {"effort": 1.0, "thrust_deviation": 1.0, "vibration": 10.0, "smoothness": 1.0e-3},
        "bounds": {
            "joint_angle": {"lower": [-3.1416, -3.1416, -3.1416], "upper": [3.1416, -0.5, 3.1416]},
            "joint_velocity": 3.0,
            "torque": 200.0,
        },
        "solver": {"hessian": "exact", "max_iterations": 300, "tolerance": 1.0e-8},
    }
    d.update(changes)
    return d


@pytest.fixture(scope="module")
def paper():
    return magmas.System.from_yaml(PAPER_YAML)


@pytest.fixture(scope="module")
def paper_plan(paper):
    return magmas.plan(paper, TASK_YAML, intervals=N)


def cli_plan(cli, tmp_path, config, *extra):
    out = tmp_path / "plan"
    j = cli("plan", "--config", config, "--task", TASK_YAML, "--intervals", N, "--out", out, "--no-figure", *extra)
    with open(out / "trajectory.csv") as f:
        rows = list(csv.DictReader(f))
    traj = {key: np.array([float(r[key]) for r in rows]) for key in rows[0]}
    return j, traj


def assert_matches_cli(r, j, traj, k):
    assert r.status == j["outcome"]
    assert r.solver_status == j["status"]
    assert r.success == j["success"]
    assert r.iterations == j["iterations"]
    assert r.intervals == j["intervals"] == N
    assert r.transcription == j["transcription"]
    assert r.objective == pytest.approx(j["objective"], rel=1e-8)
    assert r.peak_thrust == pytest.approx(j["peak_thrust"], rel=1e-8)
    np.testing.assert_allclose(r.peak_thrust_per_robot, j["peak_thrust_per_robot"], rtol=1e-8)
    assert len(r.peak_thrust_per_robot) == k
    assert r.peak_torque == pytest.approx(j["peak_torque"], rel=1e-8)
    assert r.max_tip_deflection == pytest.approx(j["max_tip_deflection"], rel=1e-6, abs=1e-12)
    assert r.constraint_violation == pytest.approx(j["constraint_violation"], abs=1e-9)
    assert r.final_time == pytest.approx(j["final_time"], rel=1e-12)
    assert r.grid_omega_h == pytest.approx(j["grid_omega_h"], rel=1e-12)
    assert r.replay_final_error == pytest.approx(j["replay_final_error"], rel=1e-6)
    assert r.open_loop_final_error == pytest.approx(j["open_loop_final_error"], rel=1e-6)
    assert [w["code"] for w in r.warnings] == [w["code"] for w in j["warnings"]]
    # The trajectory, point by point (the CSV has 12 significant digits).
    np.testing.assert_allclose(r.t, traj["t"], atol=1e-10)
    np.testing.assert_allclose(r.tip_position[:, 0], traj["tip_x"], atol=1e-9)
    np.testing.assert_allclose(r.tip_position[:, 1], traj["tip_y"], atol=1e-9)
    np.testing.assert_allclose(r.tip_deflection, traj["w_tip"], atol=1e-9)
    np.testing.assert_allclose(r.load_angle, traj["load_angle"], atol=1e-9)
    for jr in range(k):
        np.testing.assert_allclose(r.thrust[:, jr], traj[f"thrust{jr + 1}"], atol=1e-8)
        np.testing.assert_allclose(r.attitude[:, jr], traj[f"attitude{jr + 1}"], atol=1e-8)
    for i in range(r.tau.shape[1]):
        np.testing.assert_allclose(r.tau[:, i], traj[f"tau{i + 1}"], atol=1e-8)
        np.testing.assert_allclose(r.q[:, i], traj[f"theta{i + 1}"], atol=1e-9)


def test_paper_task_matches_cli(cli, tmp_path, paper_plan):
    j, traj = cli_plan(cli, tmp_path, PAPER_YAML)
    assert paper_plan.success
    assert paper_plan.status in ("success", "success_with_warnings")
    assert_matches_cli(paper_plan, j, traj, k=1)


def test_trapezoidal_matches_cli(cli, tmp_path, paper):
    r = magmas.plan(paper, TASK_YAML, intervals=N, transcription="trapezoidal")
    j, traj = cli_plan(cli, tmp_path, PAPER_YAML, "--transcription", "trapezoidal")
    assert r.t.shape == (N + 1,)
    assert_matches_cli(r, j, traj, k=1)


def test_two_robots_matches_cli(cli, tmp_path):
    s = magmas.System.from_dict(BATTERY["two_robots"])
    config = tmp_path / "two_robots.yaml"
    config.write_text(s.yaml())
    r = magmas.plan(s, TASK_YAML, intervals=N)
    j, traj = cli_plan(cli, tmp_path, config)
    assert r.success
    assert_matches_cli(r, j, traj, k=2)
    assert r.thrust.shape == (2 * N + 1, 2)
    assert np.all(r.peak_thrust_per_robot <= r.thrust_max + 1e-6)


def test_trajectory_shapes_and_contracts(paper, paper_plan):
    r = paper_plan
    P = 2 * N + 1  # Hermite-Simpson: the interval ends and midpoints
    n, k, nq = paper.n, paper.k, paper.nq
    assert r.t.shape == (P,)
    assert r.q.shape == r.qd.shape == r.qdd.shape == (P, nq)
    assert r.tau.shape == (P, n)
    assert r.thrust_force.shape == (P, 2 * k)
    assert r.u.shape == (P, paper.nu)
    assert r.tip_position.shape == (P, 2)
    assert r.tip_deflection.shape == r.tip_angle.shape == r.load_angle.shape == (P,)
    assert r.t[0] == 0.0 and r.t[-1] == pytest.approx(3.0)
    # u = [tau; |f|]; the peak thrust is the largest |f|.
    np.testing.assert_allclose(r.u[:, n:], np.hypot(r.thrust_force[:, 0::2], r.thrust_force[:, 1::2]))
    np.testing.assert_allclose(r.u[:, :n], r.tau)
    assert r.peak_thrust == pytest.approx(r.thrust.max(), rel=1e-12)
    assert r.peak_torque == pytest.approx(np.abs(r.tau).max(), rel=1e-12)
    # Rest to rest: at rest at both ends, the tip from (3.0, 0.2) to (3.0, 0.7).
    np.testing.assert_allclose(r.qd[0], 0.0, atol=1e-9)
    np.testing.assert_allclose(r.qd[-1], 0.0, atol=1e-7)
    np.testing.assert_allclose(r.tip_position[-1], [3.0, 0.7], atol=1e-6)
    # The module's own dynamics at the first point: the plan starts at the static equilibrium.
    d = paper.dynamics(r.q[0], r.qd[0], r.u[0], theta_ar=r.attitude[0])
    np.testing.assert_allclose(d.qddot, 0.0, atol=1e-6)
    np.testing.assert_allclose(d.tip_position, r.tip_position[0], atol=1e-9)
    assert "Solve_Succeeded" in r.message


def test_dict_task_equals_file(paper, paper_plan):
    r = magmas.plan(paper, task_dict(intervals=N))
    assert r.task_source == "<dict>"
    assert r.objective == pytest.approx(paper_plan.objective, rel=1e-10)
    np.testing.assert_allclose(r.q, paper_plan.q, atol=1e-10)
    # A dict with another target gives another plan.
    other = magmas.plan(paper, task_dict(intervals=N, target={"tip": [3.0, 0.5, 0.0], "tip_deflection": 0.0}))
    assert other.success
    np.testing.assert_allclose(other.tip_position[-1], [3.0, 0.5], atol=1e-6)
    assert abs(other.objective - paper_plan.objective) > 1e-6


def test_warm_start_reaches_the_same_plan(paper, paper_plan):
    r = magmas.plan(paper, TASK_YAML, intervals=N, warm_start=paper_plan)
    assert r.success
    assert r.objective == pytest.approx(paper_plan.objective, rel=1e-6)
    assert r.iterations <= paper_plan.iterations
    with pytest.raises(ValueError, match="warm_start"):
        magmas.plan(paper, TASK_YAML, intervals=N + 1, warm_start=paper_plan)


def test_failed_solve_is_a_status_not_an_exception(paper):
    r = magmas.plan(paper, TASK_YAML, intervals=N, max_iterations=2)
    assert not r.success
    assert r.status == "failure"
    assert "Maximum_Iterations" in r.solver_status or "iteration" in r.solver_status.lower()
    assert r.solver_status in r.message
    assert not r.replayed and r.replay_final_error is None
    assert r.warnings == []
    assert r.t.shape == (2 * N + 1,)  # the returned point is still there


@pytest.mark.parametrize(
    "task, pattern",
    [
        (task_dict(intervalz=N), "intervalz"),
        (task_dict(weights={"efort": 1.0}), r"weights\.efort"),
        (task_dict(intervals=0), "intervals"),
        (task_dict(transcription="euler"), "transcription"),
        (task_dict(target={"tip": [30.0, 0.7, 0.0]}), r"target\.tip"),
        (task_dict(bounds={"thrust_max": [20.0, 20.0]}), r"thrust_max"),
    ],
    ids=["unknown key", "unknown nested key", "intervals", "transcription", "out of reach", "thrust list size"],
)
def test_bad_task_dict_raises_naming_the_key(paper, task, pattern):
    with pytest.raises(ValueError, match=pattern) as e:
        magmas.plan(paper, task)
    assert not re.search(r"<dict>:\d+", str(e.value))  # the generated YAML's line numbers are not shown


def test_bad_options_raise_naming_them(paper, tmp_path):
    with pytest.raises(ValueError, match="intervals"):
        magmas.plan(paper, TASK_YAML, intervals=-3)
    with pytest.raises(ValueError, match="transcription"):
        magmas.plan(paper, TASK_YAML, transcription="euler")
    with pytest.raises(ValueError, match="hessian"):
        magmas.plan(paper, TASK_YAML, hessian="bfgs")
    with pytest.raises(ValueError, match="replay_control_rate"):
        magmas.plan(paper, TASK_YAML, intervals=N, replay_control_rate=0.0)
    with pytest.raises(ValueError, match="task"):
        magmas.plan(paper, 42)
    with pytest.raises(ValueError, match="no_such_task"):
        magmas.plan(paper, str(tmp_path / "no_such_task.yaml"))
    # A file's error names the file, its line and the key.
    bad = tmp_path / "bad.yaml"
    bad.write_text(pathlib.Path(TASK_YAML).read_text().replace("intervals: 50", "intervalz: 50"))
    with pytest.raises(ValueError, match=r"bad\.yaml:\d+.*intervalz"):
        magmas.plan(paper, bad)
