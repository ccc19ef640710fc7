"""magmas.attach (python/src/bind_design.cpp) against the C++ library's numbers (`magmas attach
--json`) on the paper's system and on the battery's two-robot system, with the search's
options; the attached magmas.System; statuses; bad input."""
import numpy as np
import pytest

import magmas

from conftest import BATTERY, PAPER_YAML

SAME = ["measure", "global_measure", "worst_mode", "rank", "state_dimension", "controllable", "evaluations",
        "global_evaluations", "local_evaluations", "failed_evaluations", "algorithm", "status", "message",
        "measure_kind", "x_min", "min_spacing", "fix_tip"]


@pytest.fixture(scope="module")
def two_robots(tmp_path_factory):
    """The battery's two-robot system (0.8 kg robots at 1.45 and 2.48 m) and its YAML file for the CLI."""
    s = magmas.System.from_dict(BATTERY["two_robots"])
    path = tmp_path_factory.mktemp("attach") / "two_robots.yaml"
    path.write_text(s.yaml())
    return s, str(path)


def assert_same_as_cli(r, c):
    for k in SAME:
        if isinstance(c[k], float):
            assert getattr(r, k) == pytest.approx(c[k], rel=1e-12), k
        else:
            assert getattr(r, k) == c[k], k
    np.testing.assert_allclose(r.positions, c["positions"], rtol=1e-12)
    np.testing.assert_allclose(r.masses, c["masses"], rtol=1e-15)
    np.testing.assert_allclose(r.mode_gains, c["mode_gains"], rtol=1e-12)
    np.testing.assert_allclose(r.frequencies_hz, c["frequencies_hz"], rtol=1e-12)
    assert r.modes == c["load"]["modes"]
    for name in ["design", "control", "physical"]:
        assert r.conditions[name]["satisfied"] == c["conditions"][name]["satisfied"], name
        assert r.conditions[name]["value"] == pytest.approx(c["conditions"][name]["value"], rel=1e-12), name


def assert_attached(r, s):
    """The attached System: the input system with the k robots at the optimum."""
    a = r.system
    assert isinstance(a, magmas.System)
    assert a.k == len(r.positions) and a.n == s.n and a.m == s.m
    np.testing.assert_array_equal(a.robot_positions, r.positions)
    np.testing.assert_array_equal(a.robot_masses, r.masses)
    np.testing.assert_array_equal(a.link_lengths, s.link_lengths)
    assert a.EI == s.EI and a.rhoA == s.rhoA and a.load_length == s.load_length
    ga, gs = a.gains, s.gains
    assert ga.keys() == gs.keys()
    for key in gs:
        np.testing.assert_array_equal(ga[key], gs[key], err_msg=key)
    if r.modes == s.m:
        # Its modal model has the design's frequencies (the same ModalBeam, robots at positions).
        np.testing.assert_allclose(a.frequencies_hz, r.frequencies_hz, rtol=1e-10)


@pytest.mark.parametrize("k", [1, 2])
def test_paper_matches_cli(cli, k):
    c = cli("attach", "--config", PAPER_YAML, "--robots", k)
    s = magmas.System.from_yaml(PAPER_YAML)
    r = magmas.attach(s, k)
    assert_same_as_cli(r, c)
    assert r.success and r.status == "success" and r.controllable
    assert_attached(r, s)
    # One 1 kg robot (README): the optimum is 1.124 m from the clamp, not the tip.
    if k == 1:
        assert r.positions[0] == pytest.approx(1.124, abs=1e-3)
        np.testing.assert_array_equal(r.system.thrust_max, s.thrust_max)  # the config's robot's limits


# Options of the search, each as the CLI's flags and the binding's keywords.
CASES = [
    ("default", [], {}),
    ("fix_tip", ["--fix-tip"], {"fix_tip": True}),
    ("masses_spacing", ["--masses", "0.5,1.5", "--min-spacing", 0.5, "--x-min", 0.4],
     {"masses": [0.5, 1.5], "min_spacing": 0.5, "x_min": 0.4}),
    ("crs2", ["--global", "CRS2", "--evaluations", 300], {"global_algorithm": "CRS2", "evaluations": 300}),
    ("gramian_bobyqa", ["--measure", "gramian", "--horizon", 4.0, "--local", "BOBYQA"],
     {"measure": "gramian", "horizon": 4.0, "local_algorithm": "BOBYQA"}),
    ("modes3", ["--modes", 3], {"modes": 3}),
]


