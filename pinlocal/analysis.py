"""Local mobility and singularity analysis at a configuration (docs/json.md: analyze, seed sections 2-4).

:func:`analyze` combines

* units first: the model is made dimensionless with its characteristic length
  (:mod:`pinlocal.units`) before any rank or zero decision;
* the rank ``r`` of ``J(q0)`` (exact for rational models), the maximal rank ``d_max`` of
  ``J`` over ``V^n`` for the open chains (:mod:`pinlocal.maxrank`: exact for rational models,
  numerical at random configurations otherwise) and the screw-algebra upper bound of the seed's remark;
* when ``r = d_max``: the constant-rank theorem (``V`` is a smooth manifold of dimension ``n - r``
  at ``q0``; no series), checked by projecting a kernel direction onto the true ``V``;
* otherwise the reduction :func:`pinlocal.local.reduce` (bifurcation equations in ``d = n - r`` kernel
  coordinates) and the real germ :func:`pinlocal.local.germ`: real local dimension
  (``local_dof``), real half-branches with unit tangent rays, type, components;
* the kinematic tangent cone :func:`pinlocal.cones.tangent_cone` (seed eqs. CqV, Ki);
* the seed's singularity notions applied literally: *constraint* (``rank < d_max``),
  *c-space* (``V`` not a smooth manifold at ``q0``; an isolated point is a 0-manifold),
  *kinematic* (``n - rank J`` not locally constant on ``V``, decided from the rank strata of
  :func:`pinlocal.strata.rank_strata`; ``True`` when c-space singular, as the seed proves,
  and ``None`` = undecided);
* the conditioning of the rank decision (:mod:`pinlocal.conditioning`) and whether the answer is
  certified (``False`` with notes when it rests on an order or a check that did not confirm it).

The approximation order ``nu`` is raised automatically (4, 5, 6, 8, 12, 16; for ``d >= 3``
3, 5, 6) until two consecutive orders give the same determined answer; ``approximation_order``
is the first of the two.  For ``d >= 3`` bifurcation equations vanishing through order 3 are
accepted at once (regular, then confirmed numerically on the true ``V``).  ``V^nu`` itself (eq. Vk) is available as a polynomial system, :func:`approximation`.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, Sequence

import flint
import numpy as np

from .budget import checkpoint
from .cones import TangentCone, tangent_cone
from .errors import UnsupportedError
from .conditioning import Conditioning, conditioning
from .expansion import expand, poly_to_sympy
from .local import Germ, HalfBranch, Reduction, germ, reduce
from .local.germ_types import GermType
from .local.splitting import SplitGerm, _type_of, germ_components
from .maxrank import _screws_exact, max_rank, max_rank_exact, max_rank_float, screw_algebra_bound
from .linalg import numerical_rank
from .mechanism import Mechanism
from .continuation import LoopClosure, correct
from .products import loop_groups, product_components, product_sequence, strata_dimension, sub_mechanism
from .rings import is_zero
from .tolerances import Tolerances
from .units import Units, dimensionless
from .validate import free_joints, one_line

__all__ = ["Branch", "Singularity", "Analysis", "analyze", "max_rank", "screw_algebra_bound", "LocalSystem", "approximation"]

_SCHEDULE_2D = (4, 5, 6, 8, 12, 16)
_SCHEDULE_HIGH = (3, 5, 6)     # d >= 3: stop at 3 when the bifurcation equations vanish (regular)
_SCHEDULE_MORE = (8, 10)       # d >= 3: orders tried when the true V does not confirm the answer
_SCHEDULE_MORE_2D = (20,)


@dataclass(frozen=True)
class BranchPoint:
    """``s -> x(u(s))``: a half-branch's point in joint displacements (a plain object, so analyses pickle).

    ``x(u) / scale`` with the reduction's ``x(u)`` (:meth:`Reduction.x_at`) and the
    half-branch's ``u(s)`` (:meth:`HalfBranch.point`); ``scale`` converts the
    dimensionless lengths back to the model's units.
    """

    reduction: Any
    half: Any
    scale: Any

    def __call__(self, s: float) -> np.ndarray:
        return self.reduction.x_at(self.half.point(s)) / self.scale


@dataclass(frozen=True)
class Branch:
    """A real half-branch of ``V`` leaving ``q0`` (when ``local_dof == 1``).

    Attributes
    ----------
    tangent : ndarray of shape (n,)
        Unit tangent ray in joint space (limit of the secant directions).
    smooth : bool
        The branch it belongs to is an analytic curve through ``q0``.
    ramification : int
        Puiseux ramification index of the branch in the kernel coordinates (1 iff smooth).
    """

    tangent: np.ndarray
    smooth: bool
    ramification: int
    _point: Callable[[float], np.ndarray] = field(repr=False, compare=False, default=None)

    def predict(self, s: float) -> np.ndarray:
        """Approximate joint displacement ``x`` on the half-branch at parameter ``s > 0`` (shape ``(n,)``).

        From the local parametrisation (Puiseux series in the kernel coordinates mapped through
        ``x(u)``); ``|x|`` is proportional to ``s`` to first order.  Use as predictor for a corrector.
        """
        return self._point(float(s))


@dataclass(frozen=True)
class Singularity:
    """The seed's three singularity notions at ``q0`` (section 2), the ``singularity`` object of ``analyze --json`` (docs/json.md).

    Attributes
    ----------
    constraint : bool
        ``rank J(q0) < d_max`` (a constraint singularity).
    kinematic : bool or None
        The differential DOF ``n - rank J`` is not constant on ``V`` near ``q0``; ``None`` when
        undecided (rank strata not computed, or ``V`` and ``L_{r+1}`` of the same dimension).
    cspace : bool
        ``V`` is not a smooth manifold at ``q0`` (a c-space singularity).
    """

    constraint: bool
    kinematic: bool | None
    cspace: bool

    def as_dict(self) -> dict[str, bool | None]:
        """``{"constraint", "kinematic", "cspace"}`` in this order (the JSON object)."""
        return {"constraint": self.constraint, "kinematic": self.kinematic, "cspace": self.cspace}


@dataclass(frozen=True)
class Analysis:
    """Result of :func:`analyze` (the fields of docs/json.md: analyze and the objects behind them)."""

    mechanism: Mechanism
    q: np.ndarray | None
    exact: bool
    tol: float
    closure_residual: float
    rank: int
    max_rank: int
    screw_algebra_bound: int
    differential_dof: int
    local_dof: int
    approximation_order: int
    cone: TangentCone
    branches: list
    type: GermType
    singularity: Singularity
    rank_strata: list
    strata: Any
    reduction: Reduction
    germ: Germ
    confirmed: bool | None
    notes: list
    configuration: np.ndarray = None
    components: list = field(default_factory=list)
    conditioning: Conditioning | None = None
    certified: bool = True
    units: Units | None = None
    label: str = "q0"
    tolerances: Tolerances = Tolerances()
    actuation: Any = None          # pinlocal.actuation.Actuation when inputs are known (docs/json.md: analyze)

    def _repr_html_(self) -> str:
        """Notebooks show an analysis as its summary table (:func:`pinlocal.report.analysis_html`).

        The notebook protocol wants the method on the object; the table itself is drawn by the
        report layer, which does not import this module (so this call creates no cycle).
        """
        from .report.analysis import analysis_html
        return analysis_html(self)


# --------------------------------------------------------------------------- ranks

# --------------------------------------------------------------------------- analysis

def _summary(g: Germ) -> tuple:
    return (g.local_dimension, g.type, len(g.half_branches), tuple(sorted(h.smooth for h in g.half_branches)),
            g.cone_order, g.cone_dimension)


def _confirm_regular(mech: Mechanism, red: Reduction, q: np.ndarray | None, tols: Tolerances) -> bool:
    """Newton-project points ``x(s a)`` of the parametrisation onto the TRUE ``V``: the gap must be tiny."""
    system = LoopClosure.at(mech, q)
    for k in range(red.d):
        a = np.zeros(red.d)
        a[k] = 1.0
        for s in (1e-2,):
            xp = red.x_at(s * a)
            xc, res, ok = correct(system, xp, tol=tols.residual)
            if not ok or np.linalg.norm(xc - xp) > tols.projection * s * max(1.0, np.linalg.norm(xp) / s):
                return False
    return True


def _confirm_smooth(mech: Mechanism, red: Reduction, tols: Tolerances, directions: int = 1, s: float = 1e-3) -> bool:
    """Independent check of the constant-rank answer: points ``q0 + s k`` (``k`` in ``ker J``) project onto
    the true ``V`` with a gap ``<= Tolerances.smooth_gap * s^2`` (dimensionless units; random kernel directions)."""
    system = LoopClosure.at(mech, red.q)
    rng = np.random.default_rng(7)
    for _ in range(min(directions, red.d)):
        k = red.kernel @ rng.normal(size=red.d)
        xp = s * k / np.linalg.norm(k)
        xc, _, ok = correct(system, xp)
        if not ok or np.linalg.norm(xc - xp) > tols.smooth_gap * s * s:
            return False
    return True


def _regular_germ(d: int) -> Germ:
    """``V`` smooth of dimension ``d`` at ``q0`` in the kernel coordinates (``d = 0``: isolated)."""
    if d == 0:
        return Germ.isolated(0, 1)
    hb = []
    if d == 1:
        hb = [HalfBranch(np.array([1.0]), True, 1, np.array([[0.0, 1.0]])),
              HalfBranch(np.array([-1.0]), True, 1, np.array([[0.0, -1.0]]))]
    return Germ.regular(d, 1, half_branches=hb)


def _confirm_pieces(mech: Mechanism, red: Reduction, gm: SplitGerm, tols: Tolerances, s: float = 1e-3) -> bool:
    """Newton-project sample points of every piece (through ``x(u)``) onto the TRUE ``V``: the gap must be tiny."""
    system = LoopClosure.at(mech, red.q)
    for u in gm.samples(s):
        xp = red.x_at(u)
        xc, _, ok = correct(system, xp, tol=tols.residual)
        scale = max(float(np.linalg.norm(u)), 1e-300)
        if not ok or np.linalg.norm(xc - xp) > tols.projection * scale:
            return False
    return True


def _confirm(mech: Mechanism, red: Reduction, gm: Germ, tols: Tolerances) -> bool | None:
    """The check on the true ``V`` an answer resting on the truncation needs (``None``: none needed)."""
    if isinstance(gm, SplitGerm) and gm.method in ("sheets", "product", "union") and gm.sampler is not None:
        return _confirm_pieces(mech, red, gm, tols)
    if gm.type == "regular" and gm.min_order is None and red.d > 0:
        return _confirm_regular(mech, red, red.q, tols)
    return None


def _series_germ(mech: Mechanism, q: np.ndarray | None, order: int | None, tols: Tolerances,
                 first: Reduction, notes: list) -> tuple[Reduction, Germ, bool | None]:
    """The seed's way: raise the order until two consecutive orders give the same germ (module docstring).

    An answer that rests on the truncation (vanishing bifurcation equations, smooth sheets) must
    also survive the Newton projection onto the true ``V``; otherwise higher orders are tried
    (:data:`_SCHEDULE_MORE`) and, if none is confirmed, the germ is refused (never "regular"
    against the evidence).
    """
    if order is not None:
        schedule = (int(order),)
    else:
        schedule = _SCHEDULE_2D if first.d <= 2 else _SCHEDULE_HIGH
    prev = None
    result = None
    last_red = None
    last_err: Exception | None = None
    for K in schedule:
        checkpoint("order", K)       # cooperative --max-seconds (pinlocal.budget)
        red = reduce(mech, K, q=q, tol=tols, previous=last_red)
        last_red = red
        try:
            gm = germ(red.g, red.d, K, red.exact, tols)
        except UnsupportedError as exc:
            last_err = exc
            prev = None
            continue
        if prev is not None and _summary(prev[1]) == _summary(gm):
            result = prev
            break
        prev = (red, gm)
        if len(schedule) == 1 or (red.d >= 3 and gm.min_order is None and order is None):
            result = prev
            break
    if result is None:
        if prev is None:
            raise last_err if last_err else UnsupportedError("no order determined the germ")
        result = prev
    red, gm = result
    if len(schedule) > 1 and result is prev and order is None and schedule[-1] == red.order:
        notes.append(f"answer determined at order {red.order} but not re-confirmed at a higher order")
    confirmed = _confirm(mech, red, gm, tols)
    if confirmed is False and last_red.order > red.order:
        # the agreeing higher order carries a longer x(u): confirm with it before raising further
        try:
            gm_last = germ(last_red.g, last_red.d, last_red.order, last_red.exact, tols)
        except UnsupportedError:
            gm_last = None
        if gm_last is not None and _summary(gm_last) == _summary(gm) and _confirm(mech, last_red, gm_last, tols):
            return last_red, gm_last, True
    if confirmed is False:
        tried = [red.order]
        more = [K for K in (_SCHEDULE_MORE_2D if red.d <= 2 else _SCHEDULE_MORE) if K > last_red.order]
        for K in ([] if order is not None else more):
            red2 = reduce(mech, K, q=q, tol=tols, previous=last_red)
            last_red = red2
            tried.append(K)
            try:
                gm2 = germ(red2.g, red2.d, K, red2.exact, tols)
            except UnsupportedError:
                continue
            if _confirm(mech, red2, gm2, tols) is not False:
                notes.append(f"order raised to {K}: the answer at order {red.order} did not survive the "
                             "Newton projection onto the true V")
                return red2, gm2, _confirm(mech, red2, gm2, tols)
        what = ("V is smooth" if gm.type == "regular" else
                f"V is a union of {len(germ_components(gm))} smooth pieces")
        raise UnsupportedError(
            f"{mech.source or mech.name}: the bifurcation equations through order {max(tried)} say {what}, "
            "but points of those pieces do not project onto the true V (Newton); not decided")
    return red, gm, confirmed


def analyze(mechanism: Mechanism, q: Sequence[float] | None = None, order: int | None = None,
            tol: "float | Tolerances | None" = None, *, with_strata: bool = True) -> Analysis:
    """Local analysis of ``V`` at ``q`` (docs/json.md: analyze).

    Parameters
    ----------
    mechanism : Mechanism
    q : array_like (n,), optional
        Configuration (default: the mechanism's ``q0``); must close the loops.
    order : int, optional
        Fixed approximation order ``nu``; default: automatic (module docstring).
    tol : float or Tolerances, optional
        Relative tolerance of floating rank / zero decisions (default
        :data:`pinlocal.tolerances.DEFAULT_TOL`); a :class:`~pinlocal.tolerances.Tolerances`
        sets every threshold.  Reported as ``Analysis.tolerances``.
    with_strata : bool
        Compute the rank strata (:func:`pinlocal.strata.rank_strata`) and decide the
        kinematic flag from them (default); ``False`` skips them (``strata`` is then ``None``).

    Returns
    -------
    Analysis

    Examples
    --------
    >>> import pinlocal
    >>> a = analyze(pinlocal.load(pinlocal.model_path("double_watt")))
    >>> a.rank, a.max_rank, a.local_dof, a.type, a.cone.dimension
    (8, 9, 1, 'cusp', 0)
    """
    original = mechanism.substituted() if mechanism.parameters else mechanism
    tols = Tolerances.coerce(tol)
    tol = tols.rank
    mech, units = dimensionless(original, tols.recentre)
    qd = units.to_dimensionless(q)
    first = reduce(mech, 1, q=qd, tol=tols)
    bound = screw_algebra_bound(mech, first.q, tol)
    if _screws_exact(mech):
        d_max = max_rank_exact(mech, bound=bound)
    else:
        d_max = max_rank_float(mech, tol)
    d_max = max(d_max, first.rank)
    notes: list[str] = []
    notes.extend(mech.notes)          # what the loader changed (floating axes normalised)
    free = free_joints(mech)
    if free:
        notes.append(f"joint(s) {', '.join(one_line(f) for f in free)} lie in no loop: serial joints that move "
                     "freely, each adding one to the differential and the local DOF")
    cond = conditioning(mech, first.q, first.rank, first.exact, tol, radius=tols.nearest_radius)
    if first.rank == d_max:
        # constant-rank theorem: rank J = d_max near q0 (lower semicontinuity), so V is a smooth
        # manifold of dimension n - r there; no series needed
        red, gm = first, _regular_germ(first.d)
        confirmed = _confirm_smooth(mech, red, tols) if red.d > 0 else None
        if confirmed is False:
            notes.append("numerical check: points of q0 + ker J do not project onto V with an O(s^2) gap")
    else:
        groups, free = loop_groups(original)
        if len(groups) + len(free) > 1:
            return _product_analysis(original, q, order, tols, with_strata, groups, free, first, units,
                                     bound, cond)
        red, gm, confirmed = _series_germ(mech, first.q, order, tols, first, notes)
        notes.extend(getattr(gm, "notes", ()))      # what a split germ rests on (numerical factoring, ...)
    cone = tangent_cone(red, gm)
    scale = units.scale()
    branches = []
    for h in gm.half_branches:
        v = (red.kernel @ h.tangent) / scale
        branches.append(Branch(v / np.linalg.norm(v), bool(h.smooth), int(h.ramification),
                               _point=BranchPoint(red, h, scale)))
    cspace = gm.type not in ("regular", "isolated")
    constraint = red.rank < d_max
    strata: list = []
    sr = None
    kinematic: bool | None = True if cspace else None   # a c-space singularity is always kinematic
    if not constraint:
        kinematic = False          # rank d_max is locally constant (lower semicontinuity)
    if with_strata:
        from .strata import rank_strata
        try:
            sr = rank_strata(mech, red, tol=tols, max_rank=d_max)
        except UnsupportedError as exc:      # the germ of V is decided; say which L_k is not
            notes.append(f"rank strata not decided ({exc}); rank_strata omitted")
        else:
            strata = [(int(k), int(dim)) for k, dim in sr.strata]
            if sr.kinematic is not None:
                kinematic = bool(sr.kinematic) or cspace
    if gm.type == "isolated" and sr is None:
        kinematic = False          # V = {q0} near q0: the differential DOF is trivially constant on it
    certified = _certified(red, cond, confirmed, notes, tols)
    if original.limits or original.mimics:
        # informative: the analysis is local and does not use the limits (pinlocal.limits)
        from .limits import limit_notes
        motions = [b.tangent for b in branches] or [s * (red.kernel[:, k] / scale) for k in range(red.d)
                                                      for s in (1.0, -1.0)]
        notes.extend(limit_notes(original, None if red.q is None else units.to_model(red.q), motions))
    configuration = units.to_model(mech.configuration(red.q))
    robot = getattr(original, "robot", None)
    if robot is not None and hasattr(robot, "original_configuration"):
        configuration = np.asarray(robot.original_configuration(configuration), dtype=float)
    return Analysis(mechanism=original, q=None if red.q is None else units.to_model(red.q), exact=red.exact,
                    tol=tol, closure_residual=red.residual,
                    rank=red.rank, max_rank=d_max, screw_algebra_bound=bound, differential_dof=red.d,
                    local_dof=gm.local_dimension, approximation_order=red.order, cone=cone,
                    branches=branches, type=gm.type,
                    singularity=Singularity(constraint=bool(constraint), kinematic=kinematic, cspace=bool(cspace)),
                    rank_strata=strata, strata=sr, reduction=red, germ=gm, confirmed=confirmed,
                    notes=notes, configuration=configuration, components=germ_components(gm),
                    conditioning=cond, certified=certified, units=units, tolerances=tols)


def _product_analysis(original: Mechanism, q: Sequence[float] | None, order: int | None, tols: Tolerances,
                      with_strata: bool, groups: list, free: list, first: Reduction, units: Units,
                      bound: int, cond: Conditioning) -> Analysis:
    """Loops sharing no joints (:mod:`pinlocal.products`): analyse every group, combine into one answer."""
    qm = None if q is None else np.asarray(q, dtype=float)
    subs = []
    for joints, loops in groups:
        sub = sub_mechanism(original, joints, loops)
        subs.append((joints, analyze(sub, q=None if qm is None else qm[joints], order=order, tol=tols,
                                     with_strata=with_strata)))
    nf = len(free)
    comps = product_components([a.components for _, a in subs], nf)
    typ = _type_of(comps)
    dof = sum(a.local_dof for _, a in subs) + nf
    rank = sum(a.rank for _, a in subs)
    d_max = sum(a.max_rank for _, a in subs)
    notes = [f"loops in {len(subs)} groups sharing no joints{' and %d free joint(s)' % nf if nf else ''}: "
             "V is the product of their germs"]
    for _, a in subs:
        notes.extend(f"[{a.mechanism.name}] {t}" for t in a.notes)
    branches = []
    if dof == 1:
        for joints, a in subs:
            for b in a.branches:
                t = np.zeros(original.n)
                t[joints] = b.tangent

                def point(s, b=b, joints=joints):
                    x = np.zeros(original.n)
                    x[joints] = b.predict(s)
                    return x
                branches.append(Branch(t, b.smooth, b.ramification, _point=point))
    seq, top = product_sequence([a.cone.sequence for _, a in subs], nf)
    cone = TangentCone(max(a.cone.order for _, a in subs), sum(a.cone.dimension for _, a in subs) + nf,
                       [], [], seq, all(a.cone.full for _, a in subs))
    kins = [a.singularity.kinematic for _, a in subs]
    kinematic = True if any(k is True for k in kins) else (False if all(k is False for k in kins) else None)
    strata = []
    if with_strata and all(a.rank_strata or a.rank == a.max_rank for _, a in subs):
        facs = [(a.rank, a.max_rank, a.local_dof, dict(a.rank_strata)) for _, a in subs]
        for k in range(rank + 1, d_max + 1):
            dim = strata_dimension(k, facs, nf)
            if dim is None:
                strata = []
                break
            strata.append((k, dim))
    gm = SplitGerm(local_dimension=dof, half_branches=[], type=typ,
                   order=max(a.approximation_order for _, a in subs), min_order=None, cone_lines=[],
                   cone_order=cone.order, cone_dimension=cone.dimension, d=first.d, sequence=seq,
                   components=tuple(comps), method="product")
    confs = [a.confirmed for _, a in subs]
    confirmed = False if any(c is False for c in confs) else (True if any(c for c in confs) else None)
    configuration = units.to_model(first.mechanism.configuration(first.q))
    return Analysis(mechanism=original, q=None if first.q is None else units.to_model(first.q), exact=first.exact,
                    tol=tols.rank, closure_residual=max(a.closure_residual for _, a in subs),
                    rank=rank, max_rank=d_max, screw_algebra_bound=bound, differential_dof=original.n - rank,
                    local_dof=dof, approximation_order=max(a.approximation_order for _, a in subs), cone=cone,
                    branches=branches, type=typ,
                    singularity=Singularity(constraint=rank < d_max, kinematic=kinematic,
                                            cspace=typ not in ("regular", "isolated")),
                    rank_strata=strata, strata=None, reduction=first, germ=gm, confirmed=confirmed,
                    notes=notes, configuration=configuration, components=comps, conditioning=cond,
                    certified=all(a.certified for _, a in subs), units=units, tolerances=tols)


def _certified(red: Reduction, cond: Conditioning, confirmed: bool | None, notes: list, tols: Tolerances) -> bool:
    """``False`` (with a note) when the answer rests on an order or a check that did not confirm it."""
    tol, close = tols.rank, tols.rank_close
    ok = True
    if confirmed is False:
        ok = False
    if any(t.startswith("answer determined at order") for t in notes):
        ok = False
    if cond.rank_margin is not None and cond.rank_margin < close:
        notes.append(f"rank decision close to the tolerance: sigma_r / sigma_1 = "
                     f"{cond.rank_margin * tol:.3g} against tol {tol:.1e}")
        ok = False
    s = cond.singular_values
    if not red.exact and numerical_rank(None, tol / close, s=s) > red.rank:
        notes.append(f"largest neglected singular value sigma_{red.rank + 1} / sigma_1 = {s[red.rank] / s[0]:.3g} "
                     f"is within a factor {close:g} of the tolerance {tol:.1e}")
        ok = False
    return ok


# --------------------------------------------------------------------------- V^nu

@dataclass(frozen=True)
class LocalSystem:
    """``V^nu`` (seed eq. Vk): the non-zero entries of the partial sums ``T_1 + ... + T_nu`` of every loop.

    Attributes
    ----------
    nu : int
    polynomials : list
        Ring elements of the expansion (exact ``fmpq_mpoly`` or ``FPoly``), duplicates
        (also up to sign) removed, in loop / row / column order.
    expansion : Expansion
    """

    nu: int
    polynomials: list
    expansion: Any
    _joints: list = field(repr=False, default_factory=list)

    def sympy(self) -> list:
        return [poly_to_sympy(self.expansion, p, j) for p, j in zip(self.polynomials, self._joints)]

    def text(self) -> str:
        import sympy as sp
        return "V^%d = V(\n  " % self.nu + ",\n  ".join(str(sp.factor(e)) for e in self.sympy()) + "\n)"

    def latex(self) -> str:
        import sympy as sp
        xs = sp.symbols(f"x1:{self.expansion.mechanism.n + 1}")
        names = {x: sp.Symbol(f"x_{{{i + 1}}}") for i, x in enumerate(xs)}
        body = ",\\\\\n& ".join(sp.latex(sp.factor(e).subs(names)) for e in self.sympy())
        return "\\begin{align*}\nV^{%d}_{\\mathbf{q}_0} = \\mathbf{V}\\big(& %s\\big)\n\\end{align*}" % (self.nu, body)


def approximation(mechanism: Mechanism, nu: int, q: Sequence[float] | None = None) -> LocalSystem:
    """The polynomial system of ``V^nu`` (seed eq. Vk) from the engine's partial sums.

    Examples
    --------
    >>> import pinlocal
    >>> s = approximation(pinlocal.load(pinlocal.model_path("four_bar")), 1)
    >>> [str(e) for e in s.sympy()]
    ['-x1 - x2 - x3 - x4', '-L*x1 - 2*L*x2 - L*x3']
    """
    e = expand(mechanism, nu, q=q)
    polys, joints, seen = [], [], []
    for l, loop in enumerate(e.mechanism.loops):
        S = e.partial_sum(l, nu)
        for a in range(3):
            for b in range(4):
                p = S[a][b]
                if is_zero(p):
                    continue
                if any(_same_up_to_sign(p, o) for o in seen):
                    continue
                seen.append(p)
                polys.append(p)
                joints.append(loop.joints)
    return LocalSystem(nu, polys, e, joints)


def _same_up_to_sign(p: Any, o: Any) -> bool:
    if isinstance(p, flint.fmpq_mpoly) and isinstance(o, flint.fmpq_mpoly):
        return p == o or p == -o
    return False
