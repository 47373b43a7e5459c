"""Trustworthy decisions: units, exact d_max, regular points of big models, conditioning, configuration.

References are independent of the code under test: scaled copies are built here by multiplying
every length of a model (moments of revolute/helical screws, closure translations, prismatic
joint values) by a factor, which changes nothing geometric; d_max is compared with the
screw-algebra bound and with floating SVDs of well-conditioned models; the near-singular
four-bar is placed at a known distance from its bifurcation by Newton projection onto the
true loop; the constant-rank answer is checked by projecting kernel directions onto the true V.
"""
import glob
import importlib.util
import json
import os
import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest
import sympy as sp

import pinlocal
from pinlocal.analysis import analyze, max_rank, screw_algebra_bound
from pinlocal.report import analysis_json, analysis_text
from pinlocal.conditioning import sigma_gradient
from pinlocal.motions import LoopClosure, correct

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
MODELS = sorted(glob.glob(os.path.join(ROOT, "models", "*.toml")) + glob.glob(os.path.join(ROOT, "models", "*.urdf"))
                + glob.glob(os.path.join(ROOT, "models", "*.xml")))


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "pinlocal.cli", *args], capture_output=True, text=True)


def _generators():
    spec = importlib.util.spec_from_file_location("model_generators",
                                                  os.path.join(ROOT, "benchmarks", "model_generators.py"))
    gen = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(gen)
    return gen


def _closed(path):
    m = pinlocal.load(path)
    if m.closure_residual(m.q0) > 1e-9:
        from pinlocal.assembly import assemble
        m = assemble(m)
    return m.substituted() if m.parameters else m


def _scaled(m, lam, floating=True):
    """Every length of ``m`` times ``lam``: a similar linkage (same c-space in (rad, lam * length))."""
    f = (lambda v: sp.Float(float(v) * lam, 17)) if floating else (lambda v: sp.nsimplify(v) * lam)
    joints = []
    for j in m.joints:
        w, v = j.screw[:3], j.screw[3:]
        prism = all(sp.sympify(e) == 0 for e in w)
        w = tuple(sp.Float(float(e), 17) if floating else e for e in w)
        v = tuple(sp.Float(float(e), 17) for e in v) if prism and floating else (
            v if prism else tuple(f(e) for e in v))
        joints.append(replace(j, screw=w + v))
    loops = []
    for lp in m.loops:
        if lp.closure is None:
            loops.append(lp)
            continue
        C = np.array(lp.closure, dtype=float)
        C[:3, 3] *= lam
        loops.append(replace(lp, closure=tuple(map(tuple, C))))
    q0 = m.q0
    if q0 is not None:
        q0 = tuple(v * lam if all(sp.sympify(e) == 0 for e in j.screw[:3]) else v for v, j in zip(q0, m.joints))
    return replace(m, joints=tuple(joints), loops=tuple(loops), q0=q0, robot=None)


def _answer(a):
    return (a.rank, a.max_rank, a.differential_dof, a.local_dof, a.type, a.cone.dimension,
            tuple(sorted((c["dimension"], c["smooth"]) for c in a.components)),
            tuple(sorted(a.singularity.as_dict().items())), tuple(a.rank_strata), len(a.branches))


# ------------------------------------------------------------------ item 4: units

@pytest.mark.parametrize("path", MODELS, ids=[os.path.basename(p) for p in MODELS])
def test_scaled_copies_give_identical_answers(path):
    m = _closed(path)
    ref = _answer(analyze(m))
    for lam in (1e-9, 1e-3, 1e6):
        assert _answer(analyze(_scaled(m, lam))) == ref, lam


def test_exact_scaled_copy_stays_exact_and_identical():
    m = _closed(pinlocal.model_path("double_watt"))
    a = analyze(_scaled(m, sp.Rational(1, 10 ** 9), floating=False))
    assert a.exact and _answer(a) == _answer(analyze(m))


@pytest.mark.parametrize("L", ["1e-12", "1e-9", "1e9"])
def test_four_bar_in_any_unit_is_the_bifurcation(L):
    p = _cli("analyze", pinlocal.model_path("four_bar"), "--set", f"L={L}", "--json")
    assert p.returncode == 0, p.stderr
    d = json.loads(p.stdout)
    assert (d["rank"], d["max_rank"], d["local_dof"], d["type"]) == (2, 3, 1, "bifurcation")
    assert d["components"] == [{"dimension": 1, "smooth": True}] * 2


def test_flat_triangle_at_1e150_is_isolated(tmp_path):
    text = open(pinlocal.model_path("flat_triangle")).read()
    text = text.replace("point = [1, 0, 0]", "point = [1e150, 0, 0]").replace("point = [2, 0, 0]", "point = [2e150, 0, 0]")
    f = tmp_path / "tri.toml"
    f.write_text(text)
    a = analyze(pinlocal.load(str(f)))
    assert not a.exact and (a.rank, a.max_rank, a.local_dof, a.type) == (2, 3, 0, "isolated")


