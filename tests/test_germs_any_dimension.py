"""Germs with three or more kernel coordinates: products, smooth sheets, Morse; the delta robot.

References are independent of the germ code: the hand-derived geometry of flat parallelograms
(each has a parallelogram and an anti-parallelogram mode, two smooth curves crossing at the flat
configuration), and points of the TRUE c-space: random small displacements are Newton-projected
onto ``f_l(q) = I`` and the tangent spaces ``ker J`` at the projected points are clustered; a
union of ``N`` smooth ``k``-dimensional sheets through ``q0`` gives exactly ``N`` limit tangent
spaces of dimension ``k``.
"""
import os

import numpy as np
import pytest

import pinlocal
from pinlocal.analysis import Singularity, analyze
from pinlocal.report import analysis_json
from pinlocal.errors import UnsupportedError
from pinlocal.local import germ, reduce
from pinlocal.local.splitting import germ_components, hensel_factors
from pinlocal.motions import LoopClosure, correct
from pinlocal.tolerances import Tolerances

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
# ../shared beside the checkout, or two levels up beside a worktree directory (as tests/conftest.py)
DELTA = next((p for p in (os.path.join(os.path.dirname(r), "shared", "corpus", "example-parallel-robots",
                                       "robot_delta", "robot.urdf") for r in (ROOT, os.path.dirname(ROOT)))
              if os.path.exists(p)), "")


def _joint(nm, x, y):
    return f'[[joint]]\nname = "{nm}"\naxis = [0, 0, 1]\npoint = [{x}, {y}, 0]\n\n'


def _model(tmp_path, name, joints, loops):
    text = f'name = "{name}"\n\n' + "".join(_joint(*j) for j in joints)
    for i, lp in enumerate(loops):
        text += f'[[loop]]\nname = "L{i + 1}"\njoints = [' + ", ".join(f'"{j}"' for j in lp) + "]\n\n"
    f = tmp_path / (name.replace(" ", "_") + ".toml")
    f.write_text(text)
    return pinlocal.load(str(f))


def _parallelograms(tmp_path, k, a=2, b=3):
    """k flat parallelograms on parallel lines, sharing no joints (A=(0,y), B=(a,y), C=(a-b,y), D=(-b,y))."""
    joints, loops = [], []
    for i in range(k):
        y = 2 * i
        joints += [(f"A{i}", 0, y), (f"B{i}", a, y), (f"C{i}", a - b, y), (f"D{i}", -b, y)]
        loops.append([f"A{i}", f"B{i}", f"C{i}", f"D{i}"])
    return _model(tmp_path, f"{k} flat parallelograms", joints, loops)


def _tangent_spaces(mech, q0, dim, samples=40, s=1e-3, seed=0):
    """Distinct limit tangent spaces (projectors) of the TRUE V near q0 (module docstring)."""
    system = LoopClosure.at(mech, q0)
    rng = np.random.default_rng(seed)
    spaces = []
    for _ in range(samples):
        x0 = rng.normal(size=mech.n)
        # a tight residual: near the crossing a loose one leaves points sqrt(residual) off V
        xc, _, ok = correct(system, s * x0 / np.linalg.norm(x0), tol=1e-15)
        if not ok or np.linalg.norm(xc) < 1e-3 * s:
            continue
        _, sv, Vt = np.linalg.svd(mech.jacobian(system.q0 + xc))
        r = int(np.sum(sv > 1e-9 * sv[0]))
        assert mech.n - r == dim                      # a smooth point of V of the expected dimension
        P = Vt[r:].T @ Vt[r:]
        if not any(np.linalg.norm(P - Q) < 0.05 for Q in spaces):
            spaces.append(P)
    return spaces


def _pieces(a):
    return sorted((c["dimension"], c["smooth"]) for c in a.components)


# ------------------------------------------------------------------ products (item 2)

@pytest.mark.parametrize("k", [2, 4, 8])
def test_k_flat_parallelograms_are_2k_smooth_sheets(tmp_path, k):
    m = _parallelograms(tmp_path, k)
    a = analyze(m)
    assert (a.rank, a.max_rank, a.local_dof, a.type) == (2 * k, 3 * k, k, "bifurcation")
    assert _pieces(a) == [(k, True)] * 2 ** k and a.certified
    # L_{2k+j}: at least k - j + 1 parallelograms flat, the others free: dimension j - 1
    assert a.rank_strata == [(2 * k + j, j - 1) for j in range(1, k + 1)]
    assert a.cone.dimension == k
    doc = analysis_json(a)
    assert len(doc["components"]) == 2 ** k


