"""The examples and the binding benchmark run as scripts (small sizes), and `cmake --install`
installs an importable package."""
import json
import os
import pathlib
import subprocess
import sys

import pytest

from conftest import PAPER_YAML, REPO, TWO_ROBOTS_YAML


def run(*args, **kw):
    env = dict(os.environ, MPLBACKEND="Agg")
    p = subprocess.run([sys.executable, *map(str, args)], capture_output=True, text=True, env=env, **kw)
    assert p.returncode == 0, p.stdout + p.stderr
    return p.stdout


@pytest.mark.parametrize("config", [PAPER_YAML, TWO_ROBOTS_YAML], ids=["paper", "two_robots"])
def test_paper_study_example(tmp_path, config):
    out = run(REPO / "python/examples/paper_study.py", "--config", config, "--duration", 9.0, "--out", tmp_path)
    assert out.count("success") == 6
    for name in ("fig6_tip_deflection.png", "thrust.png"):
        assert (tmp_path / name).stat().st_size > 10000


def test_plan_example(tmp_path):
    out = run(REPO / "python/examples/plan.py", "--out", tmp_path, "--intervals", 20)
    assert (tmp_path / "plan.png").stat().st_size > 10000, out


def test_binding_benchmark_smoke():
    j = json.loads(run(REPO / "python/benchmarks/bench_bindings.py", "--quick", "--json"))
    assert j["dynamics"]["python_us"] > 0 and j["dynamics"]["cpp_us"] > 0
    assert set(j["simulate"]["runs"]) == {"free_response", "proposed_controller", "python_callable_controller"}


def test_cmake_install_gives_an_importable_package(tmp_path):
    build = pathlib.Path(os.environ.get("MAGMAS_BUILD_DIR", REPO / "build"))
    subprocess.run(["cmake", "--install", str(build), "--prefix", str(tmp_path)], check=True, capture_output=True)
    extensions = list(tmp_path.rglob("_magmas*.so"))
    assert len(extensions) == 1, extensions
    site = extensions[0].parent.parent
    env = dict(os.environ, PYTHONPATH=str(site))
    code = ("import magmas; print(magmas.__file__); "
            f"print(list(magmas.System.from_yaml({PAPER_YAML!r}).frequencies_hz))")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    where, freqs = p.stdout.splitlines()
    assert where.startswith(str(tmp_path))
    assert abs(eval(freqs)[0] - 0.47172784) < 1e-7
