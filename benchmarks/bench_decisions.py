"""Benchmark: ``pinlocal analyze`` on big regular loops and on singular germs with d >= 3.

Cases (models generated here, deterministic):

* regular random spatial loops of 32, 50 and 200 revolute joints (rank J(q0) = d_max = 6): the
  constant-rank answer (CLI, wall and CPU time of the whole process) against the baseline of
  the same run: the series path the first release took at rank = d_max (Lyapunov-Schmidt
  reduction and germ at order 3, the lowest order of its d >= 3 schedule), in-process;
* k flat parallelograms (k = 2, 4, 8; loops sharing no joints): the loop-group product (CLI)
  against the baseline of the same run: the coupled 2k-variable reduction and germ at order 4;
* coupled d = 3 germs (a flat parallelogram and a 5R loop through one joint; two flat
  parallelograms sharing a joint), collinear 5R loops (Morse), and, when ``../shared/corpus`` is
  present, the delta robot with a flattened parallelogram (d = 6).

Every process gets ``--timeout`` seconds (default 120); a case that does not finish is reported
as ``> timeout``.  Results: ``docs/benchmarks.md`` (section "analyze: decisions") and
``benchmarks/results_decisions.json``.

    python benchmarks/bench_decisions.py [--timeout 120] [--write]
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "benchmarks"))

from model_generators import random_loop_toml  # noqa: E402

TIME_WRAPPER = r"""
import resource, sys, time, runpy
t = time.perf_counter()
sys.argv = sys.argv[1:]
code = 0
try:
    if sys.argv[0] == '-c':
        exec(compile(sys.argv[1], 'bench', 'exec'), {'__name__': '__main__'})
    else:
        from pinlocal.cli import main
        code = main(sys.argv)
finally:
    r = resource.getrusage(resource.RUSAGE_SELF)
    sys.stderr.write('BENCH %r %r %r\n' % (time.perf_counter() - t, r.ru_utime + r.ru_stime, r.ru_maxrss))