def test_product_in_the_germ_agrees_with_the_loop_split(tmp_path):
    # the same 2-parallelogram germ decided from the coupled 4-variable reduction
    m = _parallelograms(tmp_path, 2)
    red = reduce(m, 5)
    g = germ(red.g, red.d, 5, red.exact)
    assert (g.local_dimension, g.type) == (2, "bifurcation")
    assert germ_components(g) == [{"dimension": 2, "smooth": True}] * 4


def test_two_parallelograms_against_traced_tangent_planes(tmp_path):
    m = _parallelograms(tmp_path, 2)
    a = analyze(m)
    assert len(_tangent_spaces(m, None, 2)) == 4 == len(a.components)


# ------------------------------------------------------------------ coupled germs, d >= 3 (hand-derived)

def test_flat_parallelogram_coupled_to_a_5r_loop(tmp_path):
    # loop 1: flat parallelogram A B C D; loop 2: a generic planar 5R loop through the same joint A.
    # V = {(c_i(theta_A), y)}: each parallelogram mode is a graph over theta_A, the 5R loop is a smooth
    # surface submersing onto theta_A, so V is two smooth surfaces crossing along theta_A = 0 (d = 3).
    m = _model(tmp_path, "par and 5R", [("A", 0, 0), ("B", 2, 0), ("C", -1, 0), ("D", -3, 0), ("E", 1, 2),
                                         ("F", 3, 3), ("G", 5, 1), ("H", 4, -2)],
               [["A", "B", "C", "D"], ["A", "E", "F", "G", "H"]])
    a = analyze(m)
    assert (a.rank, a.max_rank, a.differential_dof, a.local_dof, a.type) == (5, 6, 3, 2, "bifurcation")
    assert _pieces(a) == [(2, True), (2, True)] and a.certified
    assert a.rank_strata == [(6, 1)]        # the parallelogram flat: theta_A = 0 on the 5R surface
    assert len(_tangent_spaces(m, None, 2)) == 2


def test_two_flat_parallelograms_sharing_a_joint(tmp_path):
    # both modes of each parallelogram are graphs over the shared crank angle: 2 x 2 smooth curves (d = 3)
    m = _model(tmp_path, "two pars", [("A", 0, 0), ("B", 2, 0), ("C", -1, 0), ("D", -3, 0), ("E", 0, 1),
                                       ("F", 0, -1), ("G", 0, -2)],
               [["A", "B", "C", "D"], ["A", "E", "F", "G"]])
    a = analyze(m)
    assert (a.rank, a.differential_dof, a.local_dof, a.type) == (4, 3, 1, "bifurcation")
    assert _pieces(a) == [(1, True)] * 4 and len(a.branches) == 8
    assert len(_tangent_spaces(m, None, 1)) == 4
    # every half-branch tangent is a limit of secants of the true V
    system = LoopClosure.at(a.mechanism)
    for b in a.branches:
        xc, _, ok = correct(system, 1e-3 * b.tangent, sphere=1e-3)
        assert ok and np.dot(xc / 1e-3, b.tangent) > 1 - 1e-3


# ------------------------------------------------------------------ the germ algorithms

def _e(terms, exact=True):
    import flint
    return [{m: (flint.fmpq(c) if exact else float(c)) for m, c in t.items()} for t in terms]


@pytest.mark.parametrize("exact", [True, False])
def test_morse_with_parameters(exact):
    g = germ(_e([{(2, 0, 0): 1, (0, 2, 0): 2, (0, 0, 2): 1, (1, 1, 1): 5}], exact), 3, 5, exact)
    assert (g.type, g.local_dimension) == ("isolated", 0)             # definite: {0}
    g = germ(_e([{(2, 0, 0): 1, (0, 2, 0): 1, (0, 0, 2): -1, (3, 0, 0): 1}], exact), 3, 5, exact)
    assert (g.type, g.local_dimension) == ("singular", 2)             # indefinite: a quadric cone
    assert germ_components(g) == [{"dimension": 2, "smooth": False}]


