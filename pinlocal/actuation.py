"""Actuation analysis: do the inputs control the linkage at q0, and what do locked actuators allow (docs/json.md: analyze).

First order (velocity equations of Gosselin & Angeles 1990 and Zlatanov, Fenton & Benhabib 1995)
on ``K = ker J(q0)`` (seed eq. J).  With ``E`` the selector of the input rates and ``O`` the map
``dq -> `` output twists (omega first, world frame: :func:`pinlocal.bodies.body_twist_jacobian`,
:func:`pinlocal.io.frames.frame_jacobian`), every quantity is a kernel dimension of a stacked matrix:

* ``input_mobility = dim K - dim ker[J; E]``, ``output_mobility = dim K - dim ker[J; O]``;
* ``passive_dof = dim ker[J; E]`` (the motions with every input fixed);
* ``idle = dim ker[J; E; O]`` (moving neither inputs nor outputs);
* type I measure ``dim ker[J; O] - idle`` (input rates possible with the outputs fixed),
  type II measure ``passive_dof`` (documented: beyond its generic value).

The generic values are the same dimensions at points of ``V`` near ``q0``, found by projecting
points of the local parametrisation (:class:`pinlocal.local.Reduction`) or of the half-branches onto the
TRUE loops (:func:`pinlocal.motions.correct`); kernel dimensions are upper semicontinuous, so the
generic value is the smallest one seen (ranks: the largest).  ``type_I`` / ``type_II`` hold when the
measure at ``q0`` exceeds its generic value.  A constraint singularity (rank J below its generic
value, Zlatanov's "constraint singularity" of lower-mobility robots) shows as ``dim K`` above its
generic value; the text reports the output freedoms it adds.

Higher order (the seed's method).  The linkage with its inputs locked IS a linkage: re-based at
``q0`` (:func:`pinlocal.bodies.rebased`) and with the locked joints' factors deleted
(:func:`locked_linkage`).  Its full local analysis (:func:`pinlocal.analysis.analyze`) decides
whether the extra type-II motion is finite (``locked.local_dof > passive_dof_generic``: a
self-motion) or only infinitesimal, and then the order ``i`` of the first cone ``K^i`` (seed eq. Ki)
of the locked linkage that kills it (``rigidity_order``; 2: second-order rigid, "shaky").  The same
with the output bodies welded to the ground (:func:`welded_linkage`: one extra loop per output, the
tree path of the body) answers type I.  When the locked linkage keeps generic (idle) motions, and its
direct analysis is not supported, the idle motions are factored out by also fixing a slice of joints
transversal to them (a note says so; it assumes the idle motions foliate the locked linkage near q0).

Exactness: for exact models at the reference configuration the first-order dimensions at q0 are
exact (python-flint ranks); floats use the relative tolerance ``tol`` on dimensionless matrices
(lengths divided by a characteristic length of the model).  Generic values are always numerical.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any, Sequence

import flint
import numpy as np

from .analysis import Analysis
from .analysis import analyze as _analyze_core
from .bodies import body_paths, body_twist_jacobian, has_bodies, rebased
from .errors import ModelError, UnsupportedError
from .linalg import exact_rank, kernel_basis, pivots
from .local import exact_jacobian, to_fmpq
from .mechanism import Loop, Mechanism
from .continuation import LoopClosure, correct
from .motions import Motion, candidate_motions
from .units import characteristic_length
from .validate import one_line

__all__ = ["Actuation", "LockedAnalysis", "Output", "actuation_analysis", "analyze", "resolve_inputs",
           "resolve_outputs", "output_jacobian", "locked_linkage", "welded_linkage", "first_order",
           "FirstOrder", "actuation_json", "actuation_text", "self_motions"]

_SAMPLES = 6           # points of V near q0 for the generic values
_RADIUS = 0.03         # their distance from q0 in joint space (rad, or characteristic lengths)


# ----------------------------------------------------------------------------- inputs, outputs

@dataclass(frozen=True)
class Output:
    """An output: the name given, the body it denotes (``Joint.bodies``), how its twist is computed."""

    name: str
    body: str
    source: str            # "pinocchio" (frame Jacobian) or "bodies" (body graph)


def resolve_inputs(mech: Mechanism, inputs: Sequence[str] | None) -> tuple[str, ...]:
    """Input joint names: ``inputs`` if given (overrides), else the model's ``actuated`` joints."""
    names = tuple(mech.actuated) if inputs is None else tuple(inputs)
    where = mech.source or mech.name
    for a in names:
        if a not in mech.joint_names:
            raise ModelError(f"{where}: --inputs: '{a}' is not a joint of the model "
                             f"(joints: {', '.join(mech.joint_names)})")
    if len(set(names)) != len(names):
        raise ModelError(f"{where}: --inputs: a joint is named twice")
    return names


