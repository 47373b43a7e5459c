"""The engine (seed recursion dSk, hk, dkf, dkfinv) against independent references.

References (pinlocal.reference, none of which calls the engine):
* the explicit nested-bracket formula (seed eqs. dnS, dnS2) for d^k S_i,
* the product of the exponential series for d^k f (seed eq. dkf1), and for d^k f^-1
  (f^-1 = prod of exp(-x_j hat Z_j) in reverse order),
* sympy series of the product of closed-form exponentials (brute force).
Random spatial loops with rational screws (revolute, prismatic, helical), 3 to 7 joints,
orders up to 4, drawn by hypothesis; the screws are built here from axis/point/pitch,
independently of the loader.
"""
from __future__ import annotations

from fractions import Fraction as Fr

import flint
import numpy as np
import pytest
import sympy as sp
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import pinlocal
from pinlocal.expansion import expand, evaluate
from pinlocal.io.toml_model import mechanism_from_dict
from pinlocal.reference import (brute_force_series, engine_poly_dict, nested_bracket_screws,
                                product_series)
from pinlocal.rings import FPoly, NumericRing

# rational unit vectors: coordinate axes, (3,4,0)/5 and Pythagorean quadruples (1,2,2)/3, (2,3,6)/7, ...
_BASE = [(1, 0, 0, 1), (0, 1, 0, 1), (0, 0, 1, 1), (3, 4, 0, 5), (0, 5, 12, 13), (2, 1, 2, 3), (1, 2, 2, 3),
         (2, 3, 6, 7), (6, 2, 3, 7), (1, 4, 8, 9), (4, 4, 7, 9), (2, 6, 9, 11), (6, 6, 7, 11)]
UNIT_AXES = sorted({tuple(Fr(s0 * a, d) for s0, a in zip(signs, (a0, a1, a2)))
                    for a0, a1, a2, d in _BASE
                    for signs in [(1, 1, 1), (-1, 1, 1), (1, -1, 1), (1, 1, -1)]})

SETTINGS = dict(deadline=None, suppress_health_check=[HealthCheck.too_slow], derandomize=True)

rationals = st.fractions(min_value=-3, max_value=3, max_denominator=4)
axis_st = st.sampled_from(UNIT_AXES)
point_st = st.tuples(rationals, rationals, rationals)


def _cross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


@st.composite
def joint_st(draw):
    jtype = draw(st.sampled_from(["revolute", "revolute", "prismatic", "helical"]))
    e = list(draw(axis_st))
    if jtype == "prismatic":
        return {"type": jtype, "axis": e}, [Fr(0)] * 3 + e
    p = list(draw(point_st))
    m = _cross(p, e)
    if jtype == "revolute":
        return {"type": jtype, "axis": e, "point": p}, e + m
    h = draw(rationals)
    return {"type": jtype, "axis": e, "point": p, "pitch": h}, e + [m[i] + h * e[i] for i in range(3)]


@st.composite
def loop_st(draw, min_joints=3, max_joints=7):
    """(model dict, signed screws Z_j in loop order, loop order of joint indices)."""
    m = draw(st.integers(min_joints, max_joints))
    joints = [draw(joint_st()) for _ in range(m)]
    perm = draw(st.permutations(list(range(m))))
    signs = [draw(st.sampled_from([1, -1])) for _ in range(m)]

    def s(v):
        return str(v) if isinstance(v, Fr) else v
    data = {"joint": [], "loop": [{"name": "L", "joints": [("-" if sg < 0 else "") + f"j{i}"
                                                            for i, sg in zip(perm, signs)]}]}
    for i, (raw, _) in enumerate(joints):
        d = {"name": f"j{i}"}
        d.update({k: ([s(x) for x in v] if isinstance(v, list) else s(v)) for k, v in raw.items()})
        data["joint"].append(d)
    Z = [[sg * c for c in joints[i][1]] for i, sg in zip(perm, signs)]
    return data, Z, perm


def _mech(data):
    return mechanism_from_dict(data, source="<hypothesis>")


def _frac(q):
    return Fr(int(q.p), int(q.q))


def _dict_frac(d):
    return {e: _frac(v) for e, v in d.items()}


def _eval_dict(d, x):
    out = Fr(0)
    for e, v in d.items():
        t = Fr(v) if not isinstance(v, flint.fmpq) else _frac(v)
        for xi, a in zip(x, e):
            t *= xi ** a
        out += t
    return out


# ---------------------------------------------------------------- exact identities