def test_hensel_lifting_recovers_the_factors():
    import flint
    import sympy as sp
    u = sp.symbols("u1:4")
    F1, F2 = u[0] + u[2] ** 2 - u[1] * u[2], u[1] - u[2] ** 2 + u[0] * u[2]
    P = sp.Poly(sp.expand(F1 * F2 * (1 + u[0] + u[1] * u[2])), *u)
    e = {m: flint.fmpq(int(c)) for m, c in zip(P.monoms(), P.coeffs()) if sum(m) <= 6}
    F = hensel_factors(e, 3, 6, True, Tolerances())
    assert F is not None and len(F) == 2
    # each lifted factor vanishes on the zero set of the true factor it starts with
    for Fi in F:
        expr = sum(sp.Rational(int(c.p), int(c.q)) * sp.Mul(*[x ** k for x, k in zip(u, m)]) for m, c in Fi.items())
        lin = sp.Poly(expr, *u).coeff_monomial(u[0])
        true = F1 if lin != 0 else F2
        sol = sp.solve(true, u[0] if lin != 0 else u[1], dict=True)[0]
        rest = sp.Poly(sp.expand(expr.subs(sol)), *u)
        # F_i = unit * true factor: it vanishes on the true sheet through the degree it is known (5)
        assert rest.is_zero or min(sum(m) for m in rest.monoms()) >= 6


def test_obstructed_splitting_is_not_two_sheets():
    g = germ(_e([{(1, 1, 0): 1, (0, 0, 3): 1}]), 3, 5, True)       # xy + z^3: one surface, not two sheets
    assert germ_components(g) == [{"dimension": 2, "smooth": False}]
    # the same obstruction with an undecidable h: refused with the degree of the obstruction
    with pytest.raises(UnsupportedError, match="obstructed at degree 4"):
        germ(_e([{(1, 1, 0): 1, (0, 0, 4): 1}]), 3, 5, True)       # xy + z^4


# ------------------------------------------------------------------ the delta robot (item 1)

def _delta_flattened():
    """The delta robot with its ground parallelogram (loop 1) folded flat: the four distinct joint axes
    of loop 1 held collinear (two collinearity conditions), the other loops solved (Newton)."""
    from pinlocal.assembly import assemble, loop_residual
    m = assemble(pinlocal.load(DELTA))
    q = np.array(m.q0)

    def axis(q, name):
        lp = m.loops[0]
        S = m.loop_screws(0, q)
        k = [m.joints[j].name for j in lp.joints].index(name)
        return np.cross(S[k, :3], S[k, 3:]) / (S[k, :3] @ S[k, :3])

    def area(q, other):
        P, A, F = axis(q, "mot1_rod2"), axis(q, "closedloop1_A"), axis(q, other)
        a, b = A - P, F - P
        return (a[1] * b[2] - a[2] * b[1]) / (np.linalg.norm(a) * np.linalg.norm(b))

    mot = m.joint_index("mot1_rod2")
    system = LoopClosure.at(m, np.zeros(m.n))
    c0 = area(q, "free1_rod3")
    for _ in range(400):                      # continuation in the crank angle towards the flat position
        x = q.copy()
        x[mot] -= 0.02 * np.sign(c0)
        xc, _, ok = correct(system, x, normal=np.eye(m.n)[mot], offset=x[mot])
        assert ok
        c1 = area(xc, "free1_rod3")
        if np.sign(c1) != np.sign(c0):
            break
        q, c0 = xc, c1
    for _ in range(30):                       # Newton on [closure; both collinearities]
        r, A = loop_residual(m, q)
        c = [area(q, "free1_rod3"), area(q, "free2_rod3")]
        g = [np.array([(area(q + 1e-7 * e, o) - area(q - 1e-7 * e, o)) / 2e-7 for e in np.eye(m.n)])
             for o in ("free1_rod3", "free2_rod3")]
        dq = -np.linalg.lstsq(np.vstack([A] + g), np.concatenate([r, c]), rcond=1e-12)[0]
        q = q + dq
        if np.linalg.norm(dq) < 1e-15:
            break
    assert m.closure_residual(q) < 1e-13 and abs(area(q, "free2_rod3")) < 1e-13
    return m, q


@pytest.mark.skipif(not os.path.exists(DELTA), reason="needs ../shared/corpus")
def test_delta_with_a_flat_parallelogram_is_two_crossing_sheets():
    m, q = _delta_flattened()
    a = analyze(m, q=q)
    assert (a.rank, a.max_rank, a.differential_dof, a.local_dof, a.type) == (8, 9, 6, 5, "bifurcation")
    assert _pieces(a) == [(5, True), (5, True)] and a.certified and a.confirmed
    assert a.singularity == Singularity(constraint=True, kinematic=True, cspace=True)
    assert a.cone.dimension == 5
    assert a.rank_strata == [(9, 4)]          # the parallelogram flat: one condition on either sheet
    doc = analysis_json(a)
    assert doc["components"] == [{"dimension": 5, "smooth": True}] * 2
    # the two sheets traced on the true loops: two limit tangent spaces of dimension 5
    assert len(_tangent_spaces(m, q, 5, samples=30)) == 2


