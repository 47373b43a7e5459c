"""The README's Python API example runs as printed (documentation that cannot rot)."""
import contextlib
import io
import os
import re

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def test_readme_python_api_example_runs(monkeypatch):
    text = open(os.path.join(ROOT, "README.md"), encoding="utf-8").read()
    section = text.split("## Python API", 1)[1]
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    monkeypatch.chdir(ROOT)
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(code, "README.md", "exec"), {})
    lines = out.getvalue().splitlines()
    # the values the README's comments promise (seed df4bar entry; SPEC 6 types; 4 of 80 minors)
    assert lines[0] == "-L*x1 - 2*L*x2 - L*x3"
    assert lines[1].startswith("bifurcation 1")
    assert any(line.startswith("cusp 0") for line in lines)
    assert lines[-2] == "4 80"
    # the report layer prints what the CLI prints: JSON type and the text's first line (the model's name)
    assert lines[-1] == "bifurcation Planar 4-bar in its folded configuration: 4 joints, 1 loop(s), exact"


def test_readme_actuation_example_runs(monkeypatch):
    text = open(os.path.join(ROOT, "README.md"), encoding="utf-8").read()
    section = text.split("## Actuated robots", 1)[1]
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    monkeypatch.chdir(ROOT)
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(code, "README.md", "exec"), {})
    lines = out.getvalue().splitlines()
    assert lines[0] == "True 1 0" and lines[1] == "isolated 2"
    assert lines[2] == "{'local_dof': 0, 'type': 'isolated', 'rigidity_order': 2}"
