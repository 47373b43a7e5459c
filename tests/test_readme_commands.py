"""Every command of the README runs, as a new user would run it, in a fresh folder.

The README's ``sh`` blocks (and the ``$ pinlocal ...`` lines of its transcripts) are run one line at a
time in a temporary copy of ``README.md``, ``models/``, ``examples/`` and ``docs/`` — no ``../shared``
beside it, as in a fresh clone — with the package of this checkout on ``PYTHONPATH``; every
``python`` block runs there too.  Each must exit 0 without a traceback.  Only the installation
lines (``pip install``, which need the network) are left out; the serving ``pinlocal show`` (no
``--html`` / ``--png``) runs until it prints its URL and is then stopped, as a user stops it with Ctrl-C.
"""
from __future__ import annotations

import os
import re
import shlex
import shutil
import signal
import subprocess
import sys
import time

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
README = open(os.path.join(ROOT, "README.md"), encoding="utf-8").read()
ENV = dict(os.environ, PYTHONPATH=ROOT, PINLOCAL_PROGRESS="0", MPLBACKEND="Agg")


def _shell_lines() -> list[str]:
    lines = []
    for lang, body in re.findall(r"^```(\w*)\n(.*?)^```", README, flags=re.S | re.M):
        for raw in body.splitlines():
            line = raw.strip()
            if lang == "" and line.startswith("$ "):
                line = line[2:]                      # a transcript: the command after the prompt
            elif lang != "sh":
                continue
            line = line.split(" #", 1)[0].strip() if not line.startswith("#") else ""
            if line and "pip install" not in line:
                lines.append(line)
    return lines


def _python_blocks() -> list[str]:
    return re.findall(r"^```python\n(.*?)^```", README, flags=re.S | re.M)


@pytest.fixture(scope="module")
def fresh(tmp_path_factory):
    """A new user's folder: the repository's user-facing files, no ``../shared`` beside it."""
    base = tmp_path_factory.mktemp("clone")
    work = base / "pinlocal"
    work.mkdir()
    shutil.copy(os.path.join(ROOT, "README.md"), work / "README.md")
    for folder in ("models", "examples", "docs"):
        shutil.copytree(os.path.join(ROOT, folder), work / folder,
                        ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
    assert not (base / "shared").exists()
    return str(work)


def _argv(line: str) -> list[str]:
    argv = shlex.split(line)
    if argv[0] == "pinlocal":
        return [sys.executable, "-m", "pinlocal.cli"] + argv[1:]
    if argv[0] in ("python", "python3"):
        return [sys.executable] + argv[1:]
    return argv


def _serve_until_url(argv: list[str], cwd: str) -> None:
    p = subprocess.Popen(argv, cwd=cwd, env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         start_new_session=True)
    try:
        deadline = time.monotonic() + 300
        line = ""
        while time.monotonic() < deadline:
            line = p.stdout.readline()
            if "http" in line or not line:
                break
        assert "http" in line, (argv, line, p.poll())
    finally:
        os.killpg(p.pid, signal.SIGINT)           # what Ctrl-C does
        try:
            p.wait(timeout=30)
        except subprocess.TimeoutExpired:         # pragma: no cover - never leave a server behind
            os.killpg(p.pid, signal.SIGKILL)
            p.wait()


def test_readme_has_commands():
    lines = _shell_lines()
    assert sum(line.startswith("pinlocal ") for line in lines) >= 8
    assert any(line.startswith("python examples/") for line in lines)
    assert "python examples/corpus_report.py" in lines
    assert not any("../shared" in line for line in lines), "README commands must run without ../shared"


@pytest.mark.slow
def test_every_readme_shell_command_runs_in_a_fresh_folder(fresh):
    for line in _shell_lines():
        argv = _argv(line)
        serving = argv[2:4] == ["pinlocal.cli", "show"] and not {"--html", "--png"} & set(argv)
        if serving:
            _serve_until_url(argv, fresh)
            continue
        r = subprocess.run(argv, cwd=fresh, env=ENV, capture_output=True, text=True, timeout=900)
        assert r.returncode == 0, (line, r.stderr[-2000:])
        assert "Traceback" not in r.stderr, (line, r.stderr[-2000:])
    # what the README says the commands write is there, inside the git-ignored output folder
    for written in ("out/cusp.html", "out/cusp.png", "out/fold.png"):
        assert os.path.isfile(os.path.join(fresh, written)), written
    ignored = open(os.path.join(ROOT, ".gitignore"), encoding="utf-8").read().split()
    assert "out/" in ignored


@pytest.mark.slow
@pytest.mark.parametrize("index", range(len(_python_blocks())))
def test_every_readme_python_block_runs_in_a_fresh_folder(fresh, index):
    code = _python_blocks()[index]
    r = subprocess.run([sys.executable, "-c", code], cwd=fresh, env=ENV, capture_output=True, text=True,
                       timeout=900)
    assert r.returncode == 0, (code, r.stderr[-2000:])
