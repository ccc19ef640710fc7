"""magmas.System and System.dynamics against the C++ library (`magmas modes/dynamics --json`) and
against invariants of eq. (10): M symmetric positive definite, T = 1/2 qd^T M qd, dM/dt - 2C skew
symmetric, qddot solving the equation, the mode shapes' mass orthonormality."""
import numpy as np
import pytest

import magmas
from conftest import BATTERY, PAPER_YAML, TWO_ROBOTS_YAML, paper_dict, system_and_file


def systems_with_yaml(tmp_path):
    """(name, System, yaml path) for the paper's, the shipped two-robot and the battery systems."""
    out = [("two_robots_yaml", magmas.System.from_yaml(TWO_ROBOTS_YAML), TWO_ROBOTS_YAML)]
    return out + [(name, *system_and_file(name, tmp_path)) for name in ("paper", *BATTERY)]


def test_done_when_paper_frequencies():
    s = magmas.System.from_yaml(PAPER_YAML)
    assert s.n == 3 and s.m == 2 and s.k == 1 and s.nq == 5 and s.nu == 4
    # The paper's load with its tip robot: 0.4717 and 6.393 Hz (README, "Modal beam").
    np.testing.assert_allclose(s.frequencies_hz, [0.47172784, 6.3934089], rtol=1e-7)


def test_frequencies_and_shapes_match_cli(cli, tmp_path):
    for name, s, path in systems_with_yaml(tmp_path):
        j = cli("modes", "--config", path)
        np.testing.assert_allclose(s.frequencies_hz, j["frequencies_hz"], rtol=1e-12, err_msg=name)


def test_from_dict_equals_from_yaml():
    a = magmas.System.from_yaml(PAPER_YAML)
    b = magmas.System.from_dict(paper_dict())
    np.testing.assert_array_equal(a.frequencies_hz, b.frequencies_hz)
    q = np.array([0.3, -0.2, 0.1, 0.01, -0.002])
    np.testing.assert_array_equal(a.dynamics(q).mass_matrix, b.dynamics(q).mass_matrix)
    # The YAML text round-trips exactly.
    c = magmas.System.from_dict(paper_dict())
    assert c.yaml() == a.yaml().replace(PAPER_YAML, "<dict>") or c.yaml() == a.yaml()


def test_yaml_round_trip(tmp_path):
    for name, s, path in systems_with_yaml(tmp_path):
        again = magmas.System.from_yaml(path)
        assert again.yaml() == s.yaml(), name
        np.testing.assert_array_equal(again.frequencies_hz, s.frequencies_hz)


def random_state(s, rng):
    q = np.concatenate([rng.uniform(-1.0, 1.0, s.n), rng.uniform(-0.05, 0.05, s.m)])
    qd = rng.uniform(-1.0, 1.0, s.nq)
    u = np.concatenate([rng.uniform(-20.0, 20.0, s.n), rng.uniform(0.0, 15.0, s.k)])
    return q, qd, u


def test_dynamics_match_cli(cli, tmp_path):
    rng = np.random.default_rng(7)
    fmt = lambda v: ",".join(repr(float(x)) for x in v)
    for name, s, path in systems_with_yaml(tmp_path):
        q, qd, u = random_state(s, rng)
        d = s.dynamics(q, qd, u)
        j = cli("dynamics", "--config", path, "--q", fmt(q), "--qd", fmt(qd), "--u", fmt(u))
        for key in ("mass_matrix", "coriolis_matrix", "coriolis", "gravity", "stiffness", "damping",
                    "input_matrix", "qddot", "end_effector_pose", "tip_position", "theta_ar"):
            np.testing.assert_allclose(getattr(d, key), j[key], rtol=1e-12, atol=1e-12, err_msg=f"{name}: {key}")
        for key in ("kinetic_energy", "potential_gravity", "potential_elastic", "tip_angle"):
            assert getattr(d, key) == pytest.approx(j[key], rel=1e-12, abs=1e-12), f"{name}: {key}"