@settings(max_examples=30, **SETTINGS)
@given(loop_st(), st.integers(1, 4))
def test_recursion_equals_nested_brackets_and_product_series(case, order):
    data, Z, perm = case
    mech = _mech(data)
    e = expand(mech, order, screw_order=order)
    assert e.exact
    ser = e.loops[0]
    nb = nested_bracket_screws(Z, order)
    for k in range(order + 1):
        for i in range(len(Z)):
            for c in range(6):
                assert _dict_frac(engine_poly_dict(e, 0, ser.dS[k][i][c])) == _dict_frac(nb[k][i][c]), (k, i, c)
    ps = product_series(Z, order)
    # f^-1 = exp(-x_m Z_m) ... exp(-x_1 Z_1): the product series of the reversed, negated screws
    inv = product_series([[-c for c in z] for z in reversed(Z)], order)
    m = len(Z)
    for k in range(1, order + 1):
        for r in range(3):
            for c in range(4):
                assert _dict_frac(engine_poly_dict(e, 0, ser.df[k][r][c])) == _dict_frac(ps[k][r][c]), (k, r, c)
                want_inv = {tuple(reversed(a)): v for a, v in inv[k][r][c].items()}
                assert _dict_frac(engine_poly_dict(e, 0, ser.dfinv[k][r][c])) == _dict_frac(want_inv)
        assert not ps[k][3][0] and not ps[k][3][3]   # bottom row of d^k f is zero
    assert m == len(ser.joints)


@settings(max_examples=15, **SETTINGS)
@given(loop_st(), st.integers(1, 4),
       st.lists(st.fractions(min_value=-2, max_value=2, max_denominator=5), min_size=7, max_size=7))
def test_recursion_equals_brute_force_series_at_rational_direction(case, order, xs):
    data, Z, perm = case
    x = xs[:len(Z)]
    e = expand(_mech(data), order)
    bf = brute_force_series(Z, order, x=[sp.Rational(v.numerator, v.denominator) for v in x])
    for k in range(1, order + 1):
        for r in range(3):
            for c in range(4):
                got = _eval_dict(engine_poly_dict(e, 0, e.loops[0].df[k][r][c]), x)
                assert got == Fr(str(bf[k][r, c])), (k, r, c)
        assert all(bf[k][3, c] == 0 for c in range(4))


@settings(max_examples=5, **SETTINGS)
@given(loop_st(3, 4), st.integers(1, 3))
def test_recursion_equals_symbolic_brute_force(case, order):
    data, Z, perm = case
    e = expand(_mech(data), order)
    bf = brute_force_series(Z, order)
    xs = sp.symbols(f"x1:{len(Z) + 1}")
    for k in range(1, order + 1):
        for r in range(3):
            for c in range(4):
                d = engine_poly_dict(e, 0, e.loops[0].df[k][r][c])
                got = sum((sp.Rational(int(v.p), int(v.q)) * sp.prod([x**a for x, a in zip(xs, m)])
                           for m, v in d.items()), sp.Integer(0))
                assert sp.expand(got - bf[k][r, c]) == 0


def test_brute_force_reproduces_known_closed_form():
    """Sanity of the reference itself: a pure rotation about z gives the Taylor terms of cos/sin."""
    bf = brute_force_series([[0, 0, 1, 0, 0, 0]], 4)
    x1 = sp.Symbol("x1")
    assert [bf[k][0, 0] for k in range(5)] == [1, 0, -x1**2, 0, x1**4]
    assert [bf[k][1, 0] for k in range(5)] == [0, x1, 0, -x1**3, 0]


def test_multi_loop_global_variables_double_watt():
    """Each loop of the double-Watt equals the product series of its signed screws, in global variables."""
    m = pinlocal.load(pinlocal.model_path("double_watt"))
    order = 4
    e = expand(m, order)
    for l, loop in enumerate(m.loops):
        Z = [[s * sp.Rational(c) for c in m.joints[j].screw] for j, s in zip(loop.joints, loop.signs)]
        ps = product_series(Z, order)
        for k in range(1, order + 1):
            for r in range(3):
                for c in range(4):
                    # global exponents: joints outside the loop must not occur (checked by engine_poly_dict)
                    assert _dict_frac(engine_poly_dict(e, l, e.loops[l].df[k][r][c])) == _dict_frac(ps[k][r][c])


def test_symbolic_parameter_kept_and_substitution_commutes():
    """Four-bar with symbolic L: substituting L = 3/2 after expanding = expanding the substituted model."""
    m = pinlocal.load(pinlocal.model_path("four_bar"))
    e = expand(m, 3)
    ms = m.substituted({"L": sp.Rational(3, 2)})
    es = expand(ms, 3)
    L = sp.Symbol("L")
    for k in range(1, 4):
        for r in range(3):
            for c in range(4):
                a = e.ring.sympy(e.loops[0].df[k][r][c]).subs(L, sp.Rational(3, 2))
                b = es.ring.sympy(es.loops[0].df[k][r][c])
                assert sp.expand(a - b) == 0


# ---------------------------------------------------------------- floating rings

