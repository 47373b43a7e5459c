"""Benchmark of the Jacobian minors (seed eq. dm) and the rank strata (eqs. Lk, Lknu), two formulations.

Usage::

    python benchmarks/bench_minors.py           # runs everything, writes docs/benchmarks.md (minors section)
    python benchmarks/bench_minors.py --print   # print the section only

Measured in one process on one core (CPU time, ``time.process_time``; best of 3 after one cold run,
the cold time is shown too):

``minors``      ``pinlocal.minors.minor_differentials(m, k, N)``: eq. dm on the structurally
                non-zero k-minors only (screw-algebra rows, loop/column matching), beside the
                seed's count C(6 gamma, k) C(n, k).
``naive``       eq. dm term by term (all compositions, k x k determinants) on random minors of
                the seed's list, timed per minor and extrapolated to the seed's count.
``literal``     ``pinlocal.strata.lk_system``: eq. Lknu in x with all formed minors and the real
                local dimension of its germ.
``schur``       ``pinlocal.strata.rank_strata`` on a reduction: (k - r)-minors of the Schur
                complement in kernel coordinates (what ``analyze`` uses); the reduction's own time
                (``pinlocal.local.reduce``) is listed separately.
"""
from __future__ import annotations

import argparse
import os
import platform
import random
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, ROOT)

import pinlocal  # noqa: E402
from pinlocal.local import reduce  # noqa: E402
from pinlocal.minors import _dm_direct, jacobian_series, minor_differentials, seed_minor_count  # noqa: E402
from pinlocal.strata import lk_system, rank_strata  # noqa: E402


def timed(fn, repeat: int = 3):
    t = time.process_time()
    out = fn()
    cold = time.process_time() - t
    best = cold
    for _ in range(repeat - 1):
        t = time.process_time()
        fn()
        best = min(best, time.process_time() - t)
    return out, cold, best


def load(name):
    m = pinlocal.load(pinlocal.model_path(name))
    return m.substituted() if m.parameters else m


def naive_per_minor(m, k, N, samples=12, seed=0):
    """Eq. dm term by term on random minors (rows, cols) of the seed's list: seconds per minor."""
    js = jacobian_series(m, N)
    rng = random.Random(seed)
    picks = [(tuple(sorted(rng.sample(range(6 * m.gamma), k))), tuple(sorted(rng.sample(range(m.n), k))))
             for _ in range(samples)]
    t = time.process_time()
    for rows, cols in picks:
        blocks = [[[js.terms[a][r][c] for c in cols] for r in rows] for a in range(N + 1)]
        _dm_direct(js, blocks, N, "leibniz")
    return (time.process_time() - t) / samples


def run() -> list[str]:
    lines = []
    lines.append("### Minor differentials (eq. dm): formed vs the seed's count\n")
    lines.append("| model | k | N | seed's count C(6γ,k)C(n,k) | formed | time (best / cold) | "
                 "naive eq. dm per minor | naive extrapolated to the seed's count |")
    lines.append("|---|---|---|---|---|---|---|---|")
    for name, k, N in [("four_bar", 3, 3), ("bennett", 4, 3), ("double_watt", 9, 2), ("double_watt", 9, 3)]:
        m = pinlocal.load(pinlocal.model_path(name))
        r, cold, best = timed(lambda: minor_differentials(m, k, N))
        per = naive_per_minor(m.substituted() if m.parameters else m, k, N, samples=6 if k > 6 else 20)
        lines.append(f"| {name} | {k} | {N} | {r.seed_count:,} | {r.formed} | {best:.3f} s / {cold:.3f} s | "
                     f"{per * 1e3:.1f} ms | {per * r.seed_count:,.0f} s |")
    st = pinlocal.load(pinlocal.model_path("stewart_gough"))
    lines.append(f"| stewart_gough | 30 | - | {seed_minor_count(st, 30):,} | refused (UnsupportedError: "
                 "too many structurally non-zero minors; analyze answers by the Schur formulation) | - | - | - |")

    lines.append("\n### Rank strata L_k: the seed's literal eq. Lknu vs the Schur formulation\n")
    lines.append("| model | r | d_max | k | seed's minors | formed (literal) | literal L_k^nu: nu, dim, time | "
                 "Schur (k-r)-minors | Schur: order, dim, time | reduce time | kinematic |")
    lines.append("|---|---|---|---|---|---|---|---|---|---|---|")
    for name, nu, K in [("four_bar", 3, 4), ("parallelogram_flat", 3, 4), ("flat_triangle", 3, 4),
                        ("bennett", 3, 4), ("double_parallelogram", 3, 4), ("double_watt", 2, 4)]:
        m = load(name)
        red, rc, rb = timed(lambda: reduce(m, K))
        s, sc, sb = timed(lambda: rank_strata(m, red))
        for k, dim in s.strata:
            lk, lc, lb = timed(lambda: lk_system(m, k, nu), repeat=2)
            lines.append(f"| {name} | {s.rank} | {s.max_rank} | {k} | {s.equations['seed'][k]:,} | "
                         f"{lk.formed} | {nu}, {lk.local_dimension}, {lb:.3f} s | {s.equations['schur'][k]} | "
                         f"{s.order}, {dim}, {sb:.3f} s (cold {sc:.3f} s) | {rb:.3f} s | {s.kinematic} |")
    for name, K in [("stewart_gough", 2), ("generic_four_bar", 4)]:
        m = load(name)
        red, rc, rb = timed(lambda: reduce(m, K))
        s, sc, sb = timed(lambda: rank_strata(m, red))
        lines.append(f"| {name} | {s.rank} | {s.max_rank} | - (r = d_max) | - | - | - | 0 | "
                     f"{K}, no strata, {sb:.3f} s (cold {sc:.3f} s) | {rb:.3f} s | {s.kinematic} |")
    lines.append("")
    lines.append(f"Machine: {platform.processor() or platform.machine()}, Python {platform.python_version()}, "
                 "one core, CPU time. Generated by `benchmarks/bench_minors.py`.")
    lines.append("")
    lines.append("Notes. The double-Watt's 9-minors: only the rows w_z, v_x, v_y of each planar loop can "
                 "be independent (screw algebra of dimension 3), so one row set and the 10 column sets "
                 "of 9 joints survive; the Schur complement is 1 x 2 (two equations for L_9). "
                 "The Stewart-Gough-like model is generic (r = d_max = 30): its strata are empty and "
                 "decided by the rank alone; the seed's formula would list "
                 f"{seed_minor_count(st, 30):,} 30-minors for L_30.")
    return lines


def write(lines: list[str]) -> None:
    path = os.path.join(ROOT, "docs", "benchmarks.md")
    text = open(path).read()
    a, b = "<!-- BEGIN minors -->", "<!-- END minors -->"
    i, j = text.index(a) + len(a), text.index(b)
    body = "\n## minors and rank strata (issue: rank stratification)\n\n" + "\n".join(lines) + "\n"
    open(path, "w").write(text[:i] + body + text[j:])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--print", action="store_true", help="print only, do not write docs/benchmarks.md")
    args = ap.parse_args()
    lines = run()
    print("\n".join(lines))
    if not args.print:
        write(lines)


if __name__ == "__main__":
    main()
