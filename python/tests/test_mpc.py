"""The MPC controllers (magmas.LinearMpc, magmas.NonlinearMpc, magmas.RtiMpc) against what the C++
guarantees: at the reference's static equilibrium every MPC commands the feedforward (15) (the
tracking problem's optimum is the reference itself), the linear MPC equals its discrete LQR while
no thrust bound binds (qp/linear_mpc.hpp), the commanded thrusts stay within the bounds, and the
two C++ computations of the feedforward (the paper controller's (15) and the MPCs' static
equilibrium) agree. No CLI verb prints one MPC command, hence the invariants.
"""
import numpy as np
import pytest

import magmas
from conftest import BATTERY, PAPER_YAML, REPO

TASK_YAML = str(REPO / "experiments" / "tasks" / "rest_to_rest.yaml")


@pytest.fixture(scope="module")
def paper():
    return magmas.System.from_yaml(PAPER_YAML)


def step(c, *args):
    """c.step(*args) as one dict: the command's tau, thrust, attitude_rate and c.last_step."""
    u = c.step(*args)
    assert isinstance(u, magmas.Command)
    d = dict(c.last_step)
    d.update(tau=u.tau, thrust=u.thrust, attitude_rate=u.attitude_rate)
    return d


def kicked(state, rate):
    """The state with the modal rates kicked by +-rate (modal units / s)."""
    qd = state["qd0"].copy()
    qd[-2:] += [rate, -rate]
    return state["q0"], qd, state["theta_ar0"]


@pytest.mark.parametrize("cls, tol", [(magmas.RtiMpc, 1e-8), (magmas.NonlinearMpc, 1e-4)], ids=["rti", "nmpc"])
def test_nonlinear_mpc_commands_the_feedforward_at_equilibrium(paper, cls, tol):
    c = cls(paper, "hold")
    assert isinstance(c, magmas.Controller)
    x0 = c.initial_state()
    ref = c.reference_at(0.0)
    # The initial state is the reference's equilibrium (same IK, same (15)).
    np.testing.assert_allclose(x0["q0"], ref["q"], atol=1e-10)
    np.testing.assert_allclose(x0["qd0"], 0.0, atol=1e-12)
    r = step(c, 0.0, x0["q0"], x0["qd0"], x0["theta_ar0"])
    assert r["tick"] is not None and r["tick"]["success"], r["tick"]
    np.testing.assert_allclose(r["tau"], ref["tau"], rtol=tol, atol=tol)
    np.testing.assert_allclose(r["thrust"], ref["thrust"], rtol=tol)
    np.testing.assert_allclose(r["attitude_rate"], 0.0, atol=1e-3)
    assert r["tau"].shape == (paper.n,) and r["thrust"].shape == r["attitude_rate"].shape == (paper.k,)
    assert c.failures == 0 and len(c.ticks) == 1


def test_linear_mpc_commands_the_feedforward_at_equilibrium(paper):
    lin = magmas.LinearMpc(paper, "hold")
    rti = magmas.RtiMpc(paper, "hold")
    x0 = lin.initial_state()
    r = step(lin, 0.0, x0["q0"], x0["qd0"], x0["theta_ar0"])
    np.testing.assert_allclose(r["thrust"], r["lambda_ff"], rtol=1e-12)
    np.testing.assert_allclose(r["xi"], r["xi_d"], atol=1e-9)
    # The controller's (15) and the MPCs' static equilibrium: one feedforward, two codes.
    ref = rti.reference_at(0.0)
    np.testing.assert_allclose(r["thrust"], ref["thrust"], rtol=1e-9)
    np.testing.assert_allclose(r["tau"], ref["tau"], rtol=1e-8)
    np.testing.assert_allclose(r["delta_e"], ref["q"][paper.n:], rtol=1e-9)


def test_linear_mpc_equals_discrete_lqr_until_a_bound_binds(paper):
    def first_thrust(kind, rate):
        c = magmas.LinearMpc(paper, "hold", kind=kind)
        return step(c, 0.0, *kicked(c.initial_state(), rate))["thrust"]

    hold = magmas.LinearMpc(paper, "hold")
    ff = step(hold, 0.0, *kicked(hold.initial_state(), 0.0))
    # Small kick: no bound binds over the horizon, MPC = DLQR (C++: tested to 1e-6).
    small_mpc, small_dlqr = first_thrust("mpc", 0.1), first_thrust("dlqr", 0.1)
    np.testing.assert_allclose(small_mpc, small_dlqr, rtol=1e-6)
    assert abs(small_mpc[0] - ff["lambda_ff"][0]) > 1e-3  # the kick does move the thrust
    # Large kick: the DLQR asks for more than thrust_max; the MPC stays within the bounds.
    big_mpc, big_dlqr = first_thrust("mpc", 20.0), first_thrust("dlqr", 20.0)
    assert big_dlqr[0] > paper.thrust_max[0]
    assert paper.thrust_min[0] - 1e-9 <= big_mpc[0] <= paper.thrust_max[0] + 1e-9


