"""An exact TOML analysis does not import the heavy packages (structural, not timed).

The CLI's start-up time is dominated by imports: an exact (rational) TOML model is parsed into
``Fraction`` numbers and analysed with python-flint, so ``pinlocal analyze`` must not import
sympy, scipy, pinocchio, meshcat, matplotlib, dask or yourdfpy.  A model with a symbolic
parameter does need sympy (the positive control: the check can fail).
"""
from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
HEAVY = ("sympy", "scipy", "pinocchio", "meshcat", "matplotlib", "dask", "yourdfpy")

_PROBE = r"""
import json, runpy, sys
sys.argv = ["pinlocal"] + sys.argv[1:]
code = 0
try:
    runpy.run_module("pinlocal.cli", run_name="__main__")
except SystemExit as exc:
    code = exc.code or 0
heavy = %r
print("\nPROBE " + json.dumps({"code": code, "loaded": sorted(m for m in heavy if m in sys.modules)}))
""" % (HEAVY,)


def _probe(*args: str) -> dict:
    env = dict(os.environ, PYTHONPATH=ROOT)
    r = subprocess.run([sys.executable, "-c", _PROBE, *args], capture_output=True, text=True, cwd=ROOT, env=env,
                       timeout=300)
    line = [ln for ln in r.stdout.splitlines() if ln.startswith("PROBE ")]
    assert line, r.stdout[-500:] + r.stderr[-500:]
    return json.loads(line[-1][len("PROBE "):])


@pytest.mark.parametrize("args", [("analyze", "models/double_watt.toml"),
                                  ("analyze", "models/double_watt.toml", "--json"),
                                  ("analyze", "models/random_spatial_mixed.toml", "--order", "4")])
def test_exact_toml_analysis_imports_no_heavy_package(args):
    out = _probe(*args)
    assert out["code"] == 0
    assert out["loaded"] == []


def test_a_symbolic_parameter_does_import_sympy():
    out = _probe("analyze", "models/four_bar.toml")       # screws in the parameter L
    assert out["code"] == 0
    assert "sympy" in out["loaded"]
