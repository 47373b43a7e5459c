"""The three speed targets of the layering issue, each a ratio measured in ONE run of this script.

1. CLI: wall time of ``pinlocal analyze models/double_watt.toml`` (a fresh interpreter,
   ``python -m pinlocal.cli``) divided by the wall time of ``python -c "import numpy, flint"``
   (target <= 3).  Best of ``--repeat`` runs each, interleaved.
2. In process: ``analyze(double_watt, order=8)`` divided by ``expand(double_watt, order=8)``
   (target <= 4).  Each in a fresh subprocess (caches cold), best of ``--repeat``.
3. Memory: peak resident memory growth (``ru_maxrss``) of the exact ``expand`` of a 64-joint
   random rational spatial loop at order 3, in a fresh subprocess (target <= 400 MB).

Also reported: whether an exact TOML analysis imports sympy (``python -X importtime``).
Writes the table into docs/benchmarks.md between the ``layers`` markers.

Usage::

    python benchmarks/bench_layers.py [--no-write] [--repeat 3]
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
ENV = dict(os.environ, PYTHONPATH=ROOT, OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1", MKL_NUM_THREADS="1")
MODEL = os.path.join(ROOT, "models", "double_watt.toml")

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


def _wall(cmd: list[str]) -> float:
    t = time.perf_counter()
    r = subprocess.run(cmd, env=ENV, capture_output=True, text=True, cwd=ROOT)
    dt = time.perf_counter() - t
    if r.returncode != 0:
        raise RuntimeError(f"{cmd}: {r.stderr[-500:]}")
    return dt


def _inproc(what: str, path: str, order: int) -> tuple[float, float]:
    r = subprocess.run([sys.executable, "-c", _INPROC, what, path, str(order)], env=ENV, capture_output=True,
                       text=True, cwd=ROOT)
    if r.returncode != 0:
        raise RuntimeError(r.stderr[-800:])
    dt, mb = r.stdout.split()
    return float(dt), float(mb)


def imports_sympy() -> bool:
    r = subprocess.run([sys.executable, "-X", "importtime", "-m", "pinlocal.cli", "analyze", MODEL], env=ENV,
                       capture_output=True, text=True, cwd=ROOT)
    return bool(re.search(r"\|\s+sympy$", r.stderr, re.M))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--no-write", action="store_true")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)
    rows = []
    # 1. CLI vs bare imports (interleaved, best of)
    base, cli = [], []
    for _ in range(args.repeat):
        base.append(_wall([sys.executable, "-c", "import numpy, flint"]))
        cli.append(_wall([sys.executable, "-m", "pinlocal.cli", "analyze", MODEL]))
    r1 = min(cli) / min(base)
    rows.append(("CLI `pinlocal analyze models/double_watt.toml` / `python -c \"import numpy, flint\"`",
                 f"{min(cli):.2f} s / {min(base):.2f} s", r1, 3.0))
    # 2. analyze vs expand at order 8
    ex = [_inproc("expand", MODEL, 8)[0] for _ in range(args.repeat)]
    an = [_inproc("analyze", MODEL, 8)[0] for _ in range(args.repeat)]
    r2 = min(an) / min(ex)
    rows.append(("`analyze(double_watt, order=8)` / `expand(double_watt, order=8)`",
                 f"{min(an):.3f} s / {min(ex):.3f} s", r2, 4.0))
    # 3. memory of the exact expansion of a 64-joint loop at order 3
    from model_generators import random_loop_toml
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "loop64.toml")
        with open(path, "w") as fh:
            fh.write(random_loop_toml(64, seed=1))
        dt, mb = _inproc("expand", path, 3)
    rows.append(("exact `expand` of a 64-joint spatial loop, order 3: peak memory growth",
                 f"{mb:.0f} MB ({dt:.1f} s)", mb, 400.0))
    sym = imports_sympy()
    stamp = datetime.date.today().isoformat()
    head = (f"Run: `python benchmarks/bench_layers.py` ({stamp}, {platform.machine()}, Python "
            f"{platform.python_version()}; shared 2-core machine, best of {args.repeat}, fresh processes).")
    table = ["| target | measured | ratio / value | goal | met |", "|---|---|---|---|---|"]
    for what, meas, val, goal in rows:
        table.append(f"| {what} | {meas} | {val:.2f} | <= {goal:g} | {'yes' if val <= goal else 'NO'} |")
    text = "\n".join(["<!-- BEGIN layers -->", "## layering issue: speed targets", "", head, "",
                      *table, "", f"An exact TOML analysis imports sympy: {'yes' if sym else 'no'} "
                      "(`python -X importtime -m pinlocal.cli analyze models/double_watt.toml`).",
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