def test_rti_thrust_within_bounds_and_ticks_at_its_rate(paper):
    c = magmas.RtiMpc(paper, "hold", rate=100.0)
    q, qd, th = kicked(c.initial_state(), 2.0)
    ticks = 0
    for i in range(31):  # 30 ms at the 1 kHz control rate: ticks at 0, 10, 20, 30 ms
        r = step(c, 1e-3 * i, q, qd, th)
        ticks += r["tick"] is not None
        assert np.all(r["thrust"] >= paper.thrust_min - 1e-9) and np.all(r["thrust"] <= paper.thrust_max + 1e-9)
        assert np.all(np.isfinite(r["tau"]))
    assert ticks == 4 and len(c.ticks) == 4
    np.testing.assert_allclose([k["time"] for k in c.ticks], [0.0, 0.01, 0.02, 0.03], atol=1e-12)
    assert all(k["success"] for k in c.ticks)
    assert c.ticks[1]["preparation_seconds"] > 0.0 and c.ticks[1]["feedback_seconds"] > 0.0
    assert c.real_time_factor > 0.0
    assert set(c.preparation_times) == {"reference", "linearise", "build_qp", "condense"}


def test_rti_on_two_robots_commands_their_feedforward():
    s = magmas.System.from_dict(BATTERY["two_robots"])
    c = magmas.RtiMpc(s, "hold")
    x0 = c.initial_state()
    r = step(c, 0.0, x0["q0"], x0["qd0"], x0["theta_ar0"])
    ref = c.reference_at(0.0)
    assert r["thrust"].shape == (2,)
    np.testing.assert_allclose(r["thrust"], ref["thrust"], rtol=1e-8)
    np.testing.assert_allclose(r["tau"], ref["tau"], rtol=1e-8, atol=1e-8)


def test_plan_as_reference(paper):
    plan = magmas.plan(paper, TASK_YAML, intervals=10)
    assert plan.success
    c = magmas.RtiMpc(paper, plan)
    assert c.reference_kind == "plan"
    # Its end-effector pose at t = 0 and after T: the plan's first and last points.
    for t, p in ((0.0, 0), (plan.final_time + 1.0, -1)):
        pose = c.reference_pose(t)
        np.testing.assert_allclose(pose["pose"], paper.dynamics(plan.q[p]).end_effector_pose, atol=1e-12)
    # Mid-plan: the rate is the plan's J theta' (Hermite interpolation is exact at the points).
    mid = plan.t.size // 2
    ee = [paper.dynamics(plan.q[mid + d]).end_effector_pose for d in (-1, 1)]
    fd = (ee[1] - ee[0]) / (plan.t[mid + 1] - plan.t[mid - 1])
    np.testing.assert_allclose(c.reference_pose(plan.t[mid])["velocity"], fd, atol=5e-3)
    # The plan starts at the equilibrium (15) with its feedforward, as the MPC's reference does,
    # and ends on the same arm pose.
    ref0 = c.reference_at(0.0)
    np.testing.assert_allclose(ref0["q"], plan.q[0], atol=1e-8)
    np.testing.assert_allclose(ref0["tau"], plan.tau[0], rtol=1e-7)
    np.testing.assert_allclose(ref0["thrust"], plan.thrust[0], rtol=1e-7)
    np.testing.assert_allclose(c.reference_at(plan.final_time + 1.0)["q"][:paper.n], plan.q[-1, :paper.n], atol=1e-8)
    # From there the MPC anticipates the motion (its command leaves the hold), within the bounds.
    x0 = c.initial_state()
    r = step(c, 0.0, x0["q0"], x0["qd0"], x0["theta_ar0"])
    assert r["tick"]["success"]
    assert np.all(r["thrust"] <= paper.thrust_max + 1e-9) and np.all(r["thrust"] >= paper.thrust_min - 1e-9)


def test_callable_reference_equals_the_constant_pose(paper):
    pose = paper.gains["nominal_pose"]
    calls = []

    def ref(t):
        calls.append(t)
        return pose

    a = magmas.RtiMpc(paper, ref)
    b = magmas.RtiMpc(paper, "hold")
    assert a.reference_kind == "callable" and b.reference_kind == "hold"
    x0 = b.initial_state()
    ra = step(a, 0.0, x0["q0"], x0["qd0"], x0["theta_ar0"])
    rb = step(b, 0.0, x0["q0"], x0["qd0"], x0["theta_ar0"])
    assert calls
    np.testing.assert_array_equal(ra["tau"], rb["tau"])
    np.testing.assert_array_equal(ra["thrust"], rb["thrust"])
    # An exception of the Python reference reaches the caller.
    def broken(t):
        raise ZeroDivisionError("broken reference")
    with pytest.raises(ZeroDivisionError, match="broken reference"):
        step(magmas.RtiMpc(paper, broken), 0.0, x0["q0"], x0["qd0"])


