"""The speed-ups of the algebra give the same answers as the direct computations they replace.

* the truncated product of the exact series ring (homogeneous parts, only degrees ``<= K``
  formed) equals the full product reduced mod ``t^(K+1)``;
* Newton's method of the exact Lyapunov-Schmidt reduction gives the same ``x(u)`` and
  bifurcation equations as the chord iteration (one degree per engine run), on random small
  planar and spatial loops, also when continuing a lower-order reduction;
* the Schur complement in ``u`` formed from the engine run on ``x(u)`` equals the ``x``-series
  Schur complement composed with ``x(u)``.

(The engine itself is checked against brute-force sympy series in tests/test_engine.py.)
"""
from __future__ import annotations

from fractions import Fraction

import flint
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

import pinlocal
from pinlocal.local import reduction as red_mod
from pinlocal.local import reduce
from pinlocal.rings.series import QS, QSeriesRing, _truncated_product
from pinlocal.strata import schur_complement, schur_in_u

SETTINGS = settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@st.composite
def series_pair(draw):
    d = draw(st.integers(1, 4))
    K = draw(st.integers(1, 5))
    R = QSeriesRing(d, K)

    def one():
        terms = {}
        for _ in range(draw(st.integers(0, 12))):
            e = [draw(st.integers(0, K)) for _ in range(d)]
            k = sum(e)
            if k > K:
                continue
            terms[(k,) + tuple(e)] = flint.fmpq(draw(st.integers(-9, 9)), draw(st.integers(1, 5)))
        return QS(R, R.ctx.from_dict(terms) if terms else R.ctx.constant(0))
    return R, one(), one()


@SETTINGS
@given(series_pair())
def test_truncated_product_is_the_full_product_truncated(case):
    R, a, b = case
    full = (a.p * b.p) % R.T
    assert _truncated_product(a, b).p == full
    prod = a * b                      # the ring's own product, whichever way it goes for this d
    assert (prod.p if isinstance(prod, QS) else R.ctx.constant(prod)) == full
    # the parts the product carries are the homogeneous parts of its polynomial
    got = _truncated_product(a, b)
    assert sum((v for v in got.parts().values()), R.ctx.constant(0)) == got.p
    assert all(all(m[0] == k for m in v.monoms()) for k, v in got.parts().items())


def _planar_toml(points, loops):
    lines = ['name = "random planar"', ""]
    for i, (x, y) in enumerate(points):
        lines += ["[[joint]]", f'name = "{i + 1}"', f'screw = [0, 0, 1, "{y}", "{-x}", 0]']
    for l, js in enumerate(loops):
        lines += ["[[loop]]", f'name = "f{l + 1}"', "joints = [" + ", ".join(f'"{j}"' for j in js) + "]"]
    return "\n".join(lines) + "\n"


def _spatial_toml(screws):
    lines = ['name = "random spatial"', ""]
    for i, z in enumerate(screws):
        lines += ["[[joint]]", f'name = "{i + 1}"', "screw = [" + ", ".join(f'"{v}"' for v in z) + "]"]
    lines += ["[[loop]]", 'name = "f1"', "joints = [" + ", ".join(f'"{i + 1}"' for i in range(len(screws))) + "]"]
    return "\n".join(lines) + "\n"


small = st.integers(-2, 2)


AXES = [(1, 0, 0), (0, 1, 0), (0, 0, 1), (-1, 0, 0), (0, -1, 0), (0, 0, -1)]


@st.composite
def small_model(draw):
    n = draw(st.integers(4, 6))
    if draw(st.integers(0, 3)):
        # all joints on one line (a flat linkage) is singular; otherwise mostly two lines
        flat = draw(st.booleans())
        pts = [(Fraction(draw(small), draw(st.integers(1, 2))),
                Fraction(0 if flat else draw(st.sampled_from([0, 0, 1, -1])))) for _ in range(n)]
        loops = [[str(i + 1) for i in range(n)]]
        if n >= 5 and draw(st.booleans()):
            loops.append(["1", "2", "-" + str(n - 1), "-" + str(n)])
        return _planar_toml(pts, loops)
    screws = []
    for _ in range(n):          # revolute joints on coordinate axes through small integer points
        w = draw(st.sampled_from(AXES))
        p = [draw(small) for _ in range(3)]
        v = [p[1] * w[2] - p[2] * w[1], p[2] * w[0] - p[0] * w[2], p[0] * w[1] - p[1] * w[0]]
        screws.append(list(w) + v)
    return _spatial_toml(screws)


def _load(tmp_path, text):
    p = tmp_path / "m.toml"
    p.write_text(text)
    try:
        return pinlocal.load(str(p))
    except pinlocal.ModelError:
        return None


def _chord(mech, qv, P, xs, Rfull, j_start, order):
    return red_mod._chord_iteration(mech, qv, P, xs, Rfull, j_start, order, True, {})


def _same(a, b):
    return ([str(x) for x in a.x_of_u] == [str(x) for x in b.x_of_u]
            and [str(x) for x in a.g] == [str(x) for x in b.g] and a.g_rows == b.g_rows)


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                  HealthCheck.function_scoped_fixture])
@given(small_model(), st.integers(2, 5))
def test_newton_reduction_equals_chord_iteration(tmp_path, text, order):
    m = _load(tmp_path, text)
    if m is None or not m.exact:
        return
    newton = reduce(m, order)
    cont = reduce(m, order + 2, previous=newton)
    mp = pytest.MonkeyPatch()
    try:
        mp.setattr(red_mod, "_newton_iteration", _chord)
        chord = reduce(m, order)
        chord2 = reduce(m, order + 2)
    finally:
        mp.undo()
    assert _same(newton, chord)
    assert _same(cont, chord2)


@pytest.mark.parametrize("name", ["double_watt", "four_bar", "flat_triangle", "double_parallelogram"])
def test_schur_in_u_is_the_composed_x_schur_complement(name):
    m = pinlocal.load(pinlocal.model_path(name))
    red = reduce(m.substituted() if m.parameters else m, 4)
    S_u, rows, cols, r = schur_in_u(red, red.tol)
    sx = schur_complement(red.mechanism, 4)
    assert (rows, cols, r) == (sx.S_rows, sx.S_cols, sx.rank)
    for i in range(len(rows)):
        for j in range(len(cols)):
            assert S_u[i][j] == red.compose(sx.S[i][j])

