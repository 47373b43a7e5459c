"""Real germs and the reduction, against hand-derived answers and the true constraints.

Hand-made germs: the expected real pictures are classical plane curves (y^2 = x^3 cusp, y^2 = x^2
two lines, x^2 + y^2 = 0 a point, y^2 = x^4 two tangent smooth parabolas, ...).  The reduction
is checked against the TRUE loop closures (closed-form exponentials, scipy's matrix log), not
against the engine.
"""
import flint
import numpy as np
import pytest
import scipy.linalg as sla

import pinlocal
from pinlocal.errors import UnsupportedError
from pinlocal.local import germ, reduce
from pinlocal.rings import ExactRing
from pinlocal.screws import vee


def _rays(g):
    return sorted(tuple(np.round(h.tangent, 7)) for h in g.half_branches)


@pytest.mark.parametrize("exact", [True, False])
def test_cusp(exact):
    g = germ([{(0, 2): 1, (3, 0): -1}], 2, 8, exact=exact)     # y^2 = x^3
    assert (g.local_dimension, g.type) == (1, "cusp")
    assert _rays(g) == [(1.0, 0.0), (1.0, 0.0)]
    assert not any(h.smooth for h in g.half_branches)
    assert (g.cone_order, g.cone_dimension) == (3, 0)          # third-order rigid


@pytest.mark.parametrize("exact", [True, False])
def test_two_lines(exact):
    g = germ([{(0, 2): 1, (2, 0): -1}], 2, 8, exact=exact)     # y^2 = x^2
    assert (g.local_dimension, g.type) == (1, "bifurcation")
    r = 1 / np.sqrt(2)
    assert _rays(g) == sorted(tuple(np.round(v, 7)) for v in [(r, r), (r, -r), (-r, r), (-r, -r)])
    assert (g.cone_order, g.cone_dimension) == (2, 1)


@pytest.mark.parametrize("exact", [True, False])
@pytest.mark.parametrize("eq", [{(0, 2): 1, (2, 0): 1}, {(2, 0): 1, (0, 4): 1}, {(0, 2): 1, (4, 0): 1, (3, 1): 1}])
def test_complex_only_germs_are_isolated(exact, eq):
    # x^2 + y^2, x^2 + y^4, y^2 + x^3 y + x^4 (discriminant < 0): real point only
    g = germ([eq], 2, 8, exact=exact)
    assert (g.local_dimension, g.type, g.half_branches) == (0, "isolated", [])
    assert g.cone_dimension == 0


@pytest.mark.parametrize("exact", [True, False])
@pytest.mark.parametrize("eq", [{(0, 2): 1, (4, 0): -1},                       # y^2 - x^4
                                {(0, 2): 1, (4, 0): -1, (5, 0): 1, (3, 1): 2}])  # (y-x^2)(y+x^2)+...
def test_tangent_smooth_branches(exact, eq):
    g = germ([eq], 2, 10, exact=exact)
    assert (g.local_dimension, g.type) == (1, "bifurcation")
    assert _rays(g) == [(-1.0, 0.0), (-1.0, 0.0), (1.0, 0.0), (1.0, 0.0)]
    assert all(h.smooth for h in g.half_branches)
    assert g.cone_dimension == 1


@pytest.mark.parametrize("exact", [True, False])
def test_odd_ramification_is_not_smooth(exact):
    g = germ([{(0, 3): 1, (4, 0): -1}], 2, 10, exact=exact)    # y^3 = x^4: C^1, not analytic
    assert g.type == "cusp"
    assert _rays(g) == [(-1.0, 0.0), (1.0, 0.0)]
    assert [h.ramification for h in g.half_branches] == [3, 3]


def test_cusp_and_line_is_singular():
    # (y^2 - x^3)(y - x) = y^3 - x y^2 - x^3 y + x^4
    g = germ([{(0, 3): 1, (1, 2): -1, (3, 1): -1, (4, 0): 1}], 2, 10, exact=True)
    assert g.type == "singular" and g.local_dimension == 1 and len(g.half_branches) == 4