@pytest.mark.skipif(not hasattr(magmas.System, "simulate"), reason="System.simulate not in this build")
def test_simulate_runs_the_controller(paper):
    c = magmas.RtiMpc(paper, "hold")
    x0 = c.initial_state()
    res = paper.simulate(0.3, q0=x0["q0"], qd0=x0["qd0"], theta_ar0=x0["theta_ar0"], controller=c)
    assert res.success, res.message
    assert np.abs(res.tip_deflection).max() < 1e-4  # it holds the equilibrium
    assert len(c.ticks) == 30  # 100 Hz over 0.3 s


def test_bad_states_raise_naming_them(paper):
    c = magmas.RtiMpc(paper, "hold")
    x0 = c.initial_state()
    with pytest.raises(ValueError, match=r"q: expected 5 values"):
        step(c, 0.0, x0["q0"][:4], x0["qd0"])
    with pytest.raises(ValueError, match=r"qd: expected 5 values"):
        step(c, 0.0, x0["q0"], np.zeros(6))
    with pytest.raises(ValueError, match=r"theta_ar: expected 1 values"):
        step(c, 0.0, x0["q0"], x0["qd0"], np.zeros(2))
    with pytest.raises(ValueError, match=r"q\[1\]"):
        step(c, 0.0, np.array([0.0, np.nan, 0, 0, 0]), x0["qd0"])
    with pytest.raises(ValueError, match=r"^t:"):
        step(c, float("inf"), x0["q0"], x0["qd0"])
    assert len(c.ticks) == 0  # nothing ran


def test_bad_settings_raise_naming_them(paper):
    with pytest.raises(ValueError, match="rate"):
        magmas.RtiMpc(paper, rate=-1.0)
    with pytest.raises(ValueError, match="intervals"):
        magmas.NonlinearMpc(paper, intervals=1)
    with pytest.raises(ValueError, match="joint_angel"):
        magmas.RtiMpc(paper, weights={"joint_angel": 1.0})
    with pytest.raises(ValueError, match="torque"):
        magmas.NonlinearMpc(paper, weights={"torque": -1.0})
    with pytest.raises(ValueError, match="transcription"):
        magmas.NonlinearMpc(paper, transcription="euler")
    with pytest.raises(ValueError, match="kind"):
        magmas.LinearMpc(paper, kind="pid")
    with pytest.raises(ValueError, match="horizon"):
        magmas.LinearMpc(paper, horizon=0)
    with pytest.raises(ValueError, match="reference"):
        magmas.RtiMpc(paper, "circle")
    with pytest.raises(ValueError, match="reference: expected 3 values"):
        magmas.RtiMpc(paper, [1.0, 2.0])
    # Sizes the MPCs do not cover (k = 0: no robot).
    no_robot = dict(BATTERY["four_links"], aerial_robots=[])
    with pytest.raises(ValueError):
        magmas.RtiMpc(magmas.System.from_dict(no_robot))


def test_reference_inputs(paper):
    x0 = magmas.RtiMpc(paper, "hold").initial_state()
    pose = np.asarray(paper.gains["nominal_pose"])
    # A callable returning (pose, velocity, acceleration): zero rates = the constant pose.
    a = magmas.LinearMpc(paper, lambda t: (pose, np.zeros(3), np.zeros(3)))
    b = magmas.LinearMpc(paper, pose)
    np.testing.assert_array_equal(a.reference_pose(0.5)["pose"], pose)
    np.testing.assert_array_equal(step(a, 0.0, x0["q0"], x0["qd0"])["tau"], step(b, 0.0, x0["q0"], x0["qd0"])["tau"])
    # A callable returning something else: ValueError naming the reference and its time.
    with pytest.raises(ValueError, match=r"reference\(0\.0+\)"):
        magmas.LinearMpc(paper, lambda t: "up").step(0.0, x0["q0"], x0["qd0"])
    # A failed plan cannot be tracked.
    failed = magmas.plan(paper, TASK_YAML, intervals=6, max_iterations=1)
    assert not failed.success
    with pytest.raises(ValueError, match="the plan failed"):
        magmas.RtiMpc(paper, failed)
    # The eight-shaped default moves: its pose at t = 1 s is not the nominal one.
    eight = magmas.NonlinearMpc(paper)
    assert eight.reference_kind == "eight"
    assert np.abs(eight.reference_pose(1.0)["pose"] - pose).max() > 0.05
