"""Fixtures of the pytest suite (python/tests): the repository, the `magmas` CLI of the same
build (the C++ library's numbers the bindings are checked against), and systems beyond the
paper's. Run by CTest (python/CMakeLists.txt sets PYTHONPATH and MAGMAS_BUILD_DIR), or by hand:
    PYTHONPATH=build/python MAGMAS_BUILD_DIR=build /usr/bin/python3 -m pytest python/tests
"""
import copy
import json
import os
import pathlib
import subprocess

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]
CONFIGS = REPO / "experiments" / "configs"
PAPER_YAML = str(CONFIGS / "paper.yaml")
TWO_ROBOTS_YAML = str(CONFIGS / "two_robots.yaml")


def _build_dir():
    d = os.environ.get("MAGMAS_BUILD_DIR")
    return pathlib.Path(d) if d else REPO / "build"


@pytest.fixture(scope="session")
def repo():
    return REPO


@pytest.fixture(scope="session")
def cli():
    """cli("dynamics", "--config", path, ...) -> the parsed JSON of `magmas <verb> ... --json`."""
    exe = _build_dir() / "experiments" / "magmas"
    if not exe.exists():
        pytest.skip(f"the magmas CLI is not built ({exe})")

    def run(*args, check=True):
        p = subprocess.run([str(exe), *map(str, args), "--json"], capture_output=True, text=True)
        if check and p.returncode != 0:
            raise AssertionError(f"magmas {' '.join(map(str, args))} exited {p.returncode}: {p.stderr}")
        return json.loads(p.stdout) if p.stdout.strip() else None

    return run


def paper_dict():
    """The paper's system (experiments/configs/paper.yaml) as a dict (for variations)."""
    return {
        "gravity": 9.81,
        "arm": {"links": [{"mass": 4.0, "length": 0.4}] * 3},
        "load": {"length": 2.5, "EI": 51.3, "rhoA": 0.205, "clamp_angle": 0.0, "modes": 2,
                 "damping_ratio": [0.0, 0.0]},
        "aerial_robots": [{"mass": 1.0, "position": 2.5}],
    }


def variant(**changes):
    """paper_dict() with nested changes: variant(load={"modes": 3}, links=[...])."""
    d = copy.deepcopy(paper_dict())
    for key, value in changes.items():
        if isinstance(value, dict) and isinstance(d.get(key), dict):
            d[key].update(value)
        else:
            d[key] = value
    if d["load"]["modes"] != len(d["load"]["damping_ratio"]):
        d["load"]["damping_ratio"] = [0.005] * d["load"]["modes"]
    return d


# Systems beyond the paper's: a 4-link arm, a third mode, two robots, a stiff load.
BATTERY = {
    "four_links": variant(arm={"links": [{"mass": 3.0, "length": 0.3}] * 4}),
    "three_modes": variant(load={"modes": 3}),
    "two_robots": variant(aerial_robots=[{"mass": 0.8, "position": 1.45}, {"mass": 0.8, "position": 2.48}]),
    "stiff_load": variant(load={"EI": 2000.0}),
}


def system_and_file(name, tmp_path):
    """(System, YAML path) of "paper" (the shipped file) or a BATTERY system (written to tmp_path),
    so that the CLI reads the very system the bindings have."""
    import magmas
    if name == "paper":
        return magmas.System.from_yaml(PAPER_YAML), PAPER_YAML
    s = magmas.System.from_dict(BATTERY[name])
    path = tmp_path / f"{name}.yaml"
    path.write_text(s.yaml())
    return s, str(path)


@pytest.fixture(scope="session")
def magmas_module():
    import magmas
    return magmas