@settings(max_examples=20, **SETTINGS)
@given(loop_st(), st.integers(1, 4), st.integers(0, 2**31 - 1))
def test_float_and_numeric_rings_agree_with_exact(case, order, seed):
    data, Z, perm = case
    mech = _mech(data)
    n = mech.n
    ex = expand(mech, order)
    fl = expand(mech, order, exact=False)
    assert not fl.exact
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1, 1, size=(5, n))
    num = evaluate(mech, X, order)                       # NumericRing
    joints = mech.loops[0].joints
    for k in range(1, order + 1):
        for r in range(3):
            for c in range(4):
                d_ex = engine_poly_dict(ex, 0, ex.loops[0].df[k][r][c])
                fp = fl.loops[0].df[k][r][c]
                # FloatPolyRing: loop-local coefficients equal the exact ones (floats)
                d_fl = engine_poly_dict(fl, 0, fp)
                scale = 1 + max([abs(float(v)) for v in d_ex.values()], default=0.0)
                keys = set(d_ex) | set(d_fl)
                for key in keys:
                    assert abs(float(d_ex.get(key, 0)) - d_fl.get(key, 0.0)) <= 1e-12 * scale
                # NumericRing values at X = exact polynomial at X (Taylor term = d^k f / k!)
                want = np.array([float(_eval_dict(d_ex, [Fr(v) for v in X[b, list(joints)]]))
                                 for b in range(len(X))])
                fact = float(np.prod(np.arange(1, k + 1)))
                assert np.allclose(num[:, 0, k - 1, r, c] * fact, want, rtol=1e-10, atol=1e-10 * scale)
                # FPoly embedding into global variables
                if isinstance(fp, FPoly):
                    g = fp.embed(joints, n)
                    assert g.m == n
                    assert np.allclose(g(X), fp(X[:, list(joints)]), rtol=1e-12, atol=1e-12 * scale)


def test_fpoly_embed_permutes_and_spreads_variables():
    """Hand example: p = 2 y1 + 3 y1 y2 in local variables (y1, y2) -> joints (3, 0) of n = 4."""
    p = FPoly(2, {1: np.array([2.0, 0.0]), 2: np.zeros(3)})
    p = p + 3 * FPoly.variable(2, 0) * FPoly.variable(2, 1)
    g = p.embed([3, 0], 4)
    terms = dict(g.terms())
    assert terms == {(0, 0, 0, 1): 2.0, (1, 0, 0, 1): 3.0}
    x = np.array([0.5, -1.0, 7.0, 2.0])
    assert g(x) == pytest.approx(2 * 2.0 + 3 * 2.0 * 0.5)


def test_numeric_ring_batches_match_single_directions():
    m = pinlocal.load(pinlocal.model_path("random_spatial_mixed"))
    X = np.random.default_rng(1).normal(size=(4, m.n))
    batch = evaluate(m, X, 3)
    for b in range(4):
        single = evaluate(m, X[b], 3)
        assert np.allclose(batch[b], single[0], rtol=1e-13, atol=1e-13)


def _random_float_loop(n, seed):
    rng = np.random.default_rng(seed)
    joints = []
    for i in range(n):
        e = rng.normal(size=3)
        e /= np.linalg.norm(e)
        joints.append({"name": f"j{i}", "type": "revolute", "axis": e.tolist(),
                       "point": rng.uniform(-1, 1, 3).tolist()})
    return {"joint": joints, "loop": [{"name": "L", "joints": [f"j{i}" for i in range(n)]}]}


def test_float_reference_matches_float_poly_ring_on_long_loop():
    data = _random_float_loop(12, 3)
    m = _mech(data)
    Y = m.screw_array()
    order = 3
    e = expand(m, order, screw_order=order)
    assert not e.exact
    nb = nested_bracket_screws(Y.tolist(), order, exact=False)
    ps = product_series(Y.tolist(), order, exact=False)
    for k in range(order + 1):
        for i in range(m.n):
            for c in range(6):
                a = engine_poly_dict(e, 0, e.loops[0].dS[k][i][c])
                b = nb[k][i][c]
                for key in set(a) | set(b):
                    assert a.get(key, 0.0) == pytest.approx(b.get(key, 0.0), abs=1e-10)
    for k in range(1, order + 1):
        for r in range(3):
            for c in range(4):
                a = engine_poly_dict(e, 0, e.loops[0].df[k][r][c])
                b = ps[k][r][c]
                for key in set(a) | set(b):
                    assert a.get(key, 0.0) == pytest.approx(b.get(key, 0.0), abs=1e-9)


@pytest.mark.parametrize("m,a,b", [(5, 2, 3), (26, 2, 3), (40, 1, 2)])
def test_fpoly_product_is_pointwise_product(m, a, b):
    """FPoly products (base codes for small m, colex ranking when those overflow int64) evaluate as
    the product of the factors' values."""
    rng = np.random.default_rng(m)
    from math import comb as _comb
    p = FPoly(m, {a: rng.normal(size=_comb(m + a - 1, a)), 0: np.array([0.5])})
    q = FPoly(m, {b: rng.normal(size=_comb(m + b - 1, b)), 1: rng.normal(size=m)})
    x = rng.uniform(-1, 1, size=(3, m))
    assert np.allclose((p * q)(x), p(x) * q(x), rtol=1e-10, atol=1e-10)
    # embedding into more variables keeps values
    joints = list(rng.permutation(m + 3)[:m])
    X = rng.uniform(-1, 1, size=(2, m + 3))
    assert np.allclose((p * q).embed(joints, m + 3)(X), (p * q)(X[:, joints]), rtol=1e-10, atol=1e-10)
