"""The three speed targets of the layering issue, each a ratio measured in ONE run of this script.

1. CLI: wall time of ``pinlocal analyze models/double_watt.toml`` (a fresh interpreter,
   ``python -m pinlocal.cli``) divided by the wall time of ``python -c "import numpy, flint"``
   (target <= 3).  Best of ``--repeat`` runs each, interleaved.
2. In process: ``analyze(double_watt, order=8)`` divided by ``expand(double_watt, order=8)``
   (target <= 4).  Each in a fresh subprocess (caches cold), best of ``--repeat``.
3. Memory: peak resident memory growth (``ru_maxrss``) of the exact ``expand`` of a 64-joint
   random rational spatial loop at order 3, in a fresh subprocess (target <= 400 MB).

Also reported: whether an exact TOML analysis imports sympy (``python -X importtime``).
With ``--baseline REF`` every measurement is also made, interleaved in the same run, on the
tree of the git commit ``REF`` (``git archive`` into a temporary directory), so both sides of the
comparison see the same machine load.  Writes the table into docs/benchmarks.md between the
``layers`` markers.

Usage::

    python benchmarks/bench_layers.py [--no-write] [--repeat 3] [--baseline REF]
"""
from __future__ import annotations

import argparse
import datetime
import os
import platform
import re
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "benchmarks"))
_THREADS = dict(OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1", MKL_NUM_THREADS="1")
MODEL = os.path.join(ROOT, "models", "double_watt.toml")


def _env(root: str) -> dict:
    return dict(os.environ, PYTHONPATH=root, **_THREADS)

_INPROC = r"""
import sys, time, resource
import pinlocal
from pinlocal.expansion import expand
from pinlocal.analysis import analyze
what, path, order = sys.argv[1], sys.argv[2], int(sys.argv[3])
m = pinlocal.load(path)
rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
t = time.perf_counter()
if what == "expand":
    expand(m, order)
else:
    analyze(m, order=order)
dt = time.perf_counter() - t
rss1 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
print(dt, (rss1 - rss0) / 1024.0)
"""


def _wall(cmd: list[str], root: str) -> float:
    t = time.perf_counter()
    r = subprocess.run(cmd, env=_env(root), capture_output=True, text=True, cwd=root)
    dt = time.perf_counter() - t
    if r.returncode != 0:
        raise RuntimeError(f"{cmd}: {r.stderr[-500:]}")
    return dt


def _inproc(what: str, path: str, order: int, root: str) -> tuple[float, float]:
    r = subprocess.run([sys.executable, "-c", _INPROC, what, path, str(order)], env=_env(root), capture_output=True,
                       text=True, cwd=root)
    if r.returncode != 0:
        raise RuntimeError(r.stderr[-800:])
    dt, mb = r.stdout.split()
    return float(dt), float(mb)


def imports_sympy(root: str) -> bool:
    r = subprocess.run([sys.executable, "-X", "importtime", "-m", "pinlocal.cli", "analyze",
                        os.path.join(root, "models", "double_watt.toml")], env=_env(root),
                       capture_output=True, text=True, cwd=root)
    return bool(re.search(r"\|\s+sympy$", r.stderr, re.M))


def measure(roots: list[tuple[str, str]], repeat: int, loop64: str) -> dict:
    """The three ratios/values for every tree ``(name, root)``, best of ``repeat``, the trees interleaved."""
    samples = {name: {"base": [], "cli": [], "ex": [], "an": []} for name, _ in roots}
    for _ in range(repeat):
        for name, root in roots:
            model = os.path.join(root, "models", "double_watt.toml")
            s = samples[name]
            s["base"].append(_wall([sys.executable, "-c", "import numpy, flint"], root))
            s["cli"].append(_wall([sys.executable, "-m", "pinlocal.cli", "analyze", model], root))
            s["ex"].append(_inproc("expand", model, 8, root)[0])
            s["an"].append(_inproc("analyze", model, 8, root)[0])
    out = {}
    for name, root in roots:
        s = samples[name]
        dt, mb = _inproc("expand", loop64, 3, root)
        out[name] = {"cli": (min(s["cli"]), min(s["base"])), "analyze": (min(s["an"]), min(s["ex"])),
                     "memory": (mb, dt), "sympy": imports_sympy(root)}
    return out


def _baseline_tree(ref: str, tmp: str) -> str:
    """The tree of commit ``ref`` unpacked under ``tmp`` (``git archive``)."""
    out = os.path.join(tmp, "baseline")
    os.makedirs(out)
    arch = subprocess.run(["git", "-C", ROOT, "archive", ref], capture_output=True, check=True).stdout
    subprocess.run(["tar", "-x", "-C", out], input=arch, check=True)
    return out


def _cells(m: dict) -> list[tuple[str, float]]:
    (c, b), (a, e), (mb, dt) = m["cli"], m["analyze"], m["memory"]
    return [(f"{c:.2f} s / {b:.2f} s", c / b), (f"{a:.3f} s / {e:.3f} s", a / e), (f"{mb:.0f} MB ({dt:.1f} s)", mb)]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--no-write", action="store_true")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--baseline", metavar="REF", help="git commit to measure alongside, in the same run")
    args = ap.parse_args(argv)
    from model_generators import random_loop_toml
    what = ["CLI `pinlocal analyze models/double_watt.toml` / `python -c \"import numpy, flint\"`",
            "`analyze(double_watt, order=8)` / `expand(double_watt, order=8)`",
            "exact `expand` of a 64-joint spatial loop, order 3: peak memory growth"]
    goals = [3.0, 4.0, 400.0]
    with tempfile.TemporaryDirectory() as tmp:
        loop64 = os.path.join(tmp, "loop64.toml")
        with open(loop64, "w") as fh:
            fh.write(random_loop_toml(64, seed=1))
        roots = [("now", ROOT)]
        if args.baseline:
            roots.insert(0, (args.baseline, _baseline_tree(args.baseline, tmp)))
        results = measure(roots, args.repeat, loop64)
    stamp = datetime.date.today().isoformat()
    head = (f"Run: `python benchmarks/bench_layers.py{' --baseline ' + args.baseline if args.baseline else ''}` "
            f"({stamp}, {platform.machine()}, Python {platform.python_version()}; shared 2-core machine, "
            f"best of {args.repeat}, fresh processes; the trees measured interleaved in this run).")
    cols = [name for name, _ in roots]
    table = ["| target | " + " | ".join(f"{c}: measured | {c}: ratio / value" for c in cols) + " | goal | met |",
             "|---|" + "---|---|" * len(cols) + "---|---|"]
    cells = {c: _cells(results[c]) for c in cols}
    for i, (w, goal) in enumerate(zip(what, goals)):
        row = [w]
        for c in cols:
            meas, val = cells[c][i]
            row += [meas, f"{val:.2f}"]
        met = cells["now"][i][1] <= goal
        table.append("| " + " | ".join(row) + f" | <= {goal:g} | {'yes' if met else 'NO'} |")
    sym = ", ".join(f"{c}: {'yes' if results[c]['sympy'] else 'no'}" for c in cols)
    text = "\n".join(["<!-- BEGIN layers -->", "## layering issue: speed targets", "", head, "",
                      *table, "", f"An exact TOML analysis imports sympy ({sym}; "
                      "`python -X importtime -m pinlocal.cli analyze models/double_watt.toml`).",
                      "<!-- END layers -->"])
    print(text)
    if not args.no_write:
        p = os.path.join(ROOT, "docs", "benchmarks.md")
        doc = open(p, encoding="utf-8").read()
        if "<!-- BEGIN layers -->" in doc:
            doc = re.sub(r"<!-- BEGIN layers -->.*?<!-- END layers -->", lambda _: text, doc, flags=re.S)
        else:
            doc = doc.rstrip() + "\n\n" + text + "\n"
        open(p, "w", encoding="utf-8").write(doc)
    return 0


if __name__ == "__main__":
    sys.exit(main())