def test_several_equations_common_line():
    # y(y - x) = 0 and y(y + x) = 0 share only the line y = 0 (each alone is two lines)
    g = germ([{(0, 2): 1, (1, 1): -1}, {(0, 2): 1, (1, 1): 1}], 2, 6, exact=True)
    assert (g.local_dimension, g.type) == (1, "regular")
    assert _rays(g) == [(-1.0, 0.0), (1.0, 0.0)]


def test_linear_equation_is_eliminated():
    # d = 3: z + x^2 = 0 (solved for z) and y^2 - x^3 = 0: a cusp in space with ray (1, 0, 0)
    g = germ([{(0, 0, 1): 1, (2, 0, 0): 1}, {(0, 2, 0): 1, (3, 0, 0): -1}], 3, 8, exact=True)
    assert g.type == "cusp"
    assert _rays(g) == [(1.0, 0.0, 0.0), (1.0, 0.0, 0.0)]
    pt = g.half_branches[0].point(1e-2)
    assert abs(pt[2] + pt[0] ** 2) < 1e-10 and abs(pt[1] ** 2 - pt[0] ** 3) < 1e-12


def test_one_variable_and_vanishing():
    assert germ([{(2,): 3}], 1, 5, exact=True).type == "isolated"           # flat-triangle-like u^2
    g = germ([], 2, 5, exact=True)
    assert (g.local_dimension, g.type) == (2, "regular")


def test_undetermined_multiple_component_raises():
    # y^2 to every order: a double line; a truncation cannot tell y^2 from y^2 - x^(2k)
    with pytest.raises(UnsupportedError):
        germ([{(0, 2): 1}], 2, 6, exact=True)


# ------------------------------------------------------------------ reduction vs the true constraints

def _true_xi(mech, x):
    out = []
    for l in range(mech.gamma):
        f = mech.loop_transform(l, x)
        out.extend(vee(np.real(sla.logm(f))))
    return np.array(out)


@pytest.mark.parametrize("name", ["double_watt", "bennett", "random_spatial_7r", "parallelogram_flat"])
def test_reduction_solves_the_true_constraints(name):
    m = pinlocal.load(pinlocal.model_path(name))
    m = m.substituted() if m.parameters else m
    K = 5
    red = reduce(m, K)
    rng = np.random.default_rng(0)
    a = rng.normal(size=red.d)
    a /= np.linalg.norm(a)
    errs = []
    for s in (1e-2, 5e-3):
        u = s * a
        x = red.x_at(u)
        xi = _true_xi(m, x)
        chosen = np.abs(xi[list(red.rows)]).max()
        g_num = np.array([float(_eval(p, u, red.d)) for p in red.g])
        rest = xi[list(red.g_rows)] if red.g else np.zeros(0)
        others = [i for i in range(len(xi)) if i not in red.rows and i not in red.g_rows]
        errs.append(max(chosen, np.abs(rest - g_num).max() if red.g else 0.0,
                        np.abs(xi[others]).max() if others else 0.0))
    # error O(s^(K+1)): halving s divides it by about 2^6
    assert errs[1] < 1e-7
    assert errs[1] < errs[0] / 30 or errs[1] < 1e-13


def _eval(p, u, d):
    if isinstance(p, flint.fmpq_mpoly):
        return sum(float(c) * np.prod([u[i] ** int(e) for i, e in enumerate(m)]) for m, c in p.terms())
    return p(np.asarray(u))


def test_compose_matches_numeric_substitution():
    m = pinlocal.load(pinlocal.model_path("double_watt"))
    red = reduce(m, 4)
    ring = ExactRing(m.n)
    x = ring.variables(range(m.n))
    p = x[0] * x[4] - x[2] ** 2 + x[9] ** 3 * 7
    c = red.compose(p)
    u = np.array([3e-4, -2e-4])        # truncation error O(|u|^5) is below 1e-14 here
    xv = red.x_at(u)
    want = xv[0] * xv[4] - xv[2] ** 2 + 7 * xv[9] ** 3
    assert abs(_eval(c, u, 2) - want) < 1e-14 and abs(want) > 1e-9


