"""The seed's planar 4-bar: partial sums of the Taylor expansion of the loop constraint (seed fig. df4bar).

Run:  python examples/four_bar_expansion.py

Loads models/four_bar.toml (folded rhombus, symbolic link length L, screws mirrored: joints at x = L, 2L, L, 0,
the mirror image of the seed's listing), expands the loop constraint to third order with the engine (the seed's
recursion, exact rational polynomials in x1..x4 and L), prints

    d f,   d f + 1/2 d^2 f,   d f + 1/2 d^2 f + 1/6 d^3 f

and checks each entry against the matrices printed in the seed.
"""
import sympy as sp

import pinlocal
from pinlocal.report import poly_to_sympy

x1, x2, x3, x4 = sp.symbols("x1:5")
L = sp.Symbol("L")
s = x1 + x2 + x3 + x4
quad = L / 2 * (x1**2 + 4 * x2 * x1 + 2 * x2**2 + x3**2 + 2 * (x1 + x2) * x3)
cubic = L / 6 * (x1**3 + 6 * x2 * x1**2 + 6 * x2**2 * x1 + 2 * x2**3 + x3**3 + 3 * (x1 + x2) * x3**2
                 + 3 * (x1 + x2)**2 * x3 - 6 * (x1 + 2 * x2 + x3))
# the first two rows of the seed's three displayed matrices (the last two rows are zero)
SEED = {
    1: [[0, -s, 0, 0], [s, 0, 0, -L * (x1 + 2 * x2 + x3)]],
    2: [[-s**2 / 2, -s, 0, quad], [s, -s**2 / 2, 0, -L * (x1 + 2 * x2 + x3)]],
    3: [[-s**2 / 2, s**3 / 6 - s, 0, quad], [-s**3 / 6 + s, -s**2 / 2, 0, cubic]],
}


def main() -> int:
    mech = pinlocal.load(pinlocal.model_path("four_bar"))
    e = pinlocal.expand(mech, order=3)
    joints = mech.loops[0].joints
    ok = True
    for k in (1, 2, 3):
        P = e.partial_sum(0, k)
        M = sp.Matrix([[sp.factor(poly_to_sympy(e, c, joints)) for c in row] for row in P] + [[0, 0, 0, 0]])
        label = " + ".join(["d f"] + [f"1/{sp.factorial(i)} d^{i} f" for i in range(2, k + 1)])
        print(f"{label} =")
        for a in range(4):
            print("  [ " + " ,  ".join(str(M[a, b]) for b in range(4)) + " ]")
        want = sp.Matrix(SEED[k] + [[0, 0, 0, 0], [0, 0, 0, 0]])
        same = all(sp.expand(M[a, b] - want[a, b]) == 0 for a in range(4) for b in range(4))
        print("matches the seed (df4bar):", same, "\n")
        ok &= same
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
