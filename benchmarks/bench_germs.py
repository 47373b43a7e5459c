"""Benchmark: real germs in d >= 3 beyond sheets (splitting lemma, unions, numerical factoring) and the
exact tangent directions of exact models (rational univariate representation), with baselines.

Cases (deterministic, germ level: ``pinlocal.local.germ`` on bifurcation equations written in mixed
coordinates):

* exact tangent directions: ``d - 1`` random integer forms of degree ``p`` in ``d`` variables
  (finitely many projective zeros, Bezout number ``p^(d-1)``): :func:`real_projective_zeros` (exact,
  complete) against the baseline of the same run, the numerical multi-start sphere search of
  :mod:`pinlocal.local.germ_numeric` (80 starts; not a certificate of completeness) — time and the
  number of real directions each finds;
* decided germs: cusp times a line, a plane meeting it, an indefinite rank-3 quadratic part in d = 4,
  three planes factored numerically (floating); the double-Watt cusp linkage with a doubled coaxial
  joint (analysis, in-process, rank strata skipped).

Results: ``docs/benchmarks.md`` (section "germs: splitting lemma, unions, exact tangent directions").

    python benchmarks/bench_germs.py [--write]
"""
from __future__ import annotations

import argparse
import os
import sys
import time
from itertools import combinations_with_replacement

import flint
import numpy as np
import sympy as sp

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from pinlocal.local import germ  # noqa: E402
from pinlocal.local.exact_real import real_projective_zeros  # noqa: E402
from pinlocal.local.germ_numeric import _form_evaluator, _form_gradient  # noqa: E402
from pinlocal.local.splitting import germ_components  # noqa: E402

SECTION = "## germs: splitting lemma, unions, exact tangent directions"


def _random_forms(d: int, p: int, seed: int) -> list[dict]:
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(d - 1):
        f = {}
        for mon in combinations_with_replacement(range(d), p):
            e = [0] * d
            for i in mon:
                e[i] += 1
            c = int(rng.integers(-3, 4))
            if c:
                f[tuple(e)] = flint.fmpq(c)
        out.append(f)
    return out


def _numeric_zeros(forms: list[dict], d: int, starts: int = 80) -> int:
    """The baseline: seeded multi-start least squares on the sphere, distinct directions found."""
    from scipy.optimize import least_squares
    ev = [(_form_evaluator(f, d), _form_gradient(f, d)) for f in forms]

    def res(x):
        return np.concatenate([[f(x) for f, _ in ev], [(x @ x - 1) / 2]])

    def jac(x):
        return np.vstack([np.array([g(x) for _, g in ev]), x[None, :]])
    found: list = []
    for x0 in np.random.default_rng(2024).normal(size=(starts, d)):
        sol = least_squares(res, x0 / np.linalg.norm(x0), jac=jac, xtol=1e-15, ftol=1e-15, gtol=1e-15)
        a = sol.x / np.linalg.norm(sol.x)
        if float(np.sum(res(a)[:-1] ** 2)) > 1e-20:
            continue
        if not any(min(np.linalg.norm(a - z), np.linalg.norm(a + z)) < 1e-6 for z in found):
            found.append(a)
    return len(found)


def _timed(f):
    t = time.perf_counter()
    c = time.process_time()
    out = f()
    return out, time.perf_counter() - t, time.process_time() - c


def tangent_rows() -> list[str]:
    rows = []
    for d, p in ((3, 2), (3, 3), (4, 2), (4, 3), (5, 2), (6, 2)):
        forms = _random_forms(d, p, seed=d * 10 + p)
        zs, wall, cpu = _timed(lambda: real_projective_zeros(forms, d))
        n_exact = "not decided" if zs is None else str(len(zs))
        nb, bwall, _ = _timed(lambda: _numeric_zeros(forms, d))
        rows.append(f"| d = {d}, degree {p} | {p ** (d - 1)} | {n_exact} | {wall:.2f} | {cpu:.2f} | {nb} | {bwall:.2f} |")
        print(rows[-1], flush=True)
    return rows


