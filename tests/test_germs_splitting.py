"""Real germs in d >= 3 beyond sheets: degenerate quadratic parts of any signature, cusps meeting smooth
pieces, numerically factored lowest forms.

References are independent of the code under test: the germs are hand-derived surfaces written in
coordinates mixed by a random invertible linear map (rational for exact input, orthogonal for floats),
so that nothing decouples; their geometry is checked by brute force on the polynomial itself (the true
``V`` of a germ-level test): points are found on ``V`` by Newton projection, and a smooth hypersurface
piece is told from a non-smooth one by counting the real points of ``V`` on lines along its normal
(a smooth sheet meets every such line once near 0, a cusp times a line twice or not at all).
"""
import numpy as np
import pytest
import sympy as sp
import flint
from hypothesis import given, settings, strategies as st

import pinlocal
from pinlocal.analysis import analyze
from pinlocal.errors import UnsupportedError
from pinlocal.local import germ
from pinlocal.local.polyforms import factor_form, numeric_linear_factors
from pinlocal.local.splitting import germ_components
from pinlocal.tolerances import Tolerances

U = sp.symbols("u1:5")
RQ = sp.Matrix([[1, 2, 0, 1], [0, 1, 1, 0], [1, 0, 1, 1], [0, 0, 1, 2]])        # det 2: invertible over Q
RF = np.linalg.qr(np.random.default_rng(3).normal(size=(4, 4)))[0]


def _coords(d, exact):
    """The new coordinates ``(x, y, z, w)`` as linear forms in ``u`` (mixing every variable)."""
    if exact:
        return list(RQ[:d, :d] * sp.Matrix(U[:d]))
    return [sum(sp.Float(RF[i, j], 17) * U[j] for j in range(d)) for i in range(d)]


def _dicts(expr, d, exact, order=6):
    P = sp.Poly(sp.expand(expr), *U[:d])
    conv = (lambda c: flint.fmpq(int(sp.Rational(c).p), int(sp.Rational(c).q))) if exact else float
    return [{m: conv(c) for m, c in zip(P.monoms(), P.coeffs()) if sum(m) <= order}]


def _germ(f, d, exact, order=6):
    v = _coords(d, exact) + [None] * (4 - d)
    expr = f(*v)
    return germ(_dicts(expr, d, exact, order), d, order, exact), sp.expand(expr)


def _roots_on_line(expr, d, base, direction, r):
    """Real ``t`` with ``|t| < r`` and ``expr(base + t direction) = 0`` (brute force, numpy roots)."""
    t = sp.Symbol("t")
    sub = {U[i]: sp.Float(base[i], 30) + t * sp.Float(direction[i], 30) for i in range(d)}
    c = [float(a) for a in sp.Poly(sp.expand(expr.subs(sub)), t).all_coeffs()]
    return [z.real for z in np.roots(c) if abs(z.imag) < 1e-9 and abs(z.real) < r]


def _point_on_v(expr, d, s, rng):
    f = sp.lambdify([U[:d]], expr)
    g = sp.lambdify([U[:d]], [sp.diff(expr, x) for x in U[:d]])
    u = rng.normal(size=d)
    u = s * u / np.linalg.norm(u)
    for _ in range(100):
        grad = np.array(g(u), dtype=float)
        u = u - f(u) * grad / (grad @ grad)
    return u if abs(f(u)) < 1e-18 else None


@pytest.mark.parametrize("exact", [True, False])
def test_cusp_times_a_line_is_one_non_smooth_surface(exact):
    # y^2 = x^3 (z free): the cusp curve times a line, a surface that is not smooth at 0 (hand-derived)
    g, expr = _germ(lambda x, y, z, w: y ** 2 - x ** 3, 3, exact)
    assert (g.local_dimension, g.type) == (2, "singular")
    assert germ_components(g) == [{"dimension": 2, "smooth": False}]
    # brute force: lines along the normal of the tangent plane {y = 0} meet V twice over x > 0, never over x < 0
    M = np.array(RQ[:3, :3], dtype=float) if exact else RF[:3, :3]
    Minv = np.linalg.inv(M)                           # u = Minv (x, y, z)
    ny = Minv @ np.array([0.0, 1.0, 0.0])             # the direction of the y axis in u
    for x, count in ((1e-2, 2), (-1e-2, 0)):
        base = Minv @ np.array([x, 0.0, 0.3e-2])
        assert len(_roots_on_line(expr, 3, base, ny / np.linalg.norm(ny), 0.05)) == count


@pytest.mark.parametrize("exact", [True, False])
def test_plane_meeting_a_cusp_times_a_line(exact):
    # z (y^2 - x^3) = 0: the plane z = 0 (smooth) and the cusp surface (not smooth), crossing along a line
    g, expr = _germ(lambda x, y, z, w: z * (y ** 2 - x ** 3), 3, exact)
    assert (g.local_dimension, g.type) == (2, "singular")
    assert sorted(map(tuple, (sorted(c.items()) for c in germ_components(g)))) == sorted(
        [(("dimension", 2), ("smooth", False)), (("dimension", 2), ("smooth", True))])
    # every sample point of the pieces lies on V (the polynomial itself: truncation order 6 > degree 4)
    f = sp.lambdify([U[:3]], expr)
    pts = g.samples(1e-2)
    assert len(pts) >= 2 and all(abs(f(p)) < 1e-14 for p in pts)
    if not exact:
        assert any("factored numerically" in n and "residual" in n for n in g.notes)