def resolve_outputs(mech: Mechanism, outputs: Sequence[str] | None) -> tuple[Output, ...]:
    """Outputs: ``outputs`` if given, else the model's ``outputs``; robots: links/frames, screw models: bodies."""
    names = tuple(getattr(mech, "outputs", ()) or ()) if outputs is None else tuple(outputs)
    where = mech.source or mech.name
    out = []
    for o in names:
        if mech.robot is not None and hasattr(mech.robot, "closures"):
            from .io.frames import frame_body
            out.append(Output(o, frame_body(mech, o), "pinocchio"))
            continue
        if not has_bodies(mech):
            raise ModelError(f"{where}: --outputs: the model names no bodies (give `bodies` for every joint)")
        paths = body_paths(mech)
        if o not in paths:
            raise ModelError(f"{where}: --outputs: '{o}' is not a body of the model (bodies: {', '.join(paths)})")
        if not paths[o].joints:
            raise ModelError(f"{where}: --outputs: '{o}' is the ground (it cannot move)")
        out.append(Output(o, o, "bodies"))
    return tuple(out)


def output_jacobian(mech: Mechanism, outputs: Sequence[Output], q: Sequence[float] | None = None) -> np.ndarray:
    """Stacked output twists per joint rate (omega first, world frame); shape ``(6 k, n)``."""
    if not outputs:
        return np.zeros((0, mech.n))
    blocks = []
    for o in outputs:
        if o.source == "pinocchio":
            from .io.frames import frame_jacobian
            blocks.append(frame_jacobian(mech, o.name, q))
        else:
            blocks.append(body_twist_jacobian(mech, o.body, q))
    return np.vstack(blocks)


# ----------------------------------------------------------------------------- first order

@dataclass(frozen=True)
class FirstOrder:
    """Kernel dimensions of the velocity equations at one configuration (module docstring).

    ``kernel`` = dim ker J, ``passive`` = dim ker[J; E], ``welded`` = dim ker[J; O] (None without
    outputs), ``idle`` = dim ker[J; E; O] (None without outputs).
    """

    kernel: int
    passive: int
    welded: int | None
    idle: int | None

    @property
    def input_mobility(self) -> int:
        return self.kernel - self.passive

    @property
    def output_mobility(self) -> int | None:
        return None if self.welded is None else self.kernel - self.welded

    @property
    def inverse_defect(self) -> int | None:
        """Input-rate freedoms with the outputs fixed (type I measure)."""
        return None if self.welded is None else self.welded - self.idle


def _prismatic(mech: Mechanism) -> np.ndarray:
    """Joints without angular part (prismatic); revolute and helical axes are unit vectors. Shape (n,) bool."""
    return np.linalg.norm(mech.screw_array()[:, :3], axis=1) < 0.5


def _length_scale(mech: Mechanism) -> float:
    """The model's characteristic length (:func:`pinlocal.units.characteristic_length`)."""
    return characteristic_length(mech)[0]