sys.exit(code)
"""


def _run(args: list[str], timeout: float) -> dict:
    """One process: wall time (incl. interpreter start), CPU time, peak RSS; ``None`` times on timeout."""
    env = dict(os.environ, PYTHONPATH=ROOT + os.pathsep + os.environ.get("PYTHONPATH", ""))
    t0 = time.perf_counter()
    try:
        p = subprocess.run([sys.executable, "-c", TIME_WRAPPER, *args], capture_output=True, text=True,
                           timeout=timeout, env=env)
    except subprocess.TimeoutExpired:
        return {"wall": None, "cpu": None, "rss_mb": None, "ok": False, "out": ""}
    wall = time.perf_counter() - t0
    line = [s for s in p.stderr.splitlines() if s.startswith("BENCH ")]
    _, inner, cpu, rss = line[-1].split() if line else (None, "nan", "nan", "0")
    return {"wall": wall, "cpu": float(cpu), "rss_mb": float(rss) / 1024, "ok": p.returncode == 0,
            "out": p.stdout.strip().splitlines()[-1] if p.stdout.strip() else p.stderr.strip()[-200:]}


def _summary(stdout: str) -> str:
    try:
        d = json.loads(stdout)
    except ValueError:
        return stdout[:80]
    return (f"{d['type']}, local DOF {d['local_dof']}, rank {d['rank']}/{d['max_rank']}, "
            f"{len(d['components'])} piece(s), certified {d['certified']}")


BASELINE_SERIES = """
import pinlocal
from pinlocal.analysis import _series_germ
from pinlocal.local import reduce
from pinlocal.tolerances import Tolerances
from pinlocal.units import dimensionless
m, _ = dimensionless(pinlocal.load({path!r}))
t = Tolerances()
first = reduce(m, 1, tol=t)
red, g, _ = _series_germ(m, None, {order}, t, first, [])
print(g.type, g.local_dimension)
"""

BASELINE_GERM = """
import pinlocal
from pinlocal.local import germ, reduce
from pinlocal.units import dimensionless
m, _ = dimensionless(pinlocal.load({path!r}))
red = reduce(m, {order})
g = germ(red.g, red.d, {order}, red.exact)
print(g.type, g.local_dimension)
"""


def _joint(nm: str, x, y) -> str:
    return f'[[joint]]\nname = "{nm}"\naxis = [0, 0, 1]\npoint = [{x}, {y}, 0]\n\n'


def _planar(name: str, joints, loops) -> str:
    text = f'name = "{name}"\n\n' + "".join(_joint(*j) for j in joints)
    for i, lp in enumerate(loops):
        text += f'[[loop]]\nname = "L{i + 1}"\njoints = [' + ", ".join(f'"{j}"' for j in lp) + "]\n\n"
    return text


def parallelograms_toml(k: int, a: int = 2, b: int = 3) -> str:
    joints, loops = [], []
    for i in range(k):
        joints += [(f"A{i}", 0, 2 * i), (f"B{i}", a, 2 * i), (f"C{i}", a - b, 2 * i), (f"D{i}", -b, 2 * i)]
        loops.append([f"A{i}", f"B{i}", f"C{i}", f"D{i}"])
    return _planar(f"{k} flat parallelograms", joints, loops)


def cases(tmp: str) -> list[dict]:
    out = []

    def write(name: str, text: str) -> str:
        path = os.path.join(tmp, name + ".toml")
        with open(path, "w") as fh:
            fh.write(text)
        return path
    for n in (32, 50, 200):
        p = write(f"loop{n}", random_loop_toml(n, n))
        row = {"case": f"regular {n}-joint spatial loop", "cli": [p]}
        if n == 32:      # the larger loops are slower still on the series path
            row.update({"baseline": ["-c", BASELINE_SERIES.format(path=p, order=3)],
                        "baseline_what": "series path, order 3"})
        out.append(row)
    for k in (2, 4, 8):
        p = write(f"pars{k}", parallelograms_toml(k))
        out.append({"case": f"{k} flat parallelograms (d = {2 * k})", "cli": [p],
                    "baseline": ["-c", BASELINE_GERM.format(path=p, order=4)],
                    "baseline_what": f"coupled {2 * k}-variable reduction + germ, order 4"})
    p = write("par5r", _planar("parallelogram + 5R", [("A", 0, 0), ("B", 2, 0), ("C", -1, 0), ("D", -3, 0),
                                                        ("E", 1, 2), ("F", 3, 3), ("G", 5, 1), ("H", 4, -2)],
                               [["A", "B", "C", "D"], ["A", "E", "F", "G", "H"]]))
    out.append({"case": "flat parallelogram + 5R sharing a joint (d = 3)", "cli": [p]})
    p = write("twopars", _planar("two parallelograms", [("A", 0, 0), ("B", 2, 0), ("C", -1, 0), ("D", -3, 0),
                                                          ("E", 0, 1), ("F", 0, -1), ("G", 0, -2)],
                                 [["A", "B", "C", "D"], ["A", "E", "F", "G"]]))
    out.append({"case": "two flat parallelograms sharing a joint (d = 3)", "cli": [p]})
    for xs, what in (([0, 1, 3, 4, 7], "stretched"), ([0, 2, 1, 4, 3], "folded")):
        p = write(f"five_{what}", _planar(f"collinear 5R {what}", [(f"J{i}", x, 0) for i, x in enumerate(xs)],
                                          [[f"J{i}" for i in range(5)]]))
        out.append({"case": f"collinear 5R, {what} (d = 3)", "cli": [p]})
    delta = next((p for p in (os.path.join(os.path.dirname(r), "shared", "corpus", "example-parallel-robots",
                                           "robot_delta", "robot.urdf") for r in (ROOT, os.path.dirname(ROOT)))
                  if os.path.exists(p)), "")
    if delta:
        out.append({"case": "delta robot, flattened parallelogram (d = 6)", "delta": delta})
    return out


DELTA_RUN = """
import json, sys
sys.path.insert(0, {tests!r})
from test_germs_any_dimension import _delta_flattened
from pinlocal.analysis import analyze
from pinlocal.report import analysis_json
m, q = _delta_flattened()
print(json.dumps(analysis_json(analyze(m, q=q))))
"""


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--timeout", type=float, default=120.0)
    ap.add_argument("--write", action="store_true", help="write docs/benchmarks.md section and JSON")
    ap.add_argument("--from-json", action="store_true", help="rewrite the markdown from the saved JSON")
    args = ap.parse_args(argv)
    if args.from_json:
        with open(os.path.join(ROOT, "benchmarks", "results_decisions.json")) as fh:
            saved = json.load(fh)
        _write_markdown(saved["rows"], saved["timeout"])
        return 0
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for c in cases(tmp):
            if "delta" in c:
                r = _run(["-c", DELTA_RUN.format(tests=os.path.join(ROOT, "tests"))], args.timeout)
            else:
                r = _run(["analyze", *c["cli"], "--json"], args.timeout)
            row = {"case": c["case"], "wall": r["wall"], "cpu": r["cpu"], "rss_mb": r["rss_mb"],
                   "answer": _summary(r["out"]) if r["ok"] else ("timeout" if r["wall"] is None else r["out"])}
            if "baseline" in c:
                b = _run(c["baseline"], args.timeout)
                row.update({"baseline": c["baseline_what"], "baseline_cpu": b["cpu"], "baseline_wall": b["wall"],
                            "baseline_answer": b["out"] if b["ok"] else ("timeout" if b["wall"] is None else "error")})
            rows.append(row)
            print(json.dumps(row), flush=True)
    if args.write:
        with open(os.path.join(ROOT, "benchmarks", "results_decisions.json"), "w") as fh:
            json.dump({"timeout": args.timeout, "rows": rows}, fh, indent=1)
        _write_markdown(rows, args.timeout)
    return 0


def _fmt(v, timeout: float) -> str:
    return f"> {timeout:.0f}" if v is None else f"{v:.2f}"


def _write_markdown(rows: list, timeout: float) -> None:
    path = os.path.join(ROOT, "docs", "benchmarks.md")
    text = open(path).read() if os.path.exists(path) else ""
    head = "## analyze: decisions (constant rank, products, sheets)"
    text = text.split(head)[0].rstrip() + "\n\n" if head in text else text.rstrip() + "\n\n"
    lines = [head, "",
             "Generated by `python benchmarks/bench_decisions.py --write` (one process per case; wall time "
             "includes interpreter start and imports, CPU = user + system of that process; the baseline runs "
             f"in the same session; timeout {timeout:.0f} s).  Target: < 2 s per regular CLI call.", "",
             "| case | answer | CLI wall (s) | CLI CPU (s) | peak RSS (MB) | baseline | baseline CPU (s) | baseline answer |",
             "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['case']} | {r['answer']} | {_fmt(r['wall'], timeout)} | {_fmt(r['cpu'], timeout)} | "
                     f"{'-' if r['rss_mb'] is None else '%.0f' % r['rss_mb']} | {r.get('baseline', '-')} | "
                     f"{_fmt(r['baseline_cpu'], timeout) if 'baseline' in r else '-'} | "
                     f"{r.get('baseline_answer', '-')} |")
    lines += ["", "The series baseline is what the first release ran at rank = d_max (it did not stop there); "
              "the coupled baseline is the germ of the whole 2k-variable reduction, which the first release "
              "refused (UnsupportedError) and which now decides the same answer through equation blocks.  "
              "Timings on the shared 2-core machine vary by up to a factor 2 between runs (wall); CPU is steadier."]
    with open(path, "w") as fh:
        fh.write(text + "\n".join(lines) + "\n")


if __name__ == "__main__":
    sys.exit(main())