@pytest.mark.parametrize("name", ["paper", *BATTERY])
def test_dynamics_invariants(name):
    s = magmas.System.from_yaml(PAPER_YAML) if name == "paper" else magmas.System.from_dict(BATTERY[name])
    rng = np.random.default_rng(11)
    for _ in range(5):
        q, qd, u = random_state(s, rng)
        d = s.dynamics(q, qd, u)
        M = d.mass_matrix
        np.testing.assert_allclose(M, M.T, atol=1e-12)
        assert np.linalg.eigvalsh(M).min() > 0
        assert d.kinetic_energy == pytest.approx(0.5 * qd @ M @ qd, rel=1e-11)
        # Equation (10) holds for the returned qddot.
        residual = M @ d.qddot + d.coriolis + d.gravity + d.stiffness @ q + d.damping @ qd - d.input_matrix @ u
        np.testing.assert_allclose(residual, 0.0, atol=1e-9 * (1 + np.abs(d.input_matrix @ u).max()))
        np.testing.assert_allclose(d.coriolis_matrix @ qd, d.coriolis, rtol=1e-10, atol=1e-10)
        # dM/dt along qd by a central difference: dM/dt - 2C is skew symmetric.
        h = 1e-6
        Mdot = (s.dynamics(q + h * qd).mass_matrix - s.dynamics(q - h * qd).mass_matrix) / (2 * h)
        N = Mdot - 2 * d.coriolis_matrix
        np.testing.assert_allclose(N + N.T, 0.0, atol=1e-6 * (1 + np.abs(Mdot).max()))
        # g = dU_g/dq by central differences.
        g_fd = np.array([(s.dynamics(q + h * e).potential_gravity - s.dynamics(q - h * e).potential_gravity) / (2 * h)
                         for e in np.eye(s.nq)])
        np.testing.assert_allclose(d.gravity, g_fd, rtol=1e-6, atol=1e-6)


@pytest.mark.parametrize("name", ["paper", "three_modes", "two_robots"])
def test_mode_shapes_are_mass_orthonormal(name):
    """int phi_i phi_j rhoA dx + sum_r m_r phi_i(x_r) phi_j(x_r) = delta_ij (trapezoid quadrature)."""
    s = magmas.System.from_yaml(PAPER_YAML) if name == "paper" else magmas.System.from_dict(BATTERY[name])
    x = np.linspace(0.0, s.load_length, 20001)
    phi = s.mode_shapes(x)
    assert phi.shape == (x.size, s.m)
    w = np.full(x.size, x[1] - x[0])
    w[0] = w[-1] = w[0] / 2
    mass = (phi * (s.rhoA * w)[:, None]).T @ phi
    at_robots = s.mode_shapes(s.robot_positions)
    mass += (at_robots * s.robot_masses[:, None]).T @ at_robots
    np.testing.assert_allclose(mass, np.eye(s.m), atol=1e-6)
    # Clamped: phi(0) = phi'(0) = 0; omega_i^2 = EI int phi_i''^2 dx.
    np.testing.assert_allclose(s.mode_shapes([0.0]), 0.0, atol=1e-12)
    np.testing.assert_allclose(s.mode_shapes([0.0], derivative=1), 0.0, atol=1e-9)
    curv = s.mode_shapes(x, derivative=2)
    np.testing.assert_allclose(s.EI * (curv**2 * w[:, None]).sum(axis=0), s.omega**2, rtol=1e-5)


def test_bad_input_raises_value_error():
    s = magmas.System.from_yaml(PAPER_YAML)
    with pytest.raises(ValueError, match=r"q: expected 5 values"):
        s.dynamics(np.zeros(4))
    with pytest.raises(ValueError, match=r"u: expected 4 values"):
        s.dynamics(np.zeros(5), np.zeros(5), np.zeros(3))
    with pytest.raises(ValueError, match=r"q\[2\]: expected a finite number"):
        s.dynamics(np.array([0, 0, np.nan, 0, 0]))
    with pytest.raises(ValueError, match=r"x\[0\]: expected a load point"):
        s.mode_shapes([3.0])
    with pytest.raises(ValueError, match="nosuch.yaml"):
        magmas.System.from_yaml("nosuch.yaml")
    d = paper_dict()
    d["load"]["EI"] = -1.0
    with pytest.raises(ValueError, match=r"load\.EI.*positive"):
        magmas.System.from_dict(d)
    d = paper_dict()
    d["load"]["stiffnes"] = 1.0
    with pytest.raises(ValueError, match=r"stiffnes"):
        magmas.System.from_dict(d)
    d = paper_dict()
    d["load"]["modes"] = object()
    with pytest.raises(ValueError, match=r"load\.modes"):
        magmas.System.from_dict(d)
    with pytest.raises(ValueError, match="expected a dict"):
        magmas.System.from_dict([1, 2])
    with pytest.raises(TypeError):
        s.dynamics("not an array")


def test_numpy_values_in_dicts():
    d = paper_dict()
    d["load"]["EI"] = np.float64(60.0)
    d["load"]["modes"] = np.int64(2)
    d["load"]["damping_ratio"] = np.array([0.01, 0.02])
    s = magmas.System.from_dict(d)
    assert s.EI == 60.0
    np.testing.assert_array_equal(s.damping_ratio, [0.01, 0.02])