# ------------------------------------------------------------------ item 5: exact d_max

@pytest.mark.parametrize("name", ["four_bar", "double_watt", "flat_triangle", "bennett", "stewart_gough",
                                  "random_spatial_mixed", "random_spatial_7r", "double_parallelogram"])
def test_exact_dmax_matches_float_svd_of_well_conditioned_models(name):
    m = pinlocal.load(pinlocal.model_path(name)).substituted()
    rng = np.random.default_rng(3)
    fl = max(int(np.sum((s := np.linalg.svd(m.jacobian(rng.uniform(-np.pi, np.pi, m.n)), compute_uv=False))
                        > 1e-9 * s[0])) for _ in range(6))
    assert max_rank(m) == fl <= screw_algebra_bound(m)


def test_dmax_of_a_199_digit_screw_is_exact(tmp_path):
    big = "2" + "0" * 198
    text = open(pinlocal.model_path("flat_triangle")).read().replace("point = [2, 0, 0]", f"point = [{big}, 0, 0]")
    f = tmp_path / "tri.toml"
    f.write_text(text)
    m = pinlocal.load(str(f))
    assert m.exact and max_rank(m) == screw_algebra_bound(m) == 3      # planar: generic rank 3
    a = analyze(m)
    assert (a.rank, a.max_rank, a.type) == (2, 3, "isolated") and a.singularity.constraint is True


@pytest.mark.parametrize("name", ["four_bar", "double_watt", "flat_triangle", "bennett"])
def test_tol_does_not_change_exact_answers(name):
    m = pinlocal.load(pinlocal.model_path(name))
    ref = _answer(analyze(m))
    for tol in (1e-3, 1e-14, 0.0):
        a = analyze(m, tol=tol)
        assert _answer(a) == ref and a.conditioning.rank_margin is None


# ------------------------------------------------------------------ item 6: regular points of big models

@pytest.mark.parametrize("n", [32, 50])
def test_big_regular_loop_by_constant_rank(tmp_path, n):
    f = tmp_path / "loop.toml"
    f.write_text(_generators().random_loop_toml(n, n))
    m = pinlocal.load(str(f))
    a = analyze(m)
    assert (a.rank, a.max_rank, a.local_dof, a.type, a.approximation_order) == (6, 6, n - 6, "regular", 1)
    assert a.components == [{"dimension": n - 6, "smooth": True}] and a.certified
    assert a.cone.dimension == n - 6 and a.rank_strata == []
    # independent check: q0 + s k (k in ker J) projects onto the true V with a gap O(s^2),
    # and the rank of J stays 6 at the projected points (constant rank)
    system = LoopClosure.at(m)
    K = a.reduction.kernel
    rng = np.random.default_rng(0)
    for _ in range(2):
        k = K @ rng.normal(size=K.shape[1])
        for s in (1e-2, 5e-3):
            xp = s * k / np.linalg.norm(k)
            xc, _, ok = correct(system, xp)
            assert ok and np.linalg.norm(xc - xp) < 50 * s * s
            sv = np.linalg.svd(m.jacobian(xc), compute_uv=False)
            assert np.sum(sv > 1e-9 * sv[0]) == 6


# ------------------------------------------------------------------ item 7: conditioning

def test_sigma_gradient_matches_finite_differences():
    for name in ("double_watt", "stewart_gough", "random_spatial_mixed"):
        m = pinlocal.load(pinlocal.model_path(name)).substituted()
        rng = np.random.default_rng(1)
        q = rng.normal(size=m.n)
        u, v = rng.normal(size=6 * m.gamma), rng.normal(size=m.n)
        h = 1e-6
        fd = np.array([(u @ m.jacobian(q + h * e) @ v - u @ m.jacobian(q - h * e) @ v) / (2 * h) for e in np.eye(m.n)])
        assert np.allclose(sigma_gradient(m, q, u, v), fd, atol=1e-6 * max(1, np.max(np.abs(fd))))


@pytest.mark.parametrize("eps", [1e-6, 1e-3])
def test_four_bar_near_its_bifurcation_reports_the_distance(eps):
    m = pinlocal.load(pinlocal.model_path("four_bar"))
    a0 = analyze(m)
    system = LoopClosure.at(a0.mechanism)
    for b in a0.branches:
        xc, _, ok = correct(system, eps * b.tangent, sphere=eps)     # a point of V at distance eps from q0
        assert ok and abs(np.linalg.norm(xc) - eps) < 1e-12
        a = analyze(m, q=xc)
        assert (a.rank, a.type, a.local_dof) == (3, "regular", 1)
        c = a.conditioning
        assert c.rank_margin is not None and c.rank_margin > 1
        assert c.nearest_singular == pytest.approx(eps, rel=1e-3)
        assert np.linalg.norm(c.nearest_point) < 1e-9 * max(1, eps / 1e-6)   # the bifurcation point q0 = 0
        text = analysis_text(a)
        assert "WARNING" in text and f"{c.nearest_singular:.3g}" in text
        assert analysis_json(a)["conditioning"]["nearest_singular"] == pytest.approx(eps, rel=1e-3)


