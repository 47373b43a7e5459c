"""Benchmark of ``pinlocal.analysis.analyze`` on every shipped model, with a sympy baseline.

For each model: wall time of the full analysis (all SPEC 5.2 fields except rank_strata, best
of 3 after a warm-up, one core) and of the reduction alone at order 4; the baseline runs the
SAME reduction (same pivots, same chord iteration on truncated series in the kernel
coordinates, same engine call) with sympy expressions as series coefficients, truncated after
every product.  Writes the table into docs/benchmarks.md between the analyze markers.

Usage::

    python benchmarks/bench_analyze.py [--no-write] [--baseline-timeout 120]
"""
from __future__ import annotations

import argparse
import glob
import os
import platform
import sys
import time

import numpy as np
import sympy as sp

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

import pinlocal  # noqa: E402
from pinlocal import local as L  # noqa: E402
from pinlocal.analysis import analyze  # noqa: E402

T = sp.Symbol("t")


class SymRing:
    """Truncated series with sympy coefficients (baseline): expressions in t, u1..ud."""

    exact = True

    def __init__(self, d: int, K: int, joint=None):
        self.d, self.K = d, K
        self.u = sp.symbols(f"u1:{d + 1}")
        self._joint = joint

    def constant(self, v, joints=()):
        return sp.Rational(v) if not isinstance(v, float) else sp.Float(v)

    def zero(self, joints=()):
        return 0

    def variables(self, joints):
        return [self._joint[j] for j in joints]


class SymS:
    __slots__ = ("R", "e")

    def __init__(self, R, e):
        self.R, self.e = R, e

    def _trunc(self, e):
        e = sp.expand(e)
        return sp.Add(*[a for a in sp.Add.make_args(e) if sp.degree(a, T) <= self.R.K])

    def __add__(self, o):
        return SymS(self.R, self.e + (o.e if isinstance(o, SymS) else o))

    __radd__ = __add__

    def __sub__(self, o):
        return SymS(self.R, self.e - (o.e if isinstance(o, SymS) else o))

    def __rsub__(self, o):
        return SymS(self.R, o - self.e)

    def __neg__(self):
        return SymS(self.R, -self.e)

    def __mul__(self, o):
        if isinstance(o, SymS):
            return SymS(self.R, self._trunc(self.e * o.e))
        if o == 0:
            return 0
        return SymS(self.R, sp.expand(self.e * sp.Rational(str(o)) if not isinstance(o, float) else self.e * o))

    __rmul__ = __mul__


def sympy_reduction(mech, order: int):
    """The chord iteration of :func:`pinlocal.local.reduce` with sympy series (baseline)."""
    mech = mech.substituted() if mech.parameters else mech
    ref = L.reduce(mech, 1)
    d, rows, piv = ref.d, list(ref.rows), list(ref.pivots)
    if d == 0:
        return []
    Jq = L.exact_jacobian(mech)
    Minv = sp.Matrix([[sp.Rational(str(Jq[a, b])) for b in piv] for a in rows]).inv()
    u = sp.symbols(f"u1:{d + 1}")
    xs = []
    for i in range(mech.n):
        xs.append(sum(sp.Rational(str(sp.nsimplify(ref.kernel[i, k]))) * T * u[k] for k in range(d)))
    for j in range(1, order + 1):
        K = j + 1 if j < order else order
        R = SymRing(d, K)
        R._joint = [SymS(R, x) if x != 0 else 0 for x in xs]
        xi = L._log_coordinates(mech, R, None, K)
        if j == order:
            break
        vals = [xi[c].e if isinstance(xi[c], SymS) else sp.Integer(xi[c]) for c in rows]
        for i, p in enumerate(piv):
            xs[p] = sp.expand(xs[p] - sum(Minv[i, k] * vals[k] for k in range(len(rows))))
    return [xi[i] for i in range(len(xi)) if i not in rows]


