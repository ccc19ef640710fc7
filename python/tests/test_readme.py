"""The README's Python example runs as printed (with the shipped records in place of record_1,
record_2), so that the documentation cannot drift from the API."""
import re

from conftest import REPO


def test_readme_python_example_runs(monkeypatch):
    text = (REPO / "README.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, re.S)
    assert blocks, "README.md has no ```python block"
    code = blocks[0].replace("[record_1, record_2]",
                             '["experiments/data/tap_tip0.5kg.csv", "experiments/data/tap_tip1kg.csv"]')
    monkeypatch.chdir(REPO)
    scope = {}
    exec(compile(code, "README.md", "exec"), scope)
    assert scope["r"].success and scope["plan"].success
    assert scope["fit"]["status"] in ("ok", "warning") and abs(scope["fit"]["EI"] - 51.3) < 2.0
    assert scope["best"].system.k == 2