@pytest.mark.parametrize("name, flags, kwargs", CASES, ids=[c[0] for c in CASES])
def test_two_robot_system_matches_cli(cli, two_robots, name, flags, kwargs):
    s, path = two_robots
    c = cli("attach", "--config", path, "--robots", 2, *flags)
    r = magmas.attach(s, 2, **kwargs)
    assert_same_as_cli(r, c)
    assert r.success
    assert_attached(r, s)
    if "fix_tip" in kwargs:
        assert r.positions[-1] == s.load_length
    if "masses" in kwargs:
        assert np.diff(r.positions)[0] >= 0.5 - 1e-9 and r.positions[0] >= 0.4 - 1e-12
        # New robots: the system file's default thrust limits (0 .. 3 m g), as the CLI's system.yaml.
        np.testing.assert_allclose(r.system.thrust_max, 3 * 9.81 * np.array([0.5, 1.5]), rtol=1e-12)
    else:
        np.testing.assert_array_equal(r.system.thrust_max, s.thrust_max)


def test_attached_system_is_the_clis_system_yaml(cli, two_robots, tmp_path):
    s, path = two_robots
    cli("attach", "--config", path, "--robots", 3, "--masses", 0.7, "--out", tmp_path, "--no-figures")
    r = magmas.attach(s, 3, masses=0.7)
    from_cli = magmas.System.from_yaml(str(tmp_path / "system.yaml"))
    assert r.system.yaml() == from_cli.yaml()
    np.testing.assert_allclose(r.system.frequencies_hz, from_cli.frequencies_hz, rtol=1e-14)


def test_evaluation_limit_is_a_status(two_robots):
    s, _ = two_robots
    r = magmas.attach(s, 2, local_evaluations=3)
    assert r.status == "evaluation_limit" and r.success and "MAXEVAL" in r.message
    assert r.local_evaluations <= 3 and r.system is not None
    full = magmas.attach(s, 2)
    assert r.measure <= full.measure + 1e-12


def test_seeded_search_is_reproducible(two_robots):
    s, _ = two_robots
    a = magmas.attach(s, 2, global_algorithm="CRS2", local_algorithm="NONE", evaluations=100, seed=5)
    b = magmas.attach(s, 2, global_algorithm="CRS2", local_algorithm="NONE", evaluations=100, seed=5)
    np.testing.assert_array_equal(a.positions, b.positions)


@pytest.mark.parametrize("kwargs, match", [
    ({"k": 0}, r"^k: 0"),
    ({"k": 13}, r"^k: 13"),
    ({"k": 2, "masses": [1.0, 1.0, 1.0]}, r"^masses: 3 values"),
    ({"k": 2, "masses": [1.0, -1.0]}, r"^masses\[1\]"),
    ({"k": 8, "min_spacing": 0.5}, r"do not fit"),
    ({"k": 2, "min_spacing": -0.1}, r"^min_spacing"),
    ({"k": 2, "x_min": 0.0}, r"x_min"),
    ({"k": 2, "x_min": 3.0}, r"x_min"),
    ({"k": 2, "modes": 0}, r"^modes"),
    ({"k": 2, "measure": "energy"}, r"^measure"),
    ({"k": 2, "horizon": -1.0}, r"^horizon"),
    ({"k": 2, "evaluations": -1}, r"^evaluations"),
    ({"k": 2, "global_algorithm": "SIMPLEX"}, r"global_algorithm.*SIMPLEX"),
    ({"k": 2, "local_algorithm": "NELDERMEAD"}, r"local_algorithm.*NELDERMEAD"),
])
def test_bad_input_raises_value_error(two_robots, kwargs, match):
    s, _ = two_robots
    with pytest.raises(ValueError, match=match):
        magmas.attach(s, **kwargs)