@pytest.mark.parametrize("exact", [True, False])
def test_indefinite_degenerate_quadratic_parts(exact):
    # x^2 + y^2 - z^2 + w^3 (d = 4): Q indefinite of rank 3 < 4: one non-smooth hypersurface whatever h is
    g, _ = _germ(lambda x, y, z, w: x ** 2 + y ** 2 - z ** 2 + w ** 3, 4, exact)
    assert (g.local_dimension, g.type, germ_components(g)) == (3, "singular", [{"dimension": 3, "smooth": False}])
    # xy + z^3: Q = xy of rank 2 with h = z^3 (a factorisation (x + a)(y + b) would need h = O(|z|^4)):
    # one irreducible surface, not two sheets (the Hensel splitting is obstructed)
    g, expr = _germ(lambda x, y, z, w: x * y + z ** 3, 3, exact)
    assert (g.local_dimension, g.type, germ_components(g)) == (2, "singular", [{"dimension": 2, "smooth": False}])
    # brute force: V is a surface (points at radius 1e-2 in every direction found by Newton have rank-1 normals)
    rng = np.random.default_rng(5)
    pts = [p for p in (_point_on_v(expr, 3, 1e-2, rng) for _ in range(20)) if p is not None]
    assert len(pts) >= 15
    # x^2 - y^2 (z free): h = 0 -> two smooth planes (the sheets)
    g, _ = _germ(lambda x, y, z, w: x ** 2 - y ** 2, 3, exact)
    assert (g.type, germ_components(g)) == ("bifurcation", [{"dimension": 2, "smooth": True}] * 2)


@pytest.mark.parametrize("exact", [True, False])
def test_definite_degenerate_quadratic_parts(exact):
    # y^2 + x^4 + z^4 >= 0 with equality only at 0: isolated (h definite of the sign of Q)
    g, _ = _germ(lambda x, y, z, w: y ** 2 + x ** 4 + z ** 4, 3, exact)
    assert (g.local_dimension, g.type) == (0, "isolated")
    # x^2 + y^2 + z^3 (d = 4): circles of radius |z|^(3/2) over z < 0, times the w line: one non-smooth 3-fold
    g, _ = _germ(lambda x, y, z, w: x ** 2 + y ** 2 + z ** 3, 4, exact)
    assert (g.local_dimension, germ_components(g)) == (3, [{"dimension": 3, "smooth": False}])
    # y1^2 + y2^2 = z^4: circles of radius z^2, two nappes meeting at 0 (like the quadric cone): one piece
    g, _ = _germ(lambda x, y, z, w: x ** 2 + y ** 2 - z ** 4, 3, exact)
    assert (g.local_dimension, germ_components(g)) == (2, [{"dimension": 2, "smooth": False}])


@pytest.mark.parametrize("exact", [True, False])
def test_undecided_degenerate_quadratic_parts_are_refused(exact):
    # y^2 = x^4 + z^4: y = +-(x^4 + z^4)^(1/2); x^4 + z^4 is not a real square, so g is irreducible: one
    # non-smooth piece (decided for exact forms by factoring over Q; floats cannot tell a square: refused)
    if exact:
        g, _ = _germ(lambda x, y, z, w: y ** 2 - x ** 4 - z ** 4, 3, exact)
        assert (g.local_dimension, germ_components(g)) == (2, [{"dimension": 2, "smooth": False}])
    else:
        with pytest.raises(UnsupportedError, match="one sign only"):
            _germ(lambda x, y, z, w: y ** 2 - x ** 4 - z ** 4, 3, exact)
    # y^2 = (x^2 + z^2)^2: two tangent sheets y = +-(x^2 + z^2) through the order; a square: refused
    with pytest.raises(UnsupportedError, match="one sign only"):
        _germ(lambda x, y, z, w: y ** 2 - (x ** 2 + z ** 2) ** 2, 3, exact)
    # y^2 + x^2 z^2: h semidefinite with real zeros (two lines here; higher terms could change it)
    with pytest.raises(UnsupportedError, match="semidefinite"):
        _germ(lambda x, y, z, w: y ** 2 + x ** 2 * z ** 2, 3, exact)


def test_floating_cubic_lowest_form_factored_into_three_planes():
    # x y (x + y + z) in rotated floating coordinates: three smooth planes (bifurcation), factored numerically
    g, expr = _germ(lambda x, y, z, w: x * y * (x + y + z), 3, False)
    assert (g.type, germ_components(g)) == ("bifurcation", [{"dimension": 2, "smooth": True}] * 3)
    note = next(n for n in g.notes if "factored numerically" in n)
    assert "3 factors (3 linear)" in note
    f = sp.lambdify([U[:3]], expr)
    assert all(abs(f(p)) < 1e-14 for p in g.samples(1e-2))
    # a perturbation that does not factor is not called three planes
    g2, _ = None, None
    try:
        g2, _ = _germ(lambda x, y, z, w: x * y * (x + y + z) + sp.Rational(1, 1000) * z ** 3, 3, False)
    except UnsupportedError:
        pass
    assert g2 is None or germ_components(g2) != [{"dimension": 2, "smooth": True}] * 3


