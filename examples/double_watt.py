"""The seed's double-Watt linkage end to end: expansion, V^1, V^2, reduction, cusp, flags.

Reproduces the seed's section 'Planar 3-Loop Linkage in a Cusp Singularity': rank 8, d_max 9,
differential DOF 2, V^1 = ker J, V^2 (eq. V2), C^K V = {0} (no smooth motion), local DOF 1, and
the cusp that the seed found with Maple on a high-performance computer -- here in a fraction of
a second, exactly (python-flint), from the bifurcation equation in two kernel coordinates.

Run:  python examples/double_watt.py
"""
import time

import numpy as np

import pinlocal
from pinlocal.analysis import analyze, approximation
from pinlocal.motions import LoopClosure, correct
from pinlocal.report import analysis_text, expansion_text


def main() -> None:
    m = pinlocal.load(pinlocal.model_path("double_watt"))
    e = pinlocal.expand(m, 2)
    print(expansion_text(e).split("\n\nloop")[0])
    print("(seed eq. df2Watt: the partial sums d f + 1/2 d^2 f of the three loops; `pinlocal expand` prints them)\n")

    print(approximation(m, 2).text(), "\n")

    t0 = time.perf_counter()
    a = analyze(m)
    dt = time.perf_counter() - t0
    red = a.reduction
    print("kernel coordinates u = (x%d, x%d); V^1 = ker J, basis columns:" % tuple(i + 1 for i in red.free))
    print(np.array2string(red.kernel, precision=3, suppress_small=True))
    print("bifurcation equation g(u) = 0 through degree %d:" % red.order)
    for g in red.g:
        print("  ", g)
    print("lowest terms -3 u2^2 - 2 u1^3: a cusp y^2 = x^3 (Newton polygon (0,2)-(3,0), slope 3/2)\n")

    print(analysis_text(a))
    print(f"\nanalysed in {dt * 1e3:.0f} ms")

    # the two half-branches on the true c-space: they separate like s^(3/2)
    system = LoopClosure.at(m)
    for s in (1e-2, 1e-3):
        p = [correct(system, b.predict(s))[0] for b in a.branches]
        print(f"s = {s:g}: corrected points on V, |x| = {np.linalg.norm(p[0]):.2e}, "
              f"separation {np.linalg.norm(p[0] - p[1]):.2e}")


if __name__ == "__main__":
    main()