def test_far_from_singular_has_no_warning():
    a = analyze(pinlocal.load(pinlocal.model_path("generic_four_bar")))
    assert a.type == "regular" and "WARNING" not in analysis_text(a)
    assert a.conditioning.nearest_singular is None or a.conditioning.nearest_singular > 1e-2


def test_too_close_to_decide_is_not_certified():
    m = pinlocal.load(pinlocal.model_path("four_bar"))
    a0 = analyze(m)
    xc, _, ok = correct(LoopClosure.at(a0.mechanism), 1e-9 * a0.branches[0].tangent, sphere=1e-9)
    a = analyze(m, q=xc)
    assert ok and a.certified is False and a.notes


def test_threshold_fields_are_tolerances_and_take_effect(tmp_path):
    """The search radius, the re-centring distance and the O(s^2) gap factor are read from Tolerances."""
    from pinlocal.tolerances import Tolerances
    from pinlocal.units import dimensionless
    m = pinlocal.load(pinlocal.model_path("four_bar"))
    a0 = analyze(m)
    xc, _, ok = correct(LoopClosure.at(a0.mechanism), 1e-3 * a0.branches[0].tangent, sphere=1e-3)
    assert ok
    near = analyze(m, q=xc, tol=Tolerances(nearest_radius=1e-4))
    assert near.conditioning.nearest_singular is None          # the bifurcation is 1e-3 away, beyond 1e-4
    assert "within 0.0001 " in analysis_text(near)
    assert analysis_json(near)["tolerances"]["nearest_radius"] == 1e-4
    assert analyze(m, q=xc).conditioning.nearest_singular == pytest.approx(1e-3, rel=1e-3)
    # the constant-rank check with a zero gap allowance cannot pass: it is reported, not hidden
    # (the generic four-bar's V is curved in joint space: the gap is about s^2 times its curvature)
    generic = pinlocal.load(pinlocal.model_path("generic_four_bar"))
    strict = analyze(generic, tol=Tolerances(smooth_gap=1e-6))
    assert strict.confirmed is False and strict.certified is False and "O(s^2)" in " ".join(strict.notes)
    assert analyze(generic).confirmed is True
    # re-centring: a triangle far from the origin is moved to its centroid unless recentre forbids it
    text = open(pinlocal.model_path("flat_triangle")).read()
    for x in (2, 1, 0):          # the same triangle 1000 units from the origin (ell = 1)
        text = text.replace(f"point = [{x}, 0, 0]", f"point = [{1000 + x}, 0, 0]")
    (tmp_path / "far.toml").write_text(text)
    far = pinlocal.load(str(tmp_path / "far.toml"))
    assert dimensionless(far)[1].origin is not None
    assert dimensionless(far, recentre=1e300)[1].origin is None


# ------------------------------------------------------------------ item 8: configuration

def test_json_has_every_second_release_field():
    for name in ("four_bar", "flat_triangle", "stewart_gough"):
        p = _cli("analyze", pinlocal.model_path(name), "--json")
        assert p.returncode == 0, p.stderr
        d = json.loads(p.stdout)
        assert {"configuration", "components", "conditioning", "certified", "notes"} <= set(d)
        assert set(d["conditioning"]) == {"singular_values", "rank_margin", "nearest_singular"}
        sv = d["conditioning"]["singular_values"]
        assert sv == sorted(sv, reverse=True) and len(d["configuration"]) == d["joints"]


def test_at_and_assemble_show_the_configuration():
    path = pinlocal.model_path("generic_four_bar")
    p = _cli("analyze", path, "--at=0.05,0,0,0", "--assemble", "--json")
    assert p.returncode == 0, p.stderr
    q = json.loads(p.stdout)["configuration"]
    m = pinlocal.load(path)
    assert m.closure_residual(q) < 1e-9 and np.linalg.norm(q) > 1e-3
    at = ",".join(repr(v) for v in q)
    p = _cli("analyze", path, f"--at={at}")
    assert p.returncode == 0, p.stderr
    assert "rank J(q) = 3" in p.stdout and "J(q0)" not in p.stdout
    assert "configuration q = (" + ", ".join(f"{v:.6g}" for v in q) + ")" in p.stdout
    p = _cli("analyze", path, "--at=0.05,0,0,0", "--assemble")
    assert "configuration q0 = (" in p.stdout
