"""The seed's printed expansions, exactly: (df4bar) with symbolic L and (df2Watt).

The matrices below are transcribed from the seed's LaTeX source (figures
df4bar and df2Watt); the 4-bar uses the mirrored screws of SPEC section 2.
"""
import sympy as sp
import pytest

import pinlocal
from pinlocal.report import poly_to_sympy

x1, x2, x3, x4, x5, x6, x7, x8, x9, x10 = sp.symbols("x1:11")
L = sp.Symbol("L")
s4 = x1 + x2 + x3 + x4

DF4BAR = {
    1: [[0, -s4, 0, 0],
        [s4, 0, 0, -L * (x1 + 2 * x2 + x3)]],
    2: [[-s4**2 / 2, -s4, 0, L / 2 * (x1**2 + 4 * x2 * x1 + 2 * x2**2 + x3**2 + 2 * (x1 + x2) * x3)],
        [s4, -s4**2 / 2, 0, -L * (x1 + 2 * x2 + x3)]],
    3: [[-s4**2 / 2, s4**3 / 6 - s4, 0, L / 2 * (x1**2 + 4 * x2 * x1 + 2 * x2**2 + x3**2 + 2 * (x1 + x2) * x3)],
        [-s4**3 / 6 + s4, -s4**2 / 2, 0,
         L / 6 * (x1**3 + 6 * x2 * x1**2 + 6 * x2**2 * x1 + 2 * x2**3 + x3**3 + 3 * (x1 + x2) * x3**2
                  + 3 * (x1 + x2)**2 * x3 - 6 * (x1 + 2 * x2 + x3))]],
}

sA = x1 + x10 + x2 + x5 + x6 + x9
sB = x1 + x2 + x3 + x4
sC = x5 + x6 - x7 - x8
DF2WATT = [
    [[-sA**2 / 2, -sA, 0,
      sp.Rational(1, 4) * (3 * x10**2 + (6 * x1 + 6 * x2 + 4 * x6 + 6 * x9 - 2) * x10 - 2 * x2**2 + 2 * x6**2
                           - 3 * x9**2 + 4 * x2 * x6 - 6 * x2 * x9 + 4 * x6 * x9 - 2 * x9
                           + x1 * (-4 * x2 + 4 * x6 - 6 * x9))],
     [sA, -sA**2 / 2, 0,
      -3 * x10 / 2 + x2 - x6 + 3 * x9 / 2 - sp.Rational(1, 4) * (x10 + x9) * (2 * x1 + x10 + 2 * x2 + x9)]],
    [[-sB**2 / 2, -sB, 0,
      sp.Rational(1, 2) * (-x2**2 - 2 * x1 * x2 - 4 * x3 * x2 - 2 * x3**2 - 3 * x4**2 - 4 * x1 * x3 - 2 * x3
                           - 6 * (x1 + x2 + x3) * x4 - 2 * x4)],
     [sB, -sB**2 / 2, 0, x2 + 2 * x3 + 3 * x4 - sp.Rational(1, 2) * (x3 + x4) * (2 * x1 + 2 * x2 + x3 + x4)]],
    [[-sC**2 / 2, sC, 0,
      x5 * (x6 - 2 * x7 - 3 * x8) + sp.Rational(1, 2) * (x6**2 - 4 * x7 * x6 - 6 * x8 * x6 + 2 * x7**2 + 3 * x8**2
                                                          - 2 * x7 + 6 * x7 * x8 - 2 * x8)],
     [-sC, -sC**2 / 2, 0, x6 - 2 * x7 - 3 * x8 + sp.Rational(1, 2) * (2 * x5 + 2 * x6 - x7 - x8) * (x7 + x8)]],
]


def _partial(e, l, k):
    joints = e.mechanism.loops[l].joints
    return [[sp.expand(poly_to_sympy(e, c, joints)) for c in row] for row in e.partial_sum(l, k)]


@pytest.mark.parametrize("k", [1, 2, 3])
def test_four_bar_partial_sums_match_seed(k):
    m = pinlocal.load(pinlocal.model_path("four_bar"))
    e = pinlocal.expand(m, 3)
    assert e.exact
    got = _partial(e, 0, k)
    want = DF4BAR[k]
    for a in range(2):
        for b in range(4):
            assert sp.expand(got[a][b] - want[a][b]) == 0, (k, a, b, got[a][b])
    assert all(c == 0 for c in got[2])


def test_double_watt_second_order_matches_seed():
    m = pinlocal.load(pinlocal.model_path("double_watt"))
    e = pinlocal.expand(m, 2)
    assert e.exact
    for l in range(3):
        got = _partial(e, l, 2)
        for a in range(2):
            for b in range(4):
                assert sp.expand(got[a][b] - DF2WATT[l][a][b]) == 0, (l, a, b, got[a][b])
        assert all(c == 0 for c in got[2])
