"""Exact models: the real common zeros of the lowest forms (tangent directions of the curves of V) found
exactly (rational univariate representation + real root isolation), not by a numerical sphere search.

References: the common zeros are derived by hand (substitution into the chart ``x = 1`` gives a
univariate polynomial written down below), and the curves found are checked on the equations themselves
(the true V of a germ-level test): points of every half-branch satisfy them to the truncation order.
"""
import flint
import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings, strategies as st

from pinlocal.errors import UnsupportedError
from pinlocal.local import germ
from pinlocal.local.exact_real import real_projective_zeros

X = sp.symbols("x y z")


def _dicts(exprs, exact):
    out = []
    for e in exprs:
        P = sp.Poly(sp.expand(e), *X)
        conv = (lambda c: flint.fmpq(int(sp.Rational(c).p), int(sp.Rational(c).q))) if exact else float
        out.append({m: conv(c) for m, c in zip(P.monoms(), P.coeffs())})
    return out


def _near_miss(delta):
    """xy - z^2 + x^3 and yz - 2 z^2 + (1 + delta) xz + y^3: on y = z^2 (chart x = 1) the second lowest form is
    z ((z - 1)^2 + delta), so the real zeros are (1, 0, 0) and, from the chart x = 0, (0, 1, 0); at (1, 1, 1)
    the lowest forms vanish only up to delta (a complex pair of zeros at distance sqrt(delta))."""
    x, y, z = X
    return [x * y - z ** 2 + x ** 3, y * z - 2 * z ** 2 + (1 + delta) * x * z + y ** 3]


def test_exact_zeros_of_a_near_miss_are_the_hand_derived_ones():
    lows = [{m: c for m, c in e.items() if sum(m) == 2} for e in _dicts(_near_miss(sp.Rational(1, 10 ** 12)), True)]
    zs = real_projective_zeros(lows, 3)
    got = sorted(tuple(np.round(np.abs(z), 12)) for z in zs)
    assert got == [(0.0, 1.0, 0.0), (1.0, 0.0, 0.0)]


def test_exact_model_follows_the_curves_where_the_numerical_search_refuses():
    delta = sp.Rational(1, 10 ** 12)
    eqs = _dicts(_near_miss(delta), True)
    g = germ(eqs, 3, 6, True)
    assert (g.type, g.local_dimension, len(g.half_branches)) == ("bifurcation", 1, 4)
    tangents = sorted(tuple(np.round(np.abs(h.tangent), 9)) for h in g.half_branches)
    assert tangents == [(0.0, 1.0, 0.0)] * 2 + [(1.0, 0.0, 0.0)] * 2
    f = sp.lambdify([X], _near_miss(delta))
    for h in g.half_branches:
        for s in (1e-2, 1e-3):
            u = h.point(s)
            assert abs(np.linalg.norm(u) - s) < 10 * s ** 2
            assert max(abs(v) for v in f(u)) < 1e3 * s ** 6      # on V to the truncation order
    # floating copy: the near-vanishing direction (1, 1, 1) cannot be told from a degenerate zero: refused
    with pytest.raises(UnsupportedError):
        germ(_dicts(_near_miss(1e-12), False), 3, 6, False)


def test_exact_zeros_need_finitely_many_simple_ones():
    x, y, z = X
    # x^2 - y^2 (one form in 3 variables): two planes of zeros, not finitely many
    assert real_projective_zeros(_dicts([x ** 2 - y ** 2], True), 3) is None
    # xy = z^2 and xz = 0 meet doubly at (0, 1, 0) (chart y = 1: the ideal (z^2), not radical)
    assert real_projective_zeros(_dicts([x * y - z ** 2, x * z], True), 3) is None
    # no real zero but 0: an empty list (x^2 + y^2 + z^2 alone has none)
    assert real_projective_zeros(_dicts([x ** 2 + y ** 2 + z ** 2, x * y], True), 3) == []


def _zeros_by_resultant(f1, f2):
    """Independent reference in the chart x = 1 (plus the line x = 0): resultant in y, real roots z, then y."""
    x, y, z = X
    pts = []
    g1, g2 = sp.expand(f1.subs(x, 1)), sp.expand(f2.subs(x, 1))
    res = sp.Poly(sp.resultant(g1, g2, y), z)
    for r in res.real_roots():
        zr = float(r)
        for yr in np.roots([float(c) for c in sp.Poly(g1.subs(z, zr), y).all_coeffs()]):
            if abs(yr.imag) < 1e-7 and abs(float(g2.subs({y: yr.real, z: zr}))) < 1e-6:
                v = np.array([1.0, yr.real, zr])
                pts.append(v / np.linalg.norm(v))
    h1, h2 = sp.expand(f1.subs(x, 0)), sp.expand(f2.subs(x, 0))     # x = 0: binary forms in (y, z)
    cands = [[0.0, 0.0, 1.0]]
    for h in (h1, h2):
        b = sp.expand(h.subs({y: 1}))
        if b != 0:
            cands += [[0.0, 1.0, float(t)] for t in sp.Poly(b, z).real_roots()] if sp.Poly(b, z).degree() > 0 else []
            break
    else:
        return None                                                   # both vanish on the line x = 0
    for cand in cands:
        if max(abs(float(h.subs({y: cand[1], z: cand[2]}))) for h in (h1, h2)) < 1e-9:
            v = np.array(cand)
            pts.append(v / np.linalg.norm(v))
    uniq = []
    for p in pts:
        if not any(min(np.linalg.norm(p - q), np.linalg.norm(p + q)) < 1e-6 for q in uniq):
            uniq.append(p)
    return uniq


@settings(max_examples=25, deadline=None, derandomize=True)
@given(st.lists(st.integers(-3, 3), min_size=12, max_size=12))
def test_exact_zeros_of_two_random_conics_match_the_resultant(c):
    x, y, z = X
    mons = [x * x, x * y, x * z, y * y, y * z, z * z]
    f1 = sum(a * m for a, m in zip(c[:6], mons))
    f2 = sum(a * m for a, m in zip(c[6:], mons))
    zs = real_projective_zeros(_dicts([f1, f2], True), 3)
    if zs is None:
        return                    # infinitely many or multiple zeros: not this procedure's case (checked above)
    ref = _zeros_by_resultant(f1, f2) if f1 != 0 and f2 != 0 else None
    if ref is None:
        return
    assert len(zs) == len(ref), (f1, f2, zs, ref)
    for p in zs:
        assert any(min(np.linalg.norm(p - q), np.linalg.norm(p + q)) < 1e-6 for q in ref)
