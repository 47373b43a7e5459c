"""Further linkages with known answers, and invariance of the analysis.

Expected answers come from the geometry stated in each model's description (hand-derived in
models/*.toml, and classical facts: a generic planar 4-bar has one DOF, a planar 5-bar two,
a flat triangle with sides 1, 1, 2 is rigid, a Bennett 4R moves with one DOF although a generic
spatial 4R is rigid, a generic spatial 6R loop is rigid, a 7R loop has one DOF).  The
invariances are properties of V itself: a change of world frame, a relabelling of the joints
and the reversal of a loop's traversal do not change the c-space.
"""
import subprocess
import sys

import numpy as np
import pytest
import sympy as sp
from scipy.spatial.transform import Rotation

import pinlocal
from pinlocal.analysis import analyze
from pinlocal.io.toml_model import mechanism_from_dict
from pinlocal.motions import LoopClosure, correct
from pinlocal.screws import Ad


def _load(name):
    return pinlocal.load(pinlocal.model_path(name))


CASES = {
    # name: (rank, d_max, local_dof, type, cone dimension, constraint, cspace)
    "generic_four_bar": (3, 3, 1, "regular", 1, False, False),
    "parallelogram_flat": (2, 3, 1, "bifurcation", 1, True, True),
    "flat_triangle": (2, 3, 0, "isolated", 0, True, False),
    "five_bar": (3, 3, 2, "regular", 2, False, False),
    "bennett": (3, 4, 1, "regular", 1, True, False),
    "random_spatial_6r": (6, 6, 0, "isolated", 0, False, False),
    "random_spatial_7r": (6, 6, 1, "regular", 1, False, False),
    "slider_crank": (3, 3, 1, "regular", 1, False, False),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_known_linkages(name):
    a = analyze(_load(name))
    rank, dmax, ldof, typ, cdim, constraint, cspace = CASES[name]
    assert (a.rank, a.max_rank, a.local_dof, a.type, a.cone.dimension) == (rank, dmax, ldof, typ, cdim)
    assert a.differential_dof == a.mechanism.n - rank
    assert a.singularity.constraint is constraint and a.singularity.cspace is cspace
    assert a.max_rank <= a.screw_algebra_bound
    if typ == "regular":
        assert a.confirmed is True                      # Newton projection onto the true V
        if a.strata is not None and a.local_dof == a.differential_dof:
            # V smooth of dimension n - r: T_q V ⊂ ker J(q) forces rank J(q) <= r, so the rank is constant
            assert a.singularity.kinematic is False
    if ldof == 1:
        assert len(a.branches) == 2 * (2 if typ == "bifurcation" else 1)
    else:
        assert a.branches == []


def test_flat_triangle_is_second_order_rigid():
    # description: the quadratic terms rule out the infinitesimal motion: K^1 = ker J (1-dim), K^2 = {0}
    a = analyze(_load("flat_triangle"))
    assert a.cone.sequence == [(1, 1), (2, 0)]
    assert a.singularity.kinematic is False           # V = {q0} near q0


def test_parallelogram_branches_on_true_V():
    a = analyze(_load("parallelogram_flat"))
    system = LoopClosure.at(a.mechanism)
    for b in a.branches:
        assert b.smooth
        xc, res, ok = correct(system, b.predict(1e-2))
        assert ok and np.linalg.norm(xc - b.predict(1e-2)) < 1e-8
    # two distinct lines
    lines = {tuple(np.round(np.sign(b.tangent[np.argmax(np.abs(b.tangent))]) * b.tangent, 6)) for b in a.branches}
    assert len(lines) == 2


def test_at_a_regular_configuration_is_floating():
    """--at: the generic 4-bar moved along its motion to another closed configuration."""
    m = _load("generic_four_bar")
    a0 = analyze(m)
    system = LoopClosure.at(m)
    xc, res, ok = correct(system, a0.branches[0].predict(0.2))
    assert ok
    a = analyze(m, q=xc)
    assert not a.exact and a.type == "regular" and a.local_dof == 1 and a.rank == 3
    p = subprocess.run([sys.executable, "-m", "pinlocal.cli", "analyze", pinlocal.model_path("generic_four_bar"),
                        "--at=" + ",".join(repr(float(v)) for v in xc), "--json"], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert '"type":"regular"' in p.stdout and '"exact":false' in p.stdout


# ------------------------------------------------------------------ invariance

def _as_dict(m, screws=None, perm=None, loops=None):
    m = m.substituted() if m.parameters else m
    perm = list(range(m.n)) if perm is None else perm
    joints = []
    for i in perm:
        j = m.joints[i]
        s = [float(v) for v in screws[i]] if screws is not None else [str(sp.nsimplify(e)) for e in j.screw]
        joints.append({"name": j.name, "type": j.type, "screw": s})
    if loops is None:
        loops = [{"name": lp.name, "joints": [("-" if sg < 0 else "") + m.joints[k].name
                                             for k, sg in zip(lp.joints, lp.signs)]} for lp in m.loops]
    return {"name": m.name, "joint": joints, "loop": loops}


def _signature(a):
    return (a.rank, a.max_rank, a.local_dof, a.type, a.cone.order, a.cone.dimension,
            tuple(sorted(a.singularity.as_dict().items())), len(a.branches))


def _rays(a, perm=None):
    out = []
    for b in a.branches:
        t = b.tangent if perm is None else b.tangent[np.argsort(perm)]
        out.append(tuple(np.round(t, 6)))
    return sorted(out)


@pytest.mark.parametrize("name", ["four_bar", "double_watt", "bennett", "flat_triangle"])
def test_invariant_under_spatial_rigid_motion(name):
    m = _load(name)
    a0 = analyze(m)
    T = np.eye(4)
    T[:3, :3] = Rotation.random(random_state=7).as_matrix()
    T[:3, 3] = [0.4, -1.1, 0.7]
    Y = (m.substituted() if m.parameters else m).screw_array() @ Ad(T).T      # Ad_T Y_i, all joints
    a1 = analyze(mechanism_from_dict(_as_dict(m, screws=Y)))
    assert not a1.exact
    assert _signature(a1) == _signature(a0)
    assert _rays(a1) == _rays(a0)              # joint-space rays do not depend on the world frame


@pytest.mark.parametrize("name", ["four_bar", "double_watt"])
def test_invariant_under_relabelling(name):
    m = _load(name)
    a0 = analyze(m)
    perm = list(np.random.default_rng(3).permutation(m.n))
    a1 = analyze(mechanism_from_dict(_as_dict(m, perm=perm)))
    assert a1.exact
    assert _signature(a1) == _signature(a0)
    assert _rays(a1, perm) == _rays(a0)


@pytest.mark.parametrize("name,loop", [("four_bar", 0), ("double_watt", 1), ("double_watt", 0)])
def test_invariant_under_loop_reversal(name, loop):
    m = _load(name)
    a0 = analyze(m)
    mm = m.substituted() if m.parameters else m
    loops = []
    for l, lp in enumerate(mm.loops):
        seq = [(k, s) for k, s in zip(lp.joints, lp.signs)]
        if l == loop:
            seq = [(k, -s) for k, s in reversed(seq)]          # f_l^-1: same zero set
        loops.append({"name": lp.name, "joints": [("-" if s < 0 else "") + mm.joints[k].name for k, s in seq]})
    a1 = analyze(mechanism_from_dict(_as_dict(m, loops=loops)))
    assert _signature(a1) == _signature(a0)
    assert _rays(a1) == _rays(a0)


# ------------------------------------------------------------------ flat 4-bars, hand-derived rule

from hypothesis import given, settings, strategies as st   # noqa: E402


@settings(max_examples=25, deadline=None)
@given(st.lists(st.integers(-6, 6), min_size=4, max_size=4, unique=True))
def test_flat_four_bars(xs):
    """A planar 4R loop with its four joints on a line (at x = xs) is a change-point linkage at its flat
    configuration: two smooth branches cross (bifurcation), unless the longest link is as long as the
    other three together -- then the flat configuration is the only one (isolated).  Classical geometry
    (Grashof / triangle inequality of the closed chain), independent of the computation."""
    d = {"name": "flat 4-bar", "joint": [{"name": str(i + 1), "axis": [0, 0, 1], "point": [x, 0, 0]}
                                         for i, x in enumerate(xs)],
         "loop": [{"name": "L", "joints": ["1", "2", "3", "4"]}]}
    a = analyze(mechanism_from_dict(d))
    lengths = [abs(xs[(i + 1) % 4] - xs[i]) for i in range(4)]
    rigid = 2 * max(lengths) == sum(lengths)
    assert a.rank == 2 and a.max_rank == 3
    if rigid:
        assert (a.type, a.local_dof, a.branches) == ("isolated", 0, [])
    else:
        assert (a.type, a.local_dof, len(a.branches)) == ("bifurcation", 1, 4)
        assert all(b.smooth for b in a.branches)
        system = LoopClosure.at(a.mechanism)
        for b in a.branches:
            xp = b.predict(1e-3)
            xc, res, ok = correct(system, xp)
            assert ok and np.linalg.norm(xc - xp) < 1e-6 * np.linalg.norm(xp)   # O(|x|^(nu+1))