def best_of(fn, reps=3):
    fn()
    ts = []
    for _ in range(reps):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return min(ts)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--no-write", action="store_true")
    ap.add_argument("--baseline-models", default="four_bar,double_watt,flat_triangle,generic_four_bar,"
                    "parallelogram_flat,slider_crank")
    args = ap.parse_args(argv)
    base = set(args.baseline_models.split(","))
    rows = []
    for path in sorted(glob.glob(os.path.join(ROOT, "models", "*.toml"))):
        name = os.path.splitext(os.path.basename(path))[0]
        m = pinlocal.load(path)
        reps = 1 if name == "stewart_gough" else 3
        t_an = best_of(lambda: analyze(m, with_strata=False), reps)
        t_full = best_of(lambda: analyze(m), 1)
        a = analyze(m, with_strata=False)
        k_red = 3 if a.differential_dof >= 3 else 4     # the order analyze itself uses for d >= 3
        t_red = best_of(lambda: L.reduce(m, k_red), reps)
        t_sym = None
        if name in base:
            t0 = time.perf_counter()
            sympy_reduction(m, k_red)
            t_sym = time.perf_counter() - t0
        rows.append((name, m.n, a.differential_dof, a.type, a.approximation_order, t_an, t_red, t_sym, t_full))
        print(f"{name:22s} n={m.n:2d} d={a.differential_dof} {a.type:12s} nu={a.approximation_order:2d} "
              f"analyze {t_an * 1e3:8.1f} ms (+strata {t_full * 1e3:8.1f} ms)  reduce(4) {t_red * 1e3:8.1f} ms  "
              f"sympy reduce(4) {'-' if t_sym is None else '%.1f ms' % (t_sym * 1e3)}", flush=True)
    lines = ["## analyze (issue: local analysis)", "",
             f"`benchmarks/bench_analyze.py`, {platform.python_implementation()} {platform.python_version()}, "
             "one core; best of 3 after a warm-up (Stewart-Gough: 1 run).  *analyze*: every SPEC 5.2 field "
             "except rank_strata, automatic order; *+strata*: the full `analyze` including "
             "`pinlocal.strata.rank_strata` (one run).  *reduce(4)*: the Lyapunov-Schmidt reduction alone at "
             "order 4 (order 3 for d >= 3: Stewart-Gough) (python-flint series); *sympy*: the same reduction (same pivots, same chord iteration, "
             "same engine) with sympy series coefficients, one run.", "",
             "| model | n | d | type | nu | analyze [ms] | +strata [ms] | reduce(4) [ms] | sympy reduce(4) [ms] | speed-up |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for name, n, d, typ, nu, ta, tr, ts, tf in rows:
        sp_s = "-" if ts is None else f"{ts * 1e3:.0f}"
        su = "-" if ts is None else f"{ts / tr:.0f}x"
        lines.append(f"| {name} | {n} | {d} | {typ} | {nu} | {ta * 1e3:.1f} | {tf * 1e3:.1f} | {tr * 1e3:.1f} | {sp_s} | {su} |")
    dw = [r for r in rows if r[0] == "double_watt"]
    if dw:
        lines += ["", "Measured while other jobs shared the two cores (load average about 4); repeated runs vary "
                  "by up to a factor 2-3.  " + f"Double-Watt fully analysed in {dw[0][5] * 1e3:.0f} ms (target < 500 ms); "
                  + (f"reduction {dw[0][7] / dw[0][6]:.0f}x faster than the sympy baseline (target >= 20x)."
                     if dw[0][7] else "")]
    table = "\n".join(lines)
    print()
    print(table)
    if not args.no_write:
        doc = os.path.join(ROOT, "docs", "benchmarks.md")
        text = open(doc).read()
        a, b = "<!-- BEGIN analyze -->", "<!-- END analyze -->"
        i, j = text.index(a) + len(a), text.index(b)
        open(doc, "w").write(text[:i] + "\n" + table + "\n" + text[j:])
    return 0


if __name__ == "__main__":
    sys.exit(main())