# ------------------------------------------------------------------ never regular against the evidence (item 3)

def test_vanishing_truncation_that_the_true_v_refutes_is_refused():
    # at order 1 the four-bar's bifurcation equations vanish ("regular"), but the points of x(u)
    # do not project onto the true V: the answer is refused, not "regular"
    m = pinlocal.load(pinlocal.model_path("four_bar"))
    with pytest.raises(UnsupportedError, match="do not project onto the true V"):
        analyze(m, order=1)
    a = analyze(m)                      # the automatic orders decide it
    assert a.type == "bifurcation" and a.certified


# ------------------------------------------------------------------ exact models decide exactly (item 9)

def _collinear_loop(tmp_path, xs):
    return _model(tmp_path, "collinear loop", [(f"J{i + 1}", x, 0) for i, x in enumerate(xs)],
                  [[f"J{i + 1}" for i in range(len(xs))]])


def test_stretched_collinear_5r_is_rigid(tmp_path):
    # sides 1, 2, 1, 3 stretched along the closing side 7: no other assembly nearby (d = 3, Morse definite)
    m = _collinear_loop(tmp_path, [0, 1, 3, 4, 7])
    a = analyze(m)
    assert (a.rank, a.differential_dof, a.type, a.local_dof) == (2, 3, "isolated", 0) and a.certified
    system = LoopClosure.at(m)
    rng = np.random.default_rng(1)
    for _ in range(20):                 # the true V has no point near q0 but q0
        x0 = rng.normal(size=m.n)
        xc, _, ok = correct(system, 1e-3 * x0 / np.linalg.norm(x0), tol=1e-15)
        assert not ok or np.linalg.norm(xc) < 1e-6


def test_folded_collinear_5r_is_a_cone(tmp_path):
    # edges +2 -1 +3 -1 -3: two forward, three backward: an indefinite quadratic part of signature
    # (1, 2), V a quadric cone of dimension 2, not smooth (hand-derived polygon-space geometry)
    m = _collinear_loop(tmp_path, [0, 2, 1, 4, 3])
    a = analyze(m)
    assert (a.type, a.local_dof, a.components) == ("singular", 2, [{"dimension": 2, "smooth": False}])
    # the true V: points at distance 1e-3 exist, with a continuum of tangent planes (no finite union of sheets)
    assert len(_tangent_spaces(m, None, 2, samples=30)) >= 6


def test_exact_lowest_forms_without_real_zero_are_decided_exactly():
    import flint
    from pinlocal.local.exact_real import no_common_real_zero
    F = flint.fmpq
    # u1^2 + 1e-8 u2^2 and u3^2: complex common zeros (u1 = +-1e-4 i u2), no real one but 0
    forms = [{(2, 0, 0): F(1), (0, 2, 0): F(1, 10 ** 8)}, {(0, 0, 2): F(1)}]
    assert no_common_real_zero(forms, 3) is True
    eqs = [{(2, 0, 0): F(1), (0, 2, 0): F(1, 10 ** 8), (1, 1, 1): F(1)}, {(0, 0, 2): F(1), (0, 3, 0): F(1)}]
    g = germ(eqs, 3, 5, True)
    assert (g.type, g.local_dimension) == ("isolated", 0)
    # the same in floating point rests on a numerical search that cannot separate 1e-16 from 0: refused
    with pytest.raises(UnsupportedError):
        germ([{k: float(v) for k, v in e.items()} for e in eqs], 3, 5, False)
    # a real common zero (the u3 axis) is reported, not hidden
    assert no_common_real_zero([{(2, 0, 0): F(1)}, {(0, 2, 0): F(1), (1, 1, 0): F(1)}], 3) is False


def _k33_toml(A, B) -> str:
    # bars as bodies, two coaxial revolute joints at every vertex (three bars meet there); bar a1b1 is the ground
    bar = lambda i, j: "ground" if (i, j) == (0, 0) else f"a{i + 1}b{j + 1}"
    text = 'name = "K33"\n\n'
    for i, (x, y) in enumerate(A):
        for k in range(2):
            text += (f'[[joint]]\nname = "a{i + 1}_{k + 1}"\naxis = [0, 0, 1]\npoint = [{x}, {y}, 0]\n'
                     f'bodies = ["{bar(i, k)}", "{bar(i, k + 1)}"]\n\n')
    for j, (x, y) in enumerate(B):
        for k in range(2):
            text += (f'[[joint]]\nname = "b{j + 1}_{k + 1}"\naxis = [0, 0, 1]\npoint = [{x}, {y}, 0]\n'
                     f'bodies = ["{bar(k, j)}", "{bar(k + 1, j)}"]\n\n')
    return text