def _dimensionless(mech: Mechanism, M: np.ndarray, L: float) -> np.ndarray:
    """Rows of 6-blocks: linear parts / L; prismatic/helical-translation columns * L (joint rates in lengths)."""
    A = np.array(M, dtype=float)
    for b in range(A.shape[0] // 6):
        A[6 * b + 3:6 * b + 6] /= L
    A[:, _prismatic(mech)] *= L
    return A


def _selector(n: int, idx: Sequence[int]) -> np.ndarray:
    E = np.zeros((len(idx), n))
    for r, i in enumerate(idx):
        E[r, i] = 1.0
    return E


def first_order(mech: Mechanism, q: Sequence[float] | None, inputs: Sequence[int], outputs: Sequence[Output],
                tol: float, exact: bool = False) -> FirstOrder:
    """:class:`FirstOrder` at ``q`` (``exact``: at the reference configuration of an exact model)."""
    n = mech.n
    has_out = bool(outputs)
    if exact:
        J = exact_jacobian(mech)
        E = flint.fmpq_mat(len(inputs), n)
        for r, i in enumerate(inputs):
            E[r, i] = 1
        O = _exact_outputs(mech, outputs)

        def kdim(*blocks) -> int:
            rows = [[B[a, c] for c in range(n)] for B in blocks for a in range(B.nrows())]
            return n - (exact_rank(rows) if rows else 0)
    else:
        # dimensionless: lengths / L, prismatic rates in units of L (the selector is then e_j again)
        L = _length_scale(mech)
        J = _dimensionless(mech, mech.jacobian(q), L)
        E = _selector(n, inputs)
        O = _dimensionless(mech, output_jacobian(mech, outputs, q), L) if has_out else np.zeros((0, n))

        def kdim(*blocks) -> int:
            return int(kernel_basis(np.vstack(blocks), tol).shape[1])
    k = kdim(J)
    p = kdim(J, E) if len(inputs) else k
    w = kdim(J, O) if has_out else None
    i = (kdim(J, E, O) if len(inputs) else w) if has_out else None
    return FirstOrder(k, p, w, i)


def _exact_outputs(mech: Mechanism, outputs: Sequence[Output]) -> flint.fmpq_mat:
    """Output twists at the reference configuration, exactly: ``s_k Y_k`` on each body path."""
    n = mech.n
    M = flint.fmpq_mat(6 * len(outputs), n)
    if not outputs:
        return M
    paths = body_paths(mech)
    for b, o in enumerate(outputs):
        path = paths[o.body]
        for j, z in zip(path.joints, mech.chain_reference_screws(path)):     # s Y_j, or s a Y_m (mimic)
            for c in range(6):
                M[6 * b + c, j] += to_fmpq(z[c])
    return M


def nearby_points(a: Analysis, count: int = _SAMPLES, radius: float = _RADIUS, seed: int = 0) -> list[np.ndarray]:
    """Configurations of the TRUE ``V`` near ``q0`` (distance about ``radius``); ``[]`` when ``q0`` is isolated.

    Predictors: the half-branches (``local_dof == 1``) or the local parametrisation ``x(u)`` at random
    ``u``; each corrected onto ``f_l = I`` (Gauss-Newton).  Deterministic (fixed seed).
    """
    red = a.reduction
    if red.d == 0 or a.local_dof == 0:
        return []
    system = LoopClosure.at(a.mechanism, a.q)
    rng = np.random.default_rng(seed)
    pts: list[np.ndarray] = []
    for k in range(4 * count):
        if len(pts) >= count:
            break
        r = radius * (0.5 + rng.random())
        if a.branches:
            xp = a.branches[k % len(a.branches)].predict(r)
        else:
            u = rng.standard_normal(red.d)
            u *= r / max(float(np.linalg.norm(red.kernel @ u)), 1e-300)    # |x| ~ r (the kernel basis is not unit)
            xp = a.units.to_model(red.x_at(u))                              # the reduction is dimensionless
        x, _, ok = correct(system, xp)
        nx = float(np.linalg.norm(a.units.to_dimensionless(x)))      # rad, characteristic lengths
        if ok and 0.05 * radius < nx < 5 * radius:
            pts.append(system.q0 + x)
    return pts


# ----------------------------------------------------------------------------- locked linkages

def locked_linkage(mech: Mechanism, q: Sequence[float] | None, lock: Sequence[int]) -> Mechanism:
    """The linkage with joints ``lock`` fixed at their values in ``q``: re-based there, their factors deleted.

    Joint order of the rest is kept; loops left without joints are dropped.
    """
    base = rebased(mech, q)
    keep = [j for j in range(base.n) if j not in set(lock)]
    new = {j: k for k, j in enumerate(keep)}
    # mimic joints of a locked leader are locked with it; the others follow their leader's new index
    mkeep = [k for k, mi in enumerate(base.mimics) if mi.leader in new]
    mnew = {k: i for i, k in enumerate(mkeep)}
    loops = []
    for lp in base.loops:
        mim = lp.mimic or (-1,) * len(lp.joints)
        pos = [(new[j], s, mnew[m] if m >= 0 else -1) for j, s, m in zip(lp.joints, lp.signs, mim)
               if j in new and (m < 0 or m in mnew)]
        if pos:
            loops.append(Loop(lp.name, tuple(j for j, _, _ in pos), tuple(s for _, s, _ in pos), None,
                              tuple(m for _, _, m in pos) if lp.mimic else ()))
    mimics = tuple(replace(base.mimics[k], leader=new[base.mimics[k].leader]) for k in mkeep)
    locked_names = ", ".join(base.joints[j].name for j in lock)
    return replace(base, name=f"{base.name} (locked: {locked_names})", joints=tuple(base.joints[j] for j in keep),
                   mimics=mimics, loops=tuple(loops), limits=tuple(base.limits[j] for j in keep) if base.limits else (),
                   actuated=tuple(a for a in base.actuated if a in {base.joints[j].name for j in keep}))


def welded_linkage(mech: Mechanism, q: Sequence[float] | None, bodies: Sequence[str]) -> Mechanism:
    """The linkage with the bodies ``bodies`` welded to the ground at ``q``: one loop per body (its tree path)."""
    base = rebased(mech, q)
    paths = body_paths(base)
    loops = list(base.loops)
    for b in bodies:
        loops.append(replace(paths[b], name=f"weld {b}"))
    return replace(base, name=f"{base.name} (fixed: {', '.join(bodies)})", loops=tuple(loops))


@dataclass(frozen=True)
class LockedAnalysis:
    """The seed's local analysis of a constrained linkage (inputs locked, or outputs welded).

    Attributes
    ----------
    local_dof : int
        Real local dimension of its configuration space at q0 (idle motions included).
    type : str
        Its germ type (``type`` in docs/json.md), or ``"undetermined"``.
    rigidity_order : int or None
        When the extra first-order motion is not finite: the order ``i`` of the first ``K^i`` (seed eq.
        Ki) whose dimension is back at the generic value (2 = shaky); ``None`` otherwise.
    extra : int
        First-order motions beyond the generic value (``dim K^1 - generic``).
    finite : bool or None
        The extra motion is a real (finite) motion: ``local_dof > generic``.
    generic : int
        The generic value it is compared with.
    cone_sequence : list of (int, int or None)
        ``(i, dim K^i)`` of the analysed linkage (after factoring out idle motions, see ``slice``).
    slice : tuple of str
        Joints also fixed to factor out idle motions (empty: the locked linkage itself was analysed).
    analysis : Analysis or None
    note : str
    """

    local_dof: int
    type: str
    rigidity_order: int | None
    extra: int
    finite: bool | None
    generic: int
    cone_sequence: list = field(default_factory=list)
    slice: tuple = ()
    analysis: Any = field(default=None, repr=False, compare=False)
    note: str = ""

    def json(self) -> dict:
        return {"local_dof": int(self.local_dof), "type": self.type, "rigidity_order": self.rigidity_order}


def _slice_joints(mech: Mechanism, idle_basis: np.ndarray, exclude: Sequence[int]) -> list[int]:
    """Joints on which the idle directions (columns, shape (n, k)) project bijectively (QR pivoting)."""
    B = np.array(idle_basis, dtype=float)
    B[list(exclude), :] = 0.0
    return [int(j) for j in pivots(B.T, B.shape[1], exact=False)]


def _constrained(mech: Mechanism, q, first_dim: int, generic: int, idle_basis: np.ndarray | None,
                 build, fixed: Sequence[int], tol: float, order: int | None) -> LockedAnalysis:
    """Analyse ``build(extra_locks)``; fall back to a slice transversal to the idle motions."""
    extra = max(first_dim - generic, 0)
    attempts = [()]
    if generic > 0 and idle_basis is not None and idle_basis.shape[1] == generic:
        attempts.append(tuple(_slice_joints(mech, idle_basis, fixed)))
    last: Exception | None = None
    for sl in attempts:
        try:
            lk = build(sl)
            res = _analyze_core(lk, order=order, tol=tol, with_strata=False)
        except (UnsupportedError, np.linalg.LinAlgError) as exc:
            last = exc
            continue
        base = generic - len(sl)
        local = res.local_dof + len(sl)
        typ = res.type
        if sl and typ == "isolated":
            typ = "regular"        # the idle orbits alone: a smooth manifold of dimension `generic`
        finite = local > generic
        rig = None
        if extra > 0 and not finite:
            rig = next((i for i, dim in res.cone.sequence if dim is not None and dim <= base), None)
            if rig is None and res.cone.dimension <= base:
                rig = res.cone.order
        names = tuple(mech.joints[j].name for j in sl)
        note = (f"idle motions factored out by also fixing {', '.join(names)} (a slice transversal to them; "
                "assumes they foliate the locked linkage near q0)") if sl else ""
        return LockedAnalysis(local, typ, rig, extra, finite, generic, list(res.cone.sequence), names, res, note)
    return LockedAnalysis(first_dim, "undetermined", None, extra, None, generic,
                          note=f"local analysis of the locked linkage not supported here ({last})")


# ----------------------------------------------------------------------------- the result

@dataclass(frozen=True)
class Actuation:
    """The ``actuation`` object of ``analyze --json`` (docs/json.md) and what it rests on.

    ``at`` and ``generic`` are the :class:`FirstOrder` dimensions at q0 and at nearby points of V;
    ``locked`` / ``welded`` the higher-order analyses with inputs locked / outputs welded;
    ``type2_motion`` (n, e) the passive first-order motions at q0 beyond the generic ones (joint
    rates), ``margins`` the relative distances ``(type II, type I)`` of :func:`margins` (0 at the
    singularity), ``idle_motions`` a sparse basis (n, k) of the generic passive (idle) motions
    with the joint names each one moves; ``samples`` the number of nearby points used.
    """

    mechanism: Mechanism
    q: np.ndarray | None
    inputs: tuple
    outputs: tuple
    at: FirstOrder
    generic: FirstOrder
    generic_inverse: int | None
    samples: int
    locked: LockedAnalysis
    welded: LockedAnalysis | None
    type2_motion: np.ndarray
    type1_motion: np.ndarray
    idle_motions: np.ndarray
    idle_joints: list
    tol: float
    notes: list
    margins: tuple = (None, None)

    @property
    def type_I(self) -> bool | None:
        if self.at.inverse_defect is None:
            return None
        return self.at.inverse_defect > self.generic_inverse

    @property
    def type_II(self) -> bool:
        return self.at.passive > self.generic.passive

    @property
    def constraint(self) -> bool:
        """Rank of J below its generic value near q0 (Zlatanov's constraint singularity)."""
        return self.at.kernel > self.generic.kernel

    @property
    def uncertain(self) -> list[str]:
        """Why an answer rests on an assumption or an undecided analysis (empty: none)."""
        out = list(self.notes)
        for what, lk in (("inputs locked", self.locked), ("outputs fixed", self.welded)):
            if lk is not None and (lk.slice or lk.type == "undetermined"):
                out.append(f"{what}: {lk.note}")
        return out

    def json(self) -> dict:
        return actuation_json(self)

    def text(self) -> str:
        return actuation_text(self)


def _passive_basis(mech: Mechanism, q, inputs: Sequence[int], outputs: Sequence[Output], tol: float,
                   with_outputs: bool) -> np.ndarray:
    """Orthonormal basis (n, k) of ker[J; E] (or ker[J; E; O]) in joint rates at ``q``."""
    L = _length_scale(mech)
    blocks = [_dimensionless(mech, mech.jacobian(q), L)]
    if inputs:
        blocks.append(_selector(mech.n, inputs))
    if with_outputs and outputs:
        blocks.append(_dimensionless(mech, output_jacobian(mech, outputs, q), L))
    return _rates(mech, kernel_basis(np.vstack(blocks), tol), L)


def margins(mech: Mechanism, q, inputs: Sequence[int], outputs: Sequence[Output], generic: FirstOrder
            ) -> tuple[float | None, float | None]:
    """Distances to a type II / type I singularity at ``q``: ``sigma_k / sigma_1`` of the dimensionless
    ``[J; E]`` (``[J; O]``) with ``k = n - generic kernel dimension`` (the smallest generically non-zero one);
    0 at the singularity.  ``None`` when undefined (no outputs, or nothing to lose)."""
    from .linalg import singular_values
    L = _length_scale(mech)
    J = _dimensionless(mech, mech.jacobian(q), L)

    def ratio(M: np.ndarray, kdim: int | None) -> float | None:
        k = mech.n - kdim if kdim is not None else 0
        s = singular_values(M)
        return float(s[k - 1] / s[0]) if k >= 1 and s.size >= k and s[0] > 0 else None
    m2 = ratio(np.vstack([J, _selector(mech.n, inputs)]), generic.passive)
    m1 = (ratio(np.vstack([J, _dimensionless(mech, output_jacobian(mech, outputs, q), L)]), generic.welded)
          if outputs else None)
    return m2, m1


def _rates(mech: Mechanism, B: np.ndarray, L: float) -> np.ndarray:
    """Dimensionless kernel vectors (n, k) back to joint rates (prismatic rows * L)."""
    out = np.array(B, dtype=float)
    out[_prismatic(mech)] *= L
    return out


def _sparse_basis(B: np.ndarray, tol: float, limit: int = 4000) -> np.ndarray:
    """A basis of ``span B`` (B: (n, k)) made of vectors of minimal support (each motion with few joints).

    Minimal-support vectors (circuits) vanish on ``k - 1`` chosen coordinates of the support: all
    ``C(m, k - 1)`` choices are tried when there are at most ``limit`` of them (m: joints moved by
    some vector), then the smallest independent ones are kept; otherwise the reduced row-echelon
    basis is returned.
    """
    from itertools import combinations
    from math import comb
    n, k = B.shape
    if k == 0:
        return B
    top = float(np.max(np.abs(B)))
    support = [j for j in range(n) if np.max(np.abs(B[j])) > tol * top]
    cands = []
    if k == 1:
        cands = [B[:, 0]]
    elif comb(len(support), k - 1) <= limit:
        for T in combinations(support, k - 1):
            N = kernel_basis(B[list(T), :], tol)
            if N.shape[1] == 1:
                cands.append(B @ N[:, 0])
    cands = [v / np.max(np.abs(v)) for v in cands]
    cands.sort(key=lambda v: int(np.sum(np.abs(v) > tol)))
    chosen: list[np.ndarray] = []
    for v in cands:
        if kernel_basis(np.stack(chosen + [v], 1), tol).shape[1] == 0:       # still independent
            chosen.append(v)
            if len(chosen) == k:
                break
    if len(chosen) < k:
        R = B @ np.linalg.inv(B[pivots(B.T, k, exact=False), :])
    else:
        R = np.stack(chosen, 1)
    R[np.abs(R) < tol * max(1.0, float(np.max(np.abs(R))))] = 0.0
    return R


def _extra(B_at: np.ndarray, B_gen: np.ndarray) -> np.ndarray:
    """Directions of ``span B_at`` orthogonal to the generic ones (projected to q0); shape (n, e)."""
    if B_gen.shape[1] == 0:
        return B_at
    P = B_at - B_gen @ np.linalg.lstsq(B_gen, B_at, rcond=None)[0]
    U, s, _ = np.linalg.svd(P, full_matrices=False)
    e = B_at.shape[1] - B_gen.shape[1]
    return U[:, :max(e, 0)]


def actuation_analysis(a: Analysis, inputs: Sequence[str] | None = None, outputs: Sequence[str] | None = None, *,
                       higher_order: bool = True, order: int | None = None) -> Actuation | None:
    """The actuation analysis of an :class:`~pinlocal.analysis.Analysis` (module docstring); ``None`` without inputs.

    Parameters
    ----------
    a : Analysis
        From :func:`pinlocal.analysis.analyze` at the configuration of interest.
    inputs : sequence of str, optional
        Input joints (default: ``a.mechanism.actuated``; ``[]`` or no actuated joints: ``None``).
    outputs : sequence of str, optional
        Output bodies (robots: links/frames; screw models: body names); default: the model's outputs.
    higher_order : bool
        Also run the local analyses of the locked and welded linkages (``False``: first order only,
        ``locked`` then has type ``"not computed"``).
    """
    mech = a.mechanism
    names = resolve_inputs(mech, inputs)
    if not names:
        return None
    outs = resolve_outputs(mech, outputs)
    idx = [mech.joint_index(nm) for nm in names]
    tol = a.tol
    q = a.q                                   # model units (None: the reference configuration)
    qv = mech.configuration(q)
    at = first_order(mech, q, idx, outs, tol, exact=bool(a.exact))
    pts = nearby_points(a)
    notes: list[str] = []
    if pts:
        fos = [first_order(mech, p, idx, outs, tol) for p in pts]
        pick = lambda f: min(f(x) for x in fos)                           # noqa: E731
        gen = FirstOrder(pick(lambda x: x.kernel), pick(lambda x: x.passive),
                         None if at.welded is None else pick(lambda x: x.welded),
                         None if at.idle is None else pick(lambda x: x.idle))
        gen_inverse = None if at.welded is None else min(x.inverse_defect for x in fos)
        ref = pts[int(np.argmin([np.linalg.norm(p - qv) for p in pts]))]
    else:
        gen, ref, gen_inverse = at, None, at.inverse_defect
        notes.append("q0 is an isolated point of V: no nearby configurations, generic values are those at q0")
    B_at = _passive_basis(mech, q, idx, outs, tol, False)
    B_gen = _passive_basis(mech, ref, idx, outs, tol, False) if ref is not None else B_at
    if B_gen.shape[1] != gen.passive:
        B_gen = B_at[:, :0] if gen.passive == 0 else B_gen
    idle = _sparse_basis(B_gen, tol)
    idle_joints = [[mech.joints[j].name for j in np.nonzero(idle[:, k])[0]] for k in range(idle.shape[1])]
    type2 = _extra(B_at, B_gen) if at.passive > gen.passive else np.zeros((mech.n, 0))
    margin = margins(mech, q, idx, outs, gen)
    type1 = np.zeros((mech.n, 0))
    if outs and at.inverse_defect > gen_inverse:
        type1 = _welded_extra(mech, q, ref, outs, tol)
    if higher_order:
        locked = _constrained(mech, q, at.passive, gen.passive, B_gen,
                              lambda sl: locked_linkage(mech, q, sorted(set(idx) | set(sl))), idx, tol, order)
        welded = None
        if outs:
            Wg = _welded_basis(mech, ref, outs, tol) if ref is not None else None
            welded = _constrained(mech, q, at.welded, gen.welded, Wg,
                                  lambda sl: _weld_and_lock(mech, q, outs, sl), (), tol, order)
    else:
        locked = LockedAnalysis(at.passive, "not computed", None, max(at.passive - gen.passive, 0), None, gen.passive)
        welded = None
    return Actuation(mech, q, names, tuple(o.name for o in outs), at, gen, gen_inverse, len(pts), locked, welded,
                     type2, type1, idle, idle_joints, tol, notes, margin)


def _weld_and_lock(mech: Mechanism, q, outs: Sequence[Output], sl: Sequence[int]) -> Mechanism:
    w = welded_linkage(mech, q, [o.body for o in outs])
    return locked_linkage(w, None, sl) if sl else w


def _welded_basis(mech: Mechanism, q, outs: Sequence[Output], tol: float) -> np.ndarray:
    L = _length_scale(mech)
    M = np.vstack([_dimensionless(mech, mech.jacobian(q), L), _dimensionless(mech, output_jacobian(mech, outs, q), L)])
    return _rates(mech, kernel_basis(M, tol), L)


def _welded_extra(mech: Mechanism, q, ref, outs: Sequence[Output], tol: float) -> np.ndarray:
    B_at = _welded_basis(mech, q, outs, tol)
    B_gen = _welded_basis(mech, ref, outs, tol) if ref is not None else B_at[:, :0]
    return _extra(B_at, B_gen)


def analyze(mechanism: Mechanism, q: Sequence[float] | None = None, order: int | None = None,
            tol: float | None = None, *, inputs: Sequence[str] | None = None, outputs: Sequence[str] | None = None,
            with_strata: bool = True) -> Analysis:
    """:func:`pinlocal.analysis.analyze` plus the actuation analysis (``Analysis.actuation``, docs/json.md: analyze).

    ``inputs`` (joint names) override the model's actuated joints; ``outputs`` name output bodies
    (robots: URDF links / frames, MJCF bodies; screw models: TOML body names).  Without inputs
    ``actuation`` is ``None`` and the result is that of :func:`pinlocal.analysis.analyze`.

    Examples
    --------
    >>> import pinlocal
    >>> a = analyze(pinlocal.load(pinlocal.model_path("five_bar")), inputs=["1", "5"], outputs=["link2"])
    >>> act = a.actuation
    >>> act.at.input_mobility, act.at.output_mobility, act.type_I, act.type_II
    (2, 2, False, False)
    """
    a = _analyze_core(mechanism, q=q, order=order, tol=tol, with_strata=with_strata)
    if outputs is not None and inputs is None and not a.mechanism.actuated:
        raise ModelError(f"{mechanism.source or mechanism.name}: --outputs needs inputs "
                         "(--inputs, TOML `actuated = true` or the closure YAML's name_mot)")
    act = actuation_analysis(a, inputs, outputs, order=None)
    if act is None:
        return a
    extra = [f"actuation: {t}" for t in act.uncertain]
    return replace(a, actuation=act, notes=list(a.notes) + extra, certified=bool(a.certified and not extra))


def self_motions(act: Actuation, steps: int = 30, step_size: float = 0.025) -> list[Motion]:
    """The finite type-II motion: half-branches of the locked linkage, traced on its TRUE loops, as full configurations.

    Empty unless ``act.type_II`` and the locked linkage really moves beyond its idle motions
    (``act.locked.finite``).  Each :class:`~pinlocal.motions.Motion` has ``source = "locked"``, its
    rows are configurations of the whole linkage with the inputs (and the slice joints, if the idle
    motions were factored out) at their values in ``q0``; half-branches along idle motions are dropped.
    """
    if not (act.type_II and act.locked.finite):
        return []
    mech = act.mechanism
    fixed = sorted({mech.joint_index(nm) for nm in act.inputs} | {mech.joint_index(nm) for nm in act.locked.slice})
    lk = locked_linkage(mech, act.q, fixed)
    keep = [j for j in range(mech.n) if j not in fixed]
    q0 = mech.configuration(act.q)
    ms = candidate_motions(lk, None, steps=steps, step_size=step_size, tol=act.tol)
    idle = act.idle_motions
    out = []
    for mo in ms.motions:
        t = np.zeros(mech.n)
        t[keep] = mo.tangent
        if idle.shape[1] and np.linalg.norm(t - idle @ np.linalg.lstsq(idle, t, rcond=None)[0]) < 1e-3:
            continue                                  # an idle motion: listed, not animated
        Q = np.tile(q0, (len(mo.q), 1))
        Q[:, keep] += mo.q                            # the locked linkage is re-based at q0
        res = np.array([mech.closure_residual(qq) for qq in Q])
        out.append(Motion(f"type II {mo.label}", t / np.linalg.norm(t), mo.smooth, "locked", Q, res, mo.complete))
    return out


# ----------------------------------------------------------------------------- output

def actuation_json(act: Actuation | None) -> dict | None:
    """The ``actuation`` object of ``analyze --json`` (docs/json.md) (``None`` without inputs)."""
    if act is None:
        return None
    has_out = bool(act.outputs)
    return {"inputs": list(act.inputs), "outputs": list(act.outputs),
            "input_mobility": int(act.at.input_mobility),
            "output_mobility": int(act.at.output_mobility) if has_out else None,
            "passive_dof": int(act.at.passive), "passive_dof_generic": int(act.generic.passive),
            "idle_dof": int(act.generic.idle) if has_out else None,
            "type_I": act.type_I if has_out else None, "type_II": bool(act.type_II),
            "locked": act.locked.json()}


def moving_bodies(mech: Mechanism, q, x: np.ndarray, rtol: float = 1e-6) -> list[str]:
    """Bodies whose twist along the joint rates ``x`` (n,) is not zero (``[]`` without a body graph)."""
    if not has_bodies(mech):
        return []
    paths = body_paths(mech)
    tw = {b: body_twist_jacobian(mech, b, q) @ x for b, path in paths.items() if path.joints}
    top = max((float(np.linalg.norm(v)) for v in tw.values()), default=0.0)
    return [b for b, v in tw.items() if top > 0 and float(np.linalg.norm(v)) > rtol * top and "#" not in b]


def _joint_list(mech: Mechanism, v: np.ndarray, rtol: float = 1e-6) -> str:
    top = float(np.max(np.abs(v))) if v.size else 0.0
    parts = [f"{mech.joints[j].name} {v[j] / top:+.3g}" for j in range(v.size) if top > 0 and abs(v[j]) > rtol * top]
    return ", ".join(parts)


def _twist_text(act: Actuation, v: np.ndarray) -> str:
    outs = resolve_outputs(act.mechanism, list(act.outputs))
    O = output_jacobian(act.mechanism, outs, act.q)
    t = O @ v
    t[np.abs(t) < 1e-9 * max(float(np.max(np.abs(t))), 1e-300)] = 0.0      # display: rounding noise off
    out = []
    for k, o in enumerate(outs):
        w, u = t[6 * k:6 * k + 3], t[6 * k + 3:6 * k + 6]
        out.append(f"twist of {o.name}: omega ({', '.join(f'{x:+.3g}' for x in w)}), "
                   f"v ({', '.join(f'{x:+.3g}' for x in u)}) in the world frame")
    return "; ".join(out)


def _locked_sentence(lk: LockedAnalysis, what: str, moving: str) -> str:
    if lk.type in ("not computed",):
        return ""
    if lk.type == "undetermined":
        return f" Whether this {what} motion is finite is not decided ({lk.note})."
    if lk.finite:
        return (f" It is a FINITE motion: with {moving} the linkage really moves (self-motion; the locked "
                f"linkage has local DOF {lk.local_dof}, {lk.type}).")
    if lk.rigidity_order is not None:
        shaky = ": shaky, not a self-motion" if lk.rigidity_order == 2 else ", not a self-motion"
        return (f" The motion is only infinitesimal: it is blocked at order {lk.rigidity_order}{shaky} "
                f"(locked linkage: local DOF {lk.local_dof}, {lk.type}).")
    return f" The motion is not finite (locked linkage: local DOF {lk.local_dof}, {lk.type})."


def actuation_text(act: Actuation) -> str:
    """One paragraph a designer reads, then the numbers and the idle motions by joint names."""
    m = act.mechanism
    ins = ", ".join(act.inputs)
    outs = ", ".join(act.outputs) if act.outputs else "none given"
    at, gen = act.at, act.generic
    lines = [f"actuation: inputs {ins}; outputs {outs}"]
    par = []
    k = len(act.inputs)
    locked_s = "both inputs locked" if k == 2 else ("the input locked" if k == 1 else f"all {k} inputs locked")
    idle_s = "" if gen.passive == 0 else f" besides its {gen.passive} idle motion(s)"
    if act.type_II:
        extra = at.passive - gen.passive
        moves = ""
        if act.type2_motion.shape[1]:
            moves = (f"; the outputs move with it ({_twist_text(act, act.type2_motion[:, 0])})" if act.outputs
                     else f"; it moves joints {_joint_list(m, act.type2_motion[:, 0])}")
        par.append(f"TYPE II (parallel) singularity: with {locked_s} the linkage can still move to first order"
                   f"{idle_s} ({extra} extra direction(s){moves})."
                   + _locked_sentence(act.locked, "type-II", locked_s))
    else:
        par.append(f"No type II (parallel) singularity: with {locked_s} the linkage cannot move"
                   + (f" except for its {gen.passive} idle motion(s)." if gen.passive else "."))
    if act.type_I is None:
        par.append("Type I (serial) singularities need outputs (--outputs).")
    elif act.type_I:
        v = act.type1_motion[:, 0] if act.type1_motion.shape[1] else None
        par.append(f"TYPE I (serial) singularity: with the outputs fixed the inputs can still move "
                   f"({at.inverse_defect} input freedom(s), generically {act.generic_inverse})"
                   + (f", along joints {_joint_list(m, v)}" if v is not None else "") + "; the outputs lose "
                   "a direction of motion there."
                   + (_locked_sentence(act.welded, "type-I", "the outputs fixed") if act.welded else ""))
    else:
        par.append("No type I (serial) singularity: with the outputs fixed the inputs cannot move.")
    if act.constraint:
        par.append(f"Constraint singularity: ker J has dimension {at.kernel} here, {gen.kernel} nearby "
                   "(the loops lose constraint rank; the linkage gains freedoms).")
    lines.append("  " + " ".join(par))
    lines.append(f"  input mobility {at.input_mobility} (generic {gen.input_mobility}); output mobility "
                 f"{at.output_mobility if act.outputs else '-'} (generic {gen.output_mobility if act.outputs else '-'}); "
                 f"passive DOF {at.passive} (generic {gen.passive}); idle DOF "
                 f"{gen.idle if act.outputs else '-'} (at q0 {at.idle if act.outputs else '-'}); "
                 f"generic values from {act.samples} nearby configurations of V (tol {act.tol:.1e})")
    m2, m1 = act.margins
    if m2 is not None or m1 is not None:
        lines.append("  distance to a singularity (sigma_k / sigma_1 of the dimensionless velocity equations, 0 there): "
                     + ", ".join(t for t in (None if m2 is None else f"type II {m2:.3g}",
                                             None if m1 is None else f"type I {m1:.3g}") if t))
    lk = act.locked
    if lk.type not in ("not computed",):
        lines.append(f"  inputs locked: local DOF {lk.local_dof}, type {lk.type}, rigidity order "
                     f"{lk.rigidity_order if lk.rigidity_order is not None else '-'}; dim K^i: "
                     + ", ".join(f"K^{i} {'?' if d is None else d}" for i, d in lk.cone_sequence)
                     + (f" [{lk.note}]" if lk.note else ""))
    if act.welded is not None:
        w = act.welded
        lines.append(f"  outputs fixed: local DOF {w.local_dof} (generic {w.generic}), type {w.type}, rigidity order "
                     f"{w.rigidity_order if w.rigidity_order is not None else '-'}"
                     + (f" [{w.note}]" if w.note else ""))
    if act.idle_joints:
        label = "idle" if act.outputs else "passive (idle when the inputs determine the outputs)"
        lines.append(f"  {len(act.idle_joints)} {label} motion(s) at generic nearby points:")
        for i, js in enumerate(act.idle_joints):
            bodies = moving_bodies(m, act.q, act.idle_motions[:, i])
            lines.append(f"    {i + 1}: joints {', '.join(js)}" + (f" (turns {', '.join(bodies)})" if bodies else ""))
    lines.extend(f"  note: {t}" for t in act.notes)
    return "\n".join(one_line(line) for line in lines)     # names from the model never break a line
