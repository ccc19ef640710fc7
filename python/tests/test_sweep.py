"""magmas.sweep: the robustness sweep from Python against the CLI's records and against numpy's
statistics of those records, on the paper's system and on others (two robots, a third mode,
a stiff load, a 4-link arm)."""
import json

import numpy as np
import pytest

import magmas
from conftest import BATTERY, TWO_ROBOTS_YAML

TINY = magmas.shipped("sweeps/tiny.yaml")


def spec_file(tmp_path, system, cases=3, controllers="[lqr, mpc]", name="spec.yaml"):
    """A small spec: `system` a path or a dict (written inline: JSON is YAML)."""
    sys_text = json.dumps(system) if isinstance(system, dict) else system
    p = tmp_path / name
    p.write_text(f"system: {sys_text}\ncontrollers: {controllers}\ncases: {cases}\nseed: 4\n"
                 "options: {duration: 2}\nparameters:\n"
                 "  ei_scale: {distribution: uniform, min: 0.9, max: 1.1}\n"
                 "  pulse_time_shift: {distribution: uniform, min: -7.9, max: -7.0}\n")
    return str(p)


def test_records_are_the_clis_and_the_summary_is_numpys(tmp_path, cli):
    r = magmas.sweep(TINY, str(tmp_path / "py"))
    assert r["complete"] and r["run"]["ran"] == 12 and len(r["records"]) == 12
    cli("sweep", "--spec", TINY, "--out", tmp_path / "cli", "--no-figures")
    lines_py = sorted((tmp_path / "py" / "records.jsonl").read_text().splitlines())
    lines_cli = sorted((tmp_path / "cli" / "records.jsonl").read_text().splitlines())
    assert lines_py == lines_cli
    for g in r["groups"]:
        rms = np.array([x["rms_tip_deflection"] for x in r["records"]
                        if x["controller"] == g["controller"] and x["status"] == "success"])
        m = g["metrics"]["rms_tip_deflection"]
        assert m["median"]["value"] == pytest.approx(np.median(rms), rel=1e-12)
        assert m["p90"]["value"] == pytest.approx(np.quantile(rms, 0.9), rel=1e-12)
        assert m["worst"] == pytest.approx(rms.max(), rel=1e-15)
        lo, hi = m["median"]["ci95"]
        assert lo <= m["median"]["value"] <= hi


def test_resumes_and_refuses_another_spec(tmp_path):
    out = str(tmp_path / "out")
    magmas.sweep(TINY, out)
    again = magmas.sweep(TINY, out)
    assert again["run"]["ran"] == 0 and again["run"]["skipped"] == 12
    other = spec_file(tmp_path, magmas.shipped("configs/paper.yaml"))
    with pytest.raises(ValueError, match="another spec"):
        magmas.sweep(other, out)


def test_progress_lines_reach_python(tmp_path):
    lines = []
    magmas.sweep(TINY, str(tmp_path / "p"), progress=lines.append)
    assert lines and lines[-1].startswith("12/12 tasks")


@pytest.mark.parametrize("system, k", [
    (TWO_ROBOTS_YAML, 2),
    (BATTERY["two_robots"], 2),
    (BATTERY["three_modes"], 1),
    (BATTERY["stiff_load"], 1),
    (BATTERY["four_links"], 1),
])
def test_every_system_the_benchmark_accepts(tmp_path, system, k):
    r = magmas.sweep(spec_file(tmp_path, system), str(tmp_path / "out"))
    assert r["complete"]
    for rec in r["records"]:
        assert rec["status"] == "success", rec["message"]
        assert len(rec["bound_violation_time_per_robot"]) == k
        assert rec["rms_tip_deflection"] > 0
    # The plant changes from case to case, so do the metrics.
    assert len({rec["rms_tip_deflection"] for rec in r["records"]}) == len(r["records"])


def test_bad_specs_raise_value_error_naming_the_key(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("system: " + magmas.shipped("configs/paper.yaml") + "\ncontrollers: [lqr]\ncases: 2\n"
                   "parameters:\n  ei_scale: {distribution: uniform, min: 1.2, max: 1.1}\n")
    with pytest.raises(ValueError, match=r"bad.yaml:5: key `parameters.ei_scale.max`"):
        magmas.sweep(str(bad), str(tmp_path / "o"))
