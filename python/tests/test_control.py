"""The paper's controllers, the vibration LQR and Theorem 1 from Python, against the C++ library
(`magmas paper/controllability --json`) and against independent checks (the Riccati equation)."""
import numpy as np
import pytest

import magmas
from conftest import BATTERY, PAPER_YAML, system_and_file

PULSES = [{"position": None, "force": [5.0, 15.0], "start": t, "duration": 0.05} for t in (8.0, 16.0)]


def paper_runs(s, duration):
    """The paper study's 2 scenarios x 3 controllers through the bindings: {(scenario, kind): result}."""
    out = {}
    for scenario in (1, 2):
        pulses = []
        if scenario == 2:
            pulses = [dict(p, position=s.load_length) for p in PULSES if p["start"] < duration]
        for kind in ("proposed", "feedforward", "pd"):
            c = magmas.PaperController(s, kind)
            out[scenario, kind] = s.simulate(duration, controller=c, pulses=pulses, **c.initial_state())
    return out


@pytest.mark.parametrize("name", ["paper", "four_links"])
def test_paper_study_matches_cli(cli, tmp_path, name):
    s, path = system_and_file(name, tmp_path)
    duration = 10.0
    j = cli("paper", "--config", path, "--duration", duration, "--no-figures", "--out", tmp_path / "paper")
    runs = paper_runs(s, duration)
    for m in j["runs"]:
        r = runs[m["scenario"], m["controller"]]
        assert r.status == m["status"]
        w = r.tip_deflection[:-1]  # the study measures at every controller tick (not the final time)
        assert np.sqrt(np.mean(w**2)) == pytest.approx(m["rms_tip_deflection_m"], rel=1e-8)
        assert np.abs(w).max() == pytest.approx(m["peak_tip_deflection_m"], rel=1e-8)
        np.testing.assert_allclose(r.thrust[:-1].max(axis=0), m["peak_thrust_n"], rtol=1e-8)


def test_proposed_controller_damps_vibration_better_than_pd():
    s = magmas.System.from_yaml(PAPER_YAML)
    runs = paper_runs(s, 20.0)
    rms = {k: np.sqrt(np.mean(runs[2, k].tip_deflection ** 2)) for k in ("proposed", "pd")}
    assert rms["proposed"] < rms["pd"]


def test_step_is_the_first_tick_of_simulate():
    s = magmas.System.from_dict(BATTERY["two_robots"])
    c = magmas.PaperController(s, "proposed")
    ic = c.initial_state()
    u = c.step(0.0, ic["q0"], ic["qd0"], ic["theta_ar0"])
    r = s.simulate(0.01, controller=magmas.PaperController(s, "proposed"), **ic)
    np.testing.assert_allclose(u.tau, r.tau_cmd[0], rtol=1e-13, atol=1e-12)
    np.testing.assert_allclose(u.thrust, r.thrust_cmd[0], rtol=1e-13, atol=1e-12)
    # On the reference at t = 0 the end-effector error is zero, and the thrust is the feedforward
    # (the load starts at delta_e, at rest).
    np.testing.assert_allclose(c.diagnostics["error"], 0.0, atol=1e-9)
    np.testing.assert_allclose(u.thrust, c.diagnostics["lambda_ff"], rtol=1e-9)


@pytest.mark.parametrize("name", ["paper", "three_modes", "two_robots"])
def test_vibration_lqr_solves_the_riccati_equation(name):
    s = magmas.System.from_yaml(PAPER_YAML) if name == "paper" else magmas.System.from_dict(BATTERY[name])
    lqr = magmas.vibration_lqr(s)
    assert lqr["success"], lqr["message"]
    F, G, Q, R, P, K = (lqr[k] for k in ("F", "G", "Q", "R", "P", "K"))
    assert F.shape == (2 * s.m, 2 * s.m) and G.shape == (2 * s.m, s.k) and K.shape == (s.k, 2 * s.m)
    care = F.T @ P + P @ F - P @ G @ np.linalg.solve(R, G.T @ P) + Q
    assert np.abs(care).max() < 1e-8 * np.abs(Q).max() * 1e3
    np.testing.assert_allclose(K, np.linalg.solve(R, G.T @ P), rtol=1e-9, atol=1e-12)
    assert np.linalg.eigvals(F - G @ K).real.max() < 0
    np.testing.assert_array_equal(magmas.PaperController(s).lqr_gain, K)


def test_gains_override():
    s = magmas.System.from_yaml(PAPER_YAML)
    heavy = magmas.vibration_lqr(s, gains={"lqr_r_thrust": 1e-1})["K"]
    light = magmas.vibration_lqr(s)["K"]
    assert np.abs(heavy).max() < np.abs(light).max()  # a costlier thrust, a smaller gain
    c = magmas.PaperController(s, gains={"Ke": [100.0, 100.0, 25.0]})
    np.testing.assert_array_equal(c.gains["Ke"], [100.0, 100.0, 25.0])
    with pytest.raises(ValueError, match=r"control\.Ke"):
        magmas.PaperController(s, gains={"Ke": [1.0, 2.0]})
    with pytest.raises(ValueError, match="unknown key 'Kee'"):
        magmas.PaperController(s, gains={"Kee": [1.0, 2.0, 3.0]})
    with pytest.raises(ValueError, match="kind: expected"):
        magmas.PaperController(s, "lqr")


def test_python_reference():
    s = magmas.System.from_yaml(PAPER_YAML)
    nominal = np.array([0.7, 0.4, 0.0])
    c = magmas.PaperController(s, reference=lambda t: (nominal, np.zeros(3), np.zeros(3)))
    r = s.simulate(5.0, controller=c, **c.initial_state())
    assert r.success
    # Holding the pose: the end-effector stays on it.
    np.testing.assert_allclose(s.dynamics(r.q[-1]).end_effector_pose, nominal, atol=1e-3)
    with pytest.raises(ValueError, match="reference pose: expected 3 values"):
        bad = magmas.PaperController(s, reference=lambda t: (np.zeros(2), np.zeros(3), np.zeros(3)))
        s.simulate(0.1, controller=bad)


def test_controller_preconditions():
    d = BATTERY["two_robots"].copy()
    d["aerial_robots"] = []
    with pytest.raises(ValueError):
        magmas.PaperController(magmas.System.from_dict(d))


@pytest.mark.parametrize("name", ["paper", "two_robots", "three_modes"])
def test_controllability_matches_cli(cli, tmp_path, name):
    s, path = system_and_file(name, tmp_path)
    r = s.controllability()
    j = cli("controllability", "--config", path)
    assert r["controllable"] == j["controllable"] and r["rank"] == j["rank"]
    assert r["condition_number"] == pytest.approx(j["condition_number"], rel=1e-9)
    np.testing.assert_allclose(r["det_Cs"], j["det_Cs_per_robot"] if s.k > 1 else [j["det_Cs"]], rtol=1e-9)
    np.testing.assert_allclose(r["F"], j["F"], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(r["G"], j["G"], rtol=1e-12, atol=1e-12)
    # Kalman rank of [G, FG, ...] in numpy agrees.
    F, G = r["F"], r["G"]
    C = np.hstack([np.linalg.matrix_power(F, i) @ G for i in range(F.shape[0])])
    assert (np.linalg.matrix_rank(C) == F.shape[0]) == r["controllable"]


def test_thrust_along_the_load_is_not_controllable():
    s = magmas.System.from_yaml(PAPER_YAML)
    r = s.controllability(theta_rel=np.pi / 2)
    assert not r["controllable"] and not r["control"]["satisfied"]
