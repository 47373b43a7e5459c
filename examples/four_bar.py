"""The seed's planar 4-bar in its folded configuration, end to end.

Reproduces the seed's section 'Planar 4-Bar Linkage': the expansions (df4bar), rank 2, d_max 3,
differential DOF 2, V^i = C^K V = V(x1+x3, x2, x4) ∪ V(x1+x2, x3+x2, x4-x2) for i >= 2, local
DOF 1, a bifurcation of two smooth branches, constraint + kinematic + c-space singular.

Run:  python examples/four_bar.py
"""
import numpy as np

import pinlocal
from pinlocal.analysis import analyze, approximation
from pinlocal.report import analysis_text, expansion_text


def main() -> None:
    m = pinlocal.load(pinlocal.model_path("four_bar"))
    print(expansion_text(pinlocal.expand(m, 3)))       # seed eq. df4bar (symbolic L)
    print()
    for nu in (1, 2):
        print(approximation(m, nu).text())
    print()
    a = analyze(m)
    print("bifurcation equation in u = (x%d, x%d):" % tuple(i + 1 for i in a.reduction.free),
          ", ".join(str(g) for g in a.reduction.g), " (two lines)")
    print(analysis_text(a))
    print("\nK^i sequence (i, dim K^i):", a.cone.sequence)
    for b in a.branches:
        print("half-branch", np.round(b.tangent, 4), "point at s = 0.1:", np.round(b.predict(0.1), 4))


if __name__ == "__main__":
    main()
