"""The seed's two examples, every fact of SPEC section 6 (expected values from the seed's text).

4-bar (seed section Examples, 'Planar 4-Bar Linkage'): rank 2, d_max 3, differential DOF 2,
local DOF 1, C^K V = V(x1+x3, x2, x4) ∪ V(x1+x2, x3+x2, x4-x2), V^i = C^K V for i >= 2
(bifurcation), constraint + kinematic + c-space singular.
Double-Watt (seed 'Planar 3-Loop Linkage in a Cusp Singularity'): rank 8, d_max 9, differential
DOF 2, V^1 = ker J as printed (V1), V^2 as printed (V2), local DOF 1, C^K V = {0}, cusp,
constraint + kinematic + c-space singular.
"""
import json
import subprocess
import sys

import numpy as np
import pytest
import sympy as sp

import pinlocal
from pinlocal.analysis import Singularity, analyze, approximation
from pinlocal.motions import LoopClosure, correct

x1, x2, x3, x4, x5, x6, x7, x8, x9, x10 = X = sp.symbols("x1:11")
R = sp.Rational


@pytest.fixture(scope="module")
def four_bar():
    return analyze(pinlocal.load(pinlocal.model_path("four_bar")))


@pytest.fixture(scope="module")
def double_watt():
    return analyze(pinlocal.load(pinlocal.model_path("double_watt")))


def _span_equal(dirs, want):
    """Two lists of lines (vectors) are the same set of lines."""
    def unit(v):
        v = np.asarray(v, dtype=float)
        return v / np.linalg.norm(v)
    got = [unit(v) for v in dirs]
    want = [unit(v) for v in want]
    if len(got) != len(want):
        return False
    return all(any(abs(abs(g @ w) - 1) < 1e-9 for g in got) for w in want)


# ------------------------------------------------------------------ 4-bar

def test_four_bar_ranks_and_dofs(four_bar):
    a = four_bar
    assert a.exact
    assert (a.rank, a.max_rank, a.differential_dof, a.local_dof) == (2, 3, 2, 1)
    assert a.screw_algebra_bound == 3          # planar: se(2)


def test_four_bar_tangent_cone_is_the_seeds(four_bar):
    # seed: C^K V = V(x1+x3, x2, x4) ∪ V(x1+x2, x3+x2, x4-x2); lines spanned by the kernels of these
    lin1 = sp.Matrix([[1, 0, 1, 0], [0, 1, 0, 0], [0, 0, 0, 1]]).nullspace()[0]
    lin2 = sp.Matrix([[1, 1, 0, 0], [0, 1, 1, 0], [0, -1, 0, 1]]).nullspace()[0]
    c = four_bar.cone
    assert c.dimension == 1
    assert _span_equal(c.lines, [list(lin1), list(lin2)])
    # V^i = C^K V for i >= 2: the sequence is K^1 = ker J (dim 2), then the two lines
    assert c.order == 2
    assert c.sequence == [(1, 2), (2, 1)]
    assert all(ex is not None for ex in c.exact_lines)     # rational lines, decided exactly


def test_four_bar_branches_and_flags(four_bar):
    a = four_bar
    assert a.type == "bifurcation"
    assert a.singularity == Singularity(constraint=True, kinematic=True, cspace=True)
    rays = sorted(tuple(np.round(b.tangent, 9)) for b in a.branches)
    s2, h = 1 / np.sqrt(2), 0.5
    want = sorted(tuple(np.round(v, 9)) for v in
                  [(s2, 0, -s2, 0), (-s2, 0, s2, 0), (h, -h, h, -h), (-h, h, -h, h)])
    assert rays == want
    assert all(b.smooth for b in a.branches)


def test_four_bar_predictor_lands_on_true_V(four_bar):
    """The predicted points of each half-branch Newton-correct onto the TRUE V (numeric exp products)."""
    m = four_bar.mechanism
    system = LoopClosure.at(m)
    for b in four_bar.branches:
        for s in (1e-2, 3e-3):
            xp = b.predict(s)
            xc, res, ok = correct(system, xp)
            assert ok
            assert np.linalg.norm(xc - xp) < 1e-6 * s     # order-nu parametrisation, error O(s^(nu+1))
            assert abs(xc @ b.tangent / np.linalg.norm(xc) - 1) < 1e-2