def test_k33_on_two_lines_is_rigid(tmp_path):
    # K3,3 with each part on a line (six points on a degenerate conic: infinitesimally flexible),
    # bars as bodies and coaxial revolute joints at the vertices: rigid, decided exactly
    text = _k33_toml([(0, 0), (1, 0), (3, 0)], [(0, 1), (2, 1), (5, 1)])
    f = tmp_path / "k33.toml"
    f.write_text(text)
    a = analyze(pinlocal.load(str(f)))
    assert a.exact and (a.rank, a.max_rank, a.type, a.local_dof) == (11, 12, "isolated", 0) and a.certified


@pytest.mark.parametrize("exact", [True, False])
def test_splitting_lemma_for_a_degenerate_quadratic_part(exact):
    # (y1 + z^2/2)^2 + y2^2 + 7/4 z^4: definite quadratic part of rank 2 plus h(z) = 7/4 z^4 > 0: isolated
    g = germ(_e([{(2, 0, 0): 1, (0, 2, 0): 1, (1, 0, 2): 1, (0, 0, 4): 2}], exact), 3, 6, exact)
    assert (g.type, g.local_dimension) == ("isolated", 0)
    # (y1 - z^2)^2 + y2^2 = 0: the smooth curve y1 = z^2, y2 = 0 (h = 0), both half-branches on it
    g = germ(_e([{(2, 0, 0): 1, (0, 2, 0): 1, (1, 0, 2): -2, (0, 0, 4): 1}], exact), 3, 6, exact)
    assert (g.type, g.local_dimension, len(g.half_branches)) == ("regular", 1, 2)
    for h in g.half_branches:
        u = h.point(0.1)
        assert abs(u[0] - u[2] ** 2) < 1e-12 and abs(u[1]) < 1e-12 and abs(abs(u[2]) - 0.1) < 1e-12
    # y1^2 + y2^2 = z^4: a surface (two nappes meeting at 0, irreducible like the quadric cone): one piece
    g = germ(_e([{(2, 0, 0): 1, (0, 2, 0): 1, (0, 0, 4): -1}], exact), 3, 6, exact)
    assert germ_components(g) == [{"dimension": 2, "smooth": False}]
    # y1^2 + z1^2 z2^2: h semidefinite with real zeros: refused
    with pytest.raises(UnsupportedError):
        germ(_e([{(2, 0, 0): 1, (0, 2, 2): 1}], exact), 3, 6, exact)


def test_collinear_k33_with_four_kernel_coordinates_is_rigid_exactly(tmp_path):
    # The K3,3: all six vertices on one line.  Hand count: the first-order flexes are the velocities
    # normal to the line (6) minus the two trivial ones (translation, rotation): 4 kernel coordinates.
    xa, xb = [0, 1, 3], [4, 6, 9]
    f = tmp_path / "k33_collinear.toml"
    f.write_text(_k33_toml([(x, 0) for x in xa], [(x, 0) for x in xb]))
    a = analyze(pinlocal.load(str(f)))
    assert a.exact and a.max_rank == 12 and a.rank == 8 and a.differential_dof == a.reduction.d == 4
    assert (a.type, a.local_dof) == ("isolated", 0) and a.certified

    # Independent reference (sympy, not the engine): second-order rigidity of a collinear framework.  With
    # normal velocities p and second-order along-line terms w, bar ab needs (p_a - p_b)^2 + 2 (x_a - x_b)(w_a - w_b)
    # = 0; w exists iff sum_cycle +-(p_a - p_b)^2 / (x_a - x_b) = 0 on the 4 independent cycles a1 b1 a_i b_j.
    # p_a1 = p_a2 = 0 removes the trivial flexes.  A zero-dimensional homogeneous ideal has only the zero
    # solution, over C and so over R: the flat K3,3 is second-order rigid, hence an isolated point of V.
    import sympy as sp
    pa = [0, 0, sp.Symbol("p3")]
    pb = list(sp.symbols("q1:4"))
    e = lambda i, j: (pa[i] - pb[j]) ** 2 / sp.Integer(xa[i] - xb[j])
    forms = [sp.expand(e(0, 0) - e(i, 0) + e(i, j) - e(0, j)) for i in (1, 2) for j in (1, 2)]
    assert sp.groebner(forms, pa[2], *pb, order="grevlex").is_zero_dimensional
