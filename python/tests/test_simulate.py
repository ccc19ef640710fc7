"""System.simulate against `magmas simulate --json` (the same C++ simulator), the energy balance
(an invariant of the exact solution), Python controllers against C++ ones, and bad input."""
import numpy as np
import pytest

import magmas
from conftest import BATTERY, PAPER_YAML, system_and_file

fmt = lambda v: ",".join(repr(float(x)) for x in v)


def cases(tmp_path):
    return [(name, *system_and_file(name, tmp_path)) for name in ("paper", "four_links", "two_robots", "stiff_load")]


def initial(s):
    q0 = np.zeros(s.nq)
    q0[:s.n] = np.linspace(0.3, -0.2, s.n)
    q0[s.n] = 0.02
    return q0


def test_constant_input_matches_cli(cli, tmp_path):
    for name, s, path in cases(tmp_path):
        q0 = initial(s)
        tau = np.linspace(5.0, 1.0, s.n)
        thrust = np.full(s.k, 4.0)
        r = s.simulate(2.0, q0=q0, tau=tau, thrust=thrust)
        j = cli("simulate", "--config", path, "--duration", 2.0, "--q0", fmt(q0), "--tau", fmt(tau),
                "--thrust", fmt(thrust), "--out", tmp_path / name)
        assert r.status == j["status"], name
        np.testing.assert_allclose(r.final_q, j["q"], rtol=1e-12, atol=1e-12, err_msg=name)
        np.testing.assert_allclose(r.final_qd, j["qdot"], rtol=1e-12, atol=1e-12, err_msg=name)
        assert r.substeps == j["substeps"], name
        assert r.energy_residual == pytest.approx(j["energy_balance_error"], rel=1e-6, abs=1e-12)
        # The arrays: ticks + 1 rows, the last one the final state; the input as given.
        assert r.t.shape == (2001,) and r.q.shape == (2001, s.nq) and r.thrust.shape == (2001, s.k)
        np.testing.assert_array_equal(r.q[-1], r.final_q)
        np.testing.assert_array_equal(r.q[0], q0)
        np.testing.assert_array_equal(r.tau, np.tile(tau, (2001, 1)))
        np.testing.assert_allclose(r.tip_deflection, [s.dynamics(q).tip_deflection for q in r.q], atol=1e-15)


def test_free_response_conserves_energy():
    """Undamped paper system: E(t) constant along the recorded trajectory (RK4, dt = 1 ms)."""
    s = magmas.System.from_yaml(PAPER_YAML)
    r = s.simulate(5.0, q0=initial(s))
    assert r.success, r.message
    E = np.array([s.dynamics(q, qd).total_energy for q, qd in zip(r.q[::50], r.qd[::50])])
    # RK4's drift at dt = 1 ms on this swing is ~2e-6 of the energy scale (the simulator's own
    # tolerance is 1e-4); the recorded end agrees with the simulator's energy residual.
    assert np.abs(E - E[0]).max() < 1e-5 * r.energy_scale
    assert E[-1] - E[0] == pytest.approx(r.energy_residual, rel=1e-6)
    assert r.work_in == 0.0 and r.work_damping == 0.0


def test_python_controller_equals_cpp_constant_input():
    s = magmas.System.from_dict(BATTERY["two_robots"])
    tau, thrust = np.array([3.0, 2.0, 1.0]), np.array([2.0, 3.0])
    a = s.simulate(1.0, q0=initial(s), tau=tau, thrust=thrust)
    calls = []

    def law(t, q, qd, theta_ar):
        calls.append(t)
        return tau, thrust

    b = s.simulate(1.0, q0=initial(s), controller=law)
    np.testing.assert_array_equal(a.q, b.q)
    assert len(calls) == 1000  # one per tick, none at the final time
    # A returned Command works the same.
    c = s.simulate(1.0, q0=initial(s), controller=lambda t, q, qd, th: magmas.Command(tau, thrust))
    np.testing.assert_array_equal(a.q, c.q)


def test_saturation_is_recorded():
    s = magmas.System.from_yaml(PAPER_YAML)
    r = s.simulate(0.5, controller=lambda t, q, qd, th: (np.zeros(3), np.array([1e3])))
    np.testing.assert_allclose(r.thrust, s.thrust_max[0])
    np.testing.assert_allclose(r.thrust_cmd, 1e3)
    assert r.saturation["thrust_ticks"] == [500]


def test_stiff_load_is_substepped_and_said():
    s = magmas.System.from_dict(BATTERY["stiff_load"])
    r = s.simulate(1.0, q0=initial(s), dt=0.01)
    assert r.substeps > 1 and "substep" in r.note
    assert r.success


def test_bad_input_raises_value_error():
    s = magmas.System.from_yaml(PAPER_YAML)
    with pytest.raises(ValueError, match="q0: expected 5 values"):
        s.simulate(1.0, q0=np.zeros(3))
    with pytest.raises(ValueError, match="duration"):
        s.simulate(-1.0)
    with pytest.raises(ValueError, match="integrator"):
        s.simulate(1.0, integrator="euler")
    with pytest.raises(ValueError, match=r"pulses\[0\]: unknown key 'forse'"):
        s.simulate(1.0, pulses=[{"position": 2.5, "forse": [1, 0], "start": 0.1, "duration": 0.1}])
    with pytest.raises(ValueError, match=r"pulses\[0\]\.force: expected 2 numbers"):
        s.simulate(1.0, pulses=[{"position": 2.5, "force": [1, 0, 3], "start": 0.1, "duration": 0.1}])
    with pytest.raises(ValueError, match=r"position"):
        s.simulate(1.0, pulses=[{"position": 9.0, "force": [1, 0], "start": 0.1, "duration": 0.1}])
    with pytest.raises(ValueError, match="controller: expected None"):
        s.simulate(1.0, controller=42)
    with pytest.raises(ValueError, match="controller's thrust: expected 1 values"):
        s.simulate(1.0, controller=lambda t, q, qd, th: (np.zeros(3), np.zeros(2)))
    with pytest.raises(ValueError, match="tau and thrust are the constant input"):
        s.simulate(1.0, controller=lambda t, q, qd, th: (np.zeros(3), np.zeros(1)), tau=np.zeros(3))
    with pytest.raises(ZeroDivisionError):  # a Python error in a controller propagates as itself
        s.simulate(1.0, controller=lambda t, q, qd, th: 1 / 0)
    other = magmas.System.from_dict(BATTERY["two_robots"])
    with pytest.raises(ValueError, match="controller: made for a system"):
        s.simulate(1.0, controller=magmas.PaperController(other))


def test_blow_up_is_a_status_not_an_exception():
    s = magmas.System.from_yaml(PAPER_YAML)
    r = s.simulate(5.0, tau=np.array([1e6, 0.0, 0.0]))
    assert not r.success and r.status in ("blow-up", "non-finite") and r.message
    assert r.q.shape[0] >= 1 and np.isfinite(r.q).all()