# ------------------------------------------------------------------ double-Watt

def test_double_watt_ranks_and_dofs(double_watt):
    a = double_watt
    assert a.exact
    assert (a.rank, a.max_rank, a.differential_dof, a.local_dof) == (8, 9, 2, 1)
    assert a.screw_algebra_bound == 9          # three planar loops


def test_double_watt_kernel_is_seeds_V1(double_watt):
    # seed (V1): ker J = V(x1+x2, x1+x3, x1-x4, x5+x6, x5-x7, x5+x8, x1-x5-3x9, x1+3x10-x5)
    forms = [x1 + x2, x1 + x3, x1 - x4, x5 + x6, x5 - x7, x5 + x8, x1 - x5 - 3 * x9, x1 + 3 * x10 - x5]
    A = np.array([[float(f.coeff(v)) for v in X] for f in forms])
    K = double_watt.reduction.kernel
    assert K.shape == (10, 2)
    assert np.abs(A @ K).max() < 1e-12
    assert np.linalg.matrix_rank(K) == 2


def test_double_watt_cone_type_flags(double_watt):
    a = double_watt
    assert a.cone.dimension == 0 and a.cone.lines == []           # C^K V = {0}
    assert a.cone.order == 3                                       # third-order rigid (SPEC 6)
    assert a.type == "cusp"
    assert a.singularity == Singularity(constraint=True, kinematic=True, cspace=True)


def test_double_watt_two_half_branches_same_ray(double_watt):
    a = double_watt
    assert len(a.branches) == 2
    t0, t1 = (b.tangent for b in a.branches)
    assert np.allclose(t0, t1, atol=1e-12)
    assert not any(b.smooth for b in a.branches)
    # the ray lies in ker J (seed V1)
    K = a.reduction.kernel
    coef, *_ = np.linalg.lstsq(K, t0, rcond=None)
    assert np.linalg.norm(K @ coef - t0) < 1e-12


def test_double_watt_half_branches_are_distinct_curves_on_true_V(double_watt):
    """Independent check on the true c-space: corrected points lie on V, are distinct and share the ray."""
    a = double_watt
    system = LoopClosure.at(a.mechanism)
    seps = []
    for s in (1e-3, 1e-4):
        pts = []
        for b in a.branches:
            xc, res, ok = correct(system, b.predict(s))
            assert ok
            pts.append(xc)
            assert abs(xc @ b.tangent / np.linalg.norm(xc) - 1) < 1e-2
        seps.append(np.linalg.norm(pts[0] - pts[1]))
    assert min(seps) > 0
    # a cusp: the two half-branches separate like s^(3/2) (a bifurcation of smooth tangent
    # branches would give s^2, two rays would give s)
    assert abs(np.log10(seps[0] / seps[1]) - 1.5) < 0.1