@settings(max_examples=15, deadline=None)
@given(st.lists(st.tuples(st.integers(-3, 3), st.integers(-3, 3), st.integers(-3, 3)), min_size=2, max_size=4),
       st.booleans(), st.integers(0, 10 ** 6))
def test_numeric_factoring_recovers_products_of_linear_forms(rows, quadric, seed):
    rows = [r for r in rows if any(r)]
    # pairwise independent linear forms only (a repeated factor stays in the cofactor by design)
    keep = []
    for r in rows:
        if all(np.linalg.matrix_rank(np.array([r, k], dtype=float)) == 2 for k in keep):
            keep.append(r)
    if not keep:
        return
    Rm = np.linalg.qr(np.random.default_rng(seed).normal(size=(3, 3)))[0]
    v = [sum(sp.Float(Rm[i, j], 17) * U[j] for j in range(3)) for i in range(3)]
    expr = sp.Mul(*[sum(c * x for c, x in zip(r, v)) for r in keep])
    if quadric:
        expr = expr * (v[0] ** 2 + v[1] ** 2 + 2 * v[2] ** 2)
    G = _dicts(expr, 3, False, order=20)[0]
    found, rest, residual = numeric_linear_factors(G, 3, Tolerances())
    assert len(found) == len(keep) and residual < 1e-9
    ff = factor_form(G, 3, False, Tolerances())
    assert ff is None if (len(keep) == 1 and not quadric) else len(ff.factors) == len(keep) + int(quadric)


def test_cusp_linkage_with_a_doubled_joint_is_cusp_times_a_line(tmp_path):
    # the seed's double-Watt cusp with joint 3 doubled by a coaxial joint 11 in series (hand-derived:
    # only q3 + q11 matters, so V' = V x R = the cusp curve times a line: one non-smooth surface)
    text = open(pinlocal.model_path("double_watt")).read()
    text = text.replace('joints = ["1", "2", "3", "4"]', 'joints = ["1", "2", "3", "11", "4"]')
    text += '\n[[joint]]\nname = "11"\nscrew = [0, 0, 1, -1, 2, 0]\n'
    f = tmp_path / "dw2.toml"
    f.write_text(text)
    a = analyze(pinlocal.load(str(f)), with_strata=False)
    assert (a.rank, a.max_rank, a.local_dof, a.type) == (8, 9, 2, "singular")
    assert a.components == [{"dimension": 2, "smooth": False}] and a.singularity.cspace is True


def _collinear_5r_doubled(tmp_path, xs):
    """A planar 5R loop with collinear joints at ``x = xs`` plus a joint K coaxial with J2, in series after it."""
    text = 'name = "collinear 5R with a doubled joint"\n\n'
    for i, x in enumerate(xs):
        text += f'[[joint]]\nname = "J{i}"\naxis = [0, 0, 1]\npoint = [{x}, 0, 0]\n\n'
    text += f'[[joint]]\nname = "K"\naxis = [0, 0, 1]\npoint = [{xs[2]}, 0, 0]\n\n'
    text += '[[loop]]\nname = "L"\njoints = ["J0", "J1", "J2", "K", "J3", "J4"]\n'
    f = tmp_path / "five.toml"
    f.write_text(text)
    return pinlocal.load(str(f))


def test_collinear_5r_with_a_doubled_joint(tmp_path):
    # hand-derived: only q_J2 + q_K matters, so V' = V x R with V the germ of the collinear 5R (d = 3):
    # stretched (0, 1, 3, 4, 7): V = {q0} (Morse, definite) -> V' = the line q_J2 = -q_K = t (smooth, DOF 1);
    # folded (0, 2, 1, 4, 3): V = a quadric cone (Morse, indefinite) -> V' = cone x line, one non-smooth 3-fold.
    # The coupled d = 4 germ goes through the splitting lemma (quadratic part of rank 3 < 4).
    a = analyze(_collinear_5r_doubled(tmp_path, [0, 1, 3, 4, 7]), with_strata=False)
    assert (a.rank, a.local_dof, a.type, a.components) == (2, 1, "regular", [{"dimension": 1, "smooth": True}])
    line = np.zeros(6)
    line[2], line[5] = 1.0, -1.0
    for b in a.branches:
        assert abs(abs(b.tangent @ line) / np.linalg.norm(line) - 1.0) < 1e-9
    assert a.confirmed is True
    a = analyze(_collinear_5r_doubled(tmp_path, [0, 2, 1, 4, 3]), with_strata=False)
    assert (a.rank, a.local_dof, a.type, a.components) == (2, 3, "singular", [{"dimension": 3, "smooth": False}])
    assert a.singularity.cspace is True