def test_three_unknowns_isolated_certificate():
    # x^2 + y^2 + z^2 = 0: only the origin; K^2 = {0}
    g = germ([{(2, 0, 0): 1, (0, 2, 0): 1, (0, 0, 2): 1}], 3, 5, exact=True)
    assert (g.local_dimension, g.type, g.cone_order) == (0, "isolated", 2)
    # x^2 + y^2 = 0 and z^3 + xyz = 0: the quadrics alone vanish on the z axis, the cubic's form does not
    g = germ([{(2, 0, 0): 1, (0, 2, 0): 1}, {(0, 0, 3): 1, (1, 1, 1): 1}], 3, 5, exact=True)
    assert (g.local_dimension, g.type, g.cone_order) == (0, "isolated", 3)


def test_three_unknowns_undecided_raises():
    # y^2 + x^2 z^2 = 0: the splitting lemma leaves h = x^2 z^2, semidefinite with real zeros (the set is
    # two lines here, but higher terms of h could change that): refused, not guessed
    with pytest.raises(UnsupportedError):
        germ([{(0, 2, 0): 1, (2, 0, 2): 1}], 3, 5, exact=True)
    # xy + z^3 = 0: the cubic obstructs the splitting into two planes; xy = -z^3 is one singular surface
    g = germ([{(1, 1, 0): 1, (0, 0, 3): 1}], 3, 5, exact=True)
    assert (g.local_dimension, g.type) == (2, "singular")


def test_three_unknowns_two_planes():
    # x^2 = y^2 in R^3 (z free): the planes x = y and x = -y, two smooth surfaces crossing (hand-derived)
    from pinlocal.local.splitting import germ_components
    g = germ([{(2, 0, 0): 1, (0, 2, 0): -1}], 3, 5, exact=True)
    assert (g.type, g.local_dimension) == ("bifurcation", 2)
    assert germ_components(g) == [{"dimension": 2, "smooth": True}] * 2


def test_three_unknowns_smooth_curves():
    # x^2 = y^2 = z^2: the four lines (+-1, +-1, 1) through 0 (hand-derived), each smooth
    g = germ([{(2, 0, 0): 1, (0, 2, 0): -1}, {(0, 0, 2): 1, (2, 0, 0): -1}], 3, 6, exact=True)
    assert (g.type, g.local_dimension, len(g.half_branches)) == ("bifurcation", 1, 8)
    r = 1 / np.sqrt(3)
    assert all(np.allclose(np.abs(h.tangent), r) for h in g.half_branches)
    # xy = xz = y^2 + z^2 = 0 is exactly the x axis: one smooth curve
    g = germ([{(1, 1, 0): 1}, {(1, 0, 1): 1}, {(0, 2, 0): 1, (0, 0, 2): 1}], 3, 6, exact=True)
    assert g.type == "regular" and _rays(g) == [(-1.0, 0.0, 0.0), (1.0, 0.0, 0.0)]
    # ... and adding x^4 to the last equation leaves only the origin (contact 4 along the x axis)
    g = germ([{(1, 1, 0): 1}, {(1, 0, 1): 1}, {(0, 2, 0): 1, (0, 0, 2): 1, (4, 0, 0): 1}], 3, 6, exact=True)
    assert (g.type, g.cone_order) == ("isolated", 4)
    # a perturbed version of the four lines: points of the series satisfy the equations
    eqs = [{(2, 0, 0): 1, (0, 2, 0): -1, (0, 0, 3): 1}, {(0, 0, 2): 1, (2, 0, 0): -1, (1, 1, 1): 1}]
    g = germ(eqs, 3, 8, exact=True)
    assert g.type == "bifurcation" and len(g.half_branches) == 8
    for h in g.half_branches:
        x, y, z = h.point(1e-2)
        assert abs(x * x - y * y + z ** 3) < 1e-16 and abs(z * z - x * x + x * y * z) < 1e-16


def test_double_lines_resolved_by_a_combination():
    # y^2 = 0 and x^2 = 0: each alone is an undetermined double line, together only the origin
    g = germ([{(0, 2): 1}, {(2, 0): 1}], 2, 6, exact=True)
    assert (g.type, g.local_dimension) == ("isolated", 0)
    # y^2 = 0 and x y = 0: the x axis
    g = germ([{(0, 2): 1}, {(1, 1): 1}], 2, 6, exact=True)
    assert g.type == "regular" and _rays(g) == [(-1.0, 0.0), (1.0, 0.0)]