def test_double_watt_V2_matches_seed():
    """V^2 (eq. Vk) against the seed's printed (V2), as sets up to sign.

    The printed (V2) lists the loop-f2 and loop-f8 entries of (df2Watt) exactly; its four
    polynomials for loop f4 are linear recombinations that do not appear in (df2Watt) (which the
    engine reproduces exactly, tests/test_seed_expansions.py).  They are checked to vanish on
    V^1 = ker J, i.e. to agree to first order.
    """
    V2 = [x5 + x6 - x7 - x8, -R(1, 2) * (x5 + x6 - x7 - x8) ** 2, -x5 - x6 + x7 + x8,
          R(1, 2) * (x7 + x8) * (2 * x5 + 2 * x6 - x7 - x8) + x6 - 2 * x7 - 3 * x8,
          x5 * (x6 - 2 * x7 - 3 * x8) + R(1, 2) * (x6 ** 2 - 4 * x6 * x7 - 6 * x6 * x8 + 2 * x7 ** 2 + 6 * x7 * x8
                                                    - 2 * x7 + 3 * x8 ** 2 - 2 * x8),
          x1 + x10 + x2 + x5 + x6 + x9, -R(1, 2) * (x1 + x10 + x2 + x5 + x6 + x9) ** 2,
          x2 + 3 * x9 / 2 - R(1, 4) * (x10 + x9) * (2 * x1 + x10 + 2 * x2 + x9) - 3 * x10 / 2 - x6,
          R(1, 4) * (x10 * (6 * x1 + 6 * x2 + 4 * x6 + 6 * x9 - 2) + x1 * (-4 * x2 + 4 * x6 - 6 * x9) + 3 * x10 ** 2
                     - 2 * x2 ** 2 + 4 * x2 * x6 - 6 * x2 * x9 + 2 * x6 ** 2 + 4 * x6 * x9 - 3 * x9 ** 2 - 2 * x9),
          -x1 - x10 - x2 - x5 - x6 - x9]
    V2_f4 = [R(1, 4) * (-x10 - 4 * x3 - 4 * x4 - x9), R(1, 2) * (-3 * x1 - x10 - 3 * x2 - 2 * x3 - 2 * x4 - x5 - x6 - x9),
             R(1, 4) * (-3 * x10 + 6 * x2 + 8 * x3 + 12 * x4 - 2 * x6 + 3 * x9),
             R(1, 2) * (x1 + x10 + x2 + x5 + x6 + x9) + x1 + x2 + x3 + x4]
    m = pinlocal.load(pinlocal.model_path("double_watt"))
    s = approximation(m, 2)
    ours = [sp.expand(e) for e in s.sympy()]

    def up_to_sign(p, S):
        return any(sp.expand(p - q) == 0 or sp.expand(p + q) == 0 for q in S)

    loops_f2_f8 = [sp.expand(e) for e, j in zip(ours, s._joints) if j != m.loops[1].joints]
    assert all(up_to_sign(sp.expand(p), loops_f2_f8) for p in V2)
    assert all(up_to_sign(p, [sp.expand(q) for q in V2]) for p in loops_f2_f8)
    K = analyze(m, order=4).reduction.kernel
    for p in V2_f4:
        coeffs = np.array([float(p.coeff(v)) for v in X])
        assert sp.Poly(p, *X).total_degree() == 1
        assert np.abs(coeffs @ K).max() < 1e-12
    assert "x_{10}" in s.latex() and "V^2" in s.text()


# ------------------------------------------------------------------ CLI

def _cli(*args):
    return subprocess.run([sys.executable, "-m", "pinlocal.cli", *args], capture_output=True, text=True)


def test_cli_json_fields_double_watt():
    p = _cli("analyze", pinlocal.model_path("double_watt"), "--json")
    assert p.returncode == 0, p.stderr
    doc = json.loads(p.stdout)
    required = {"model", "joints", "joint_names", "loops", "exact", "closure_residual", "rank",
                "max_rank", "differential_dof", "local_dof", "approximation_order", "tangent_cone",
                "branches", "type", "singularity", "rank_strata", "tolerances", "actuation",
                "configuration", "components", "conditioning", "certified", "notes"}
    assert set(doc) == required
    assert doc["components"] == [{"dimension": 1, "smooth": False}]       # one cusp curve
    assert doc["configuration"] == [0.0] * 10 and doc["certified"] is True
    assert doc["conditioning"]["rank_margin"] is None                    # exact rank
    assert (doc["rank"], doc["max_rank"], doc["differential_dof"], doc["local_dof"]) == (8, 9, 2, 1)
    assert doc["type"] == "cusp" and doc["tangent_cone"] == {"order": 3, "dimension": 0}
    assert len(doc["branches"]) == 2 and doc["exact"] is True
    assert doc["singularity"]["cspace"] is True


def test_cli_text_summary_four_bar():
    p = _cli("analyze", pinlocal.model_path("four_bar"))
    assert p.returncode == 0, p.stderr
    assert "bifurcation" in p.stdout and "V(x1 + x3, x2, x4)" in p.stdout
    assert "rank J(q0) = 2" in p.stdout


def test_cli_at_not_closed_exits_2():
    p = _cli("analyze", pinlocal.model_path("four_bar"), "--at", "0.1,0,0,0")
    assert p.returncode == 2
    assert "does not close" in p.stderr and "Traceback" not in p.stderr


@pytest.mark.parametrize("script,word", [("four_bar.py", "bifurcation"), ("double_watt.py", "cusp")])
def test_examples_run(script, word):
    import os
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    p = subprocess.run([sys.executable, os.path.join(root, "examples", script)], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert f"type: {word}" in p.stdout