def germ_rows() -> list[str]:
    U = sp.symbols("u1:5")
    RQ = sp.Matrix([[1, 2, 0, 1], [0, 1, 1, 0], [1, 0, 1, 1], [0, 0, 1, 2]])
    RF = np.linalg.qr(np.random.default_rng(3).normal(size=(4, 4)))[0]

    def eqs(f, d, exact):
        v = list(RQ[:d, :d] * sp.Matrix(U[:d])) if exact else [
            sum(sp.Float(RF[i, j], 17) * U[j] for j in range(d)) for i in range(d)]
        P = sp.Poly(sp.expand(f(*(v + [None] * (4 - d)))), *U[:d])
        conv = (lambda c: flint.fmpq(int(sp.Rational(c).p), int(sp.Rational(c).q))) if exact else float
        return [{m: conv(c) for m, c in zip(P.monoms(), P.coeffs())}]
    cases = [("cusp times a line y^2 = x^3", lambda x, y, z, w: y ** 2 - x ** 3, 3),
             ("plane meeting it, z (y^2 - x^3)", lambda x, y, z, w: z * (y ** 2 - x ** 3), 3),
             ("x^2 + y^2 - z^2 + w^3 (Q indefinite, rank 3)", lambda x, y, z, w: x ** 2 + y ** 2 - z ** 2 + w ** 3, 4),
             ("three planes x y (x + y + z)", lambda x, y, z, w: x * y * (x + y + z), 3)]
    rows = []
    for name, f, d in cases:
        for exact in (True, False):
            e = eqs(f, d, exact)
            g, wall, cpu = _timed(lambda: germ(e, d, 6, exact))
            comps = ", ".join(f"{c['dimension']}{'' if c['smooth'] else ' non-smooth'}" for c in germ_components(g))
            rows.append(f"| {name} | {'exact' if exact else 'floating'} | {g.type}: {comps} | {wall:.3f} | {cpu:.3f} |")
            print(rows[-1], flush=True)
    import pinlocal
    from pinlocal.analysis import analyze
    text = open(pinlocal.model_path("double_watt")).read()
    text = text.replace('joints = ["1", "2", "3", "4"]', 'joints = ["1", "2", "3", "11", "4"]')
    text += '\n[[joint]]\nname = "11"\nscrew = [0, 0, 1, -1, 2, 0]\n'
    import tempfile
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "dw2.toml")
        open(path, "w").write(text)
        m = pinlocal.load(path)
        a, wall, cpu = _timed(lambda: analyze(m, with_strata=False))
    comps = ", ".join(f"{c['dimension']}{'' if c['smooth'] else ' non-smooth'}" for c in a.components)
    rows.append(f"| double-Watt cusp with joint 3 doubled (analysis, d = 3) | exact | {a.type}: {comps} "
                f"(local DOF {a.local_dof}) | {wall:.3f} | {cpu:.3f} |")
    print(rows[-1], flush=True)
    return rows


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--write", action="store_true")
    args = ap.parse_args()
    t_rows = tangent_rows()
    g_rows = germ_rows()
    text = "\n".join([
        SECTION, "",
        f"Generated by `python benchmarks/bench_germs.py --write` ({time.strftime('%Y-%m-%d')}, in-process, shared "
        "2-core machine).", "",
        "Exact tangent directions of exact models: `d - 1` random integer forms of degree `p` (Bezout number "
        "`p^(d-1)` complex zeros). Exact: `real_projective_zeros` (grevlex basis, FGLM, real roots over Q: complete, "
        "all simple). Baseline of the same run: the numerical multi-start sphere search (80 starts, what floating "
        "models use; no certificate that nothing was missed).", "",
        "| forms | Bezout | real directions (exact) | exact wall (s) | exact CPU (s) | found by the numerical search | numerical wall (s) |",
        "|---|---|---|---|---|---|---|", *t_rows, "",
        "Germs decided by the splitting lemma and by unions of factors (bifurcation equations in mixed coordinates, "
        "order 6):", "",
        "| germ | arithmetic | answer | wall (s) | CPU (s) |", "|---|---|---|---|---|", *g_rows, "",
        "Cost growth of the exact tangent directions: single exponential in `d` (the Bezout number bounds the "
        "number of complex zeros `D`; FGLM is `O(d D^3)`, the real root isolation polynomial in `D`), against a "
        "fixed number of local solves for the numerical search.", ""])
    print(text)
    if args.write:
        path = os.path.join(ROOT, "docs", "benchmarks.md")
        doc = open(path, encoding="utf-8").read()
        begin, end = "<!-- BEGIN germs -->", "<!-- END germs -->"
        block = f"{begin}\n{text}{end}\n"
        if begin in doc:
            doc = doc[:doc.index(begin)] + block + doc[doc.index(end) + len(end) + 1:]
        else:
            doc = doc.rstrip("\n") + "\n\n" + block
        open(path, "w", encoding="utf-8").write(doc)


if __name__ == "__main__":
    main()
