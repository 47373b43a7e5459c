"""Benchmark of assembly: the loop evaluator and ``assemble`` on the corpus robots, with a baseline.

For each robot of ``../shared/corpus/example-parallel-robots`` (URDF + closure YAML):

* loop evaluator: residual and exact Jacobian of all loops at a random configuration, best of 5,
  with :class:`pinlocal.motions.LoopClosure` (all exponentials at once, closed form) against the
  baseline written with the Mechanism's own per-loop methods (``loop_transform`` + ``loop_screws``,
  one exponential at a time: the evaluator assembly used before);
* ``assemble`` from q = 0 (Gauss-Newton, then least squares with restarts, 30 s limit): wall time
  and starts, or the refusal.

Writes the table into docs/benchmarks.md between the assembly markers.

Usage::

    python benchmarks/bench_assembly.py [CORPUS] [--no-write]
"""
from __future__ import annotations

import argparse
import glob
import os
import sys
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

import pinlocal  # noqa: E402
from pinlocal.assembly import assemble  # noqa: E402
from pinlocal.errors import NotClosedError  # noqa: E402
from pinlocal.motions import LoopClosure  # noqa: E402
from pinlocal.screws import hat  # noqa: E402

DEFAULT = os.path.join(os.path.dirname(ROOT), "shared", "corpus", "example-parallel-robots")


def baseline(mech, q):
    """Residual and Jacobian from ``Mechanism.loop_transform`` / ``loop_screws`` (per-loop, per-joint exponentials)."""
    r = np.zeros(12 * mech.gamma)
    A = np.zeros((12 * mech.gamma, mech.n))
    for l, loop in enumerate(mech.loops):
        f = mech.loop_transform(l, q)
        r[12 * l:12 * l + 12] = (f - np.eye(4))[:3, :].ravel()
        for k, (j, S) in enumerate(zip(loop.joints, mech.loop_screws(l, q))):
            A[12 * l:12 * l + 12, j] += (hat(S) @ f)[:3, :].ravel()
    return r, A


def best(fn, repeat=5):
    out = np.inf
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        out = min(out, time.perf_counter() - t)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("corpus", nargs="?", default=DEFAULT)
    ap.add_argument("--no-write", action="store_true")
    args = ap.parse_args(argv)
    urdfs = sorted(u for u in glob.glob(os.path.join(args.corpus, "*", "*.urdf"))
                   if os.path.isfile(os.path.join(os.path.dirname(u), "robot.yaml")))
    if not urdfs:
        print(f"bench_assembly: no robots under {args.corpus}", file=sys.stderr)
        return 2
    rows = []
    for u in urdfs:
        m = pinlocal.load(u)
        q = np.random.default_rng(0).uniform(-0.5, 0.5, m.n)
        sysm = LoopClosure(m, np.zeros(m.n))
        r1, A1 = sysm.evaluate(q)
        r0, A0 = baseline(m, q)
        dev = max(float(np.max(np.abs(r1 - r0))), float(np.max(np.abs(A1 - A0))))
        t_new = best(lambda: sysm.evaluate(q))
        t_old = best(lambda: baseline(m, q))
        t = time.perf_counter()
        try:
            _, rep = assemble(m, report=True, time_limit=30)
            outcome = f"closed, {rep.starts} start(s)"
        except NotClosedError:
            outcome = "refused (a loop cannot close)"
        t_asm = time.perf_counter() - t
        rows.append((os.path.basename(os.path.dirname(u)), m.n, m.gamma, t_old, t_new, dev, t_asm, outcome))
        print(rows[-1], flush=True)
    lines = ["| robot | joints | loops | evaluator baseline (ms) | LoopClosure (ms) | speed-up | max deviation | "
             "assemble from q = 0 (s) | outcome |", "|---|---|---|---|---|---|---|---|---|"]
    for name, n, g, t0, t1, dev, ta, out in rows:
        lines.append(f"| {name} | {n} | {g} | {t0 * 1e3:.2f} | {t1 * 1e3:.2f} | {t0 / t1:.1f}x | {dev:.1e} | "
                     f"{ta:.2f} | {out} |")
    lines += ["", "Residual and exact Jacobian of all loops at one random configuration (best of 5, same run, "
              "same machine, shared by other jobs); the deviation column compares the two evaluators. "
              "`assemble` includes the refusal diagnosis (each loop that fails is re-solved alone from 16 "
              "starts).  Target: every robot with a closed configuration assembled in < 30 s."]
    table = "\n".join(lines)
    print(table)
    if not args.no_write:
        doc = os.path.join(ROOT, "docs", "benchmarks.md")
        text = open(doc).read()
        a, b = "<!-- BEGIN assembly -->", "<!-- END assembly -->"
        if a not in text:
            text += f"\n## assembly (issue: Pinocchio ecosystem)\n\n{a}\n{b}\n"
        i, j = text.index(a) + len(a), text.index(b)
        open(doc, "w").write(text[:i] + "\n" + table + "\n" + text[j:])
    return 0


if __name__ == "__main__":
    sys.exit(main())
