"""Local mobility and singularity analysis at a configuration (SPEC 5.2, seed sections 2-4).

:func:`analyze` combines

* the rank ``r`` of ``J(q0)`` (exact for rational models), the maximal rank ``d_max`` of
  ``J`` over ``V^n`` for the open chains (numerical rank at random configurations, which need
  not close the loops) and the screw-algebra upper bound of the seed's remark;
* the reduction :func:`pinlocal.local.reduce` (bifurcation equations in ``d = n - r`` kernel
  coordinates) and the real germ :func:`pinlocal.local.germ`: real local dimension
  (``local_dof``), real half-branches with unit tangent rays, type;
* the kinematic tangent cone :func:`pinlocal.cones.tangent_cone` (seed eqs. CqV, Ki);
* the seed's singularity notions applied literally: *constraint* (``rank < d_max``),
  *c-space* (``V`` not a smooth manifold at ``q0``; an isolated point is a 0-manifold),
  *kinematic* (``n - rank J`` not locally constant on ``V``, decided from the rank strata of
  :func:`pinlocal.strata.rank_strata` when that module is present; otherwise ``True`` when
  c-space singular, as the seed proves, and ``None`` = undecided).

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
import sympy as sp

from .cones import TangentCone, linear_forms_text, tangent_cone
from .errors import ModelError, UnsupportedError
from .expansion import expand
from .linalg import exact_rank, numerical_rank
from .local import Germ, Reduction, germ, reduce, to_fmpq
from .mechanism import Mechanism
from .screws import lie_closure
from .tolerances import DEFAULT_TOL, Tolerances

__all__ = ["Branch", "Analysis", "analyze", "analysis_json", "analysis_text", "max_rank",
           "screw_algebra_bound", "LocalSystem", "approximation"]

_SCHEDULE_2D = (4, 5, 6, 8, 12, 16)
_SCHEDULE_HIGH = (3, 5, 6)     # d >= 3: stop at 3 when the bifurcation equations vanish (regular)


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
class Analysis:
    """Result of :func:`analyze` (the fields of SPEC 5.2 and the objects behind them)."""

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
    type: str
    singularity: dict
    rank_strata: list
    strata: Any
    reduction: Reduction
    germ: Germ
    confirmed: bool | None
    notes: list
    tolerances: Tolerances = Tolerances()
    actuation: Any = None          # pinlocal.actuation.Actuation when inputs are known (SPEC 5.2)


# --------------------------------------------------------------------------- ranks

def max_rank(mechanism: Mechanism, samples: int = 4, tol: float | None = None, seed: int = 0) -> int:
    """``d_max``: maximal rank of ``J(q)`` over ``V^n`` (the open chains; seed section 2).

    Numerical rank (singular values above ``tol * s_max``) at ``samples`` random
    configurations in ``[-pi, pi]^n``; the loops need not close there.
    """
    tol = DEFAULT_TOL if tol is None else tol
    m = mechanism.substituted() if mechanism.parameters else mechanism
    rng = np.random.default_rng(seed)
    best = 0
    for _ in range(samples):
        J = m.jacobian(rng.uniform(-np.pi, np.pi, m.n))
        best = max(best, numerical_rank(J, tol))
    return best


def screw_algebra_bound(mechanism: Mechanism, q: Sequence[float] | None = None, tol: float | None = None) -> int:
    """Upper bound of ``d_max``: ``min(n, sum_l dim alg_l)`` with ``alg_l`` the involutive closure of loop ``l``'s screws.

    The closure of ``span(Y_i, [Y_i, Y_j], [Y_i, [Y_j, Y_k]], ...)`` (seed's remark in section 2);
    exact for rational models.
    """
    m = mechanism.substituted() if mechanism.parameters else mechanism
    exact = m.exact and q is None
    tol = DEFAULT_TOL if tol is None else tol
    total = 0
    for l, loop in enumerate(m.loops):
        if exact:
            gens = [[to_fmpq(sp.sympify(e)) for e in m.joints[j].screw] for j in loop.joints]
        else:
            gens = [list(map(float, s)) for s in m.loop_screws(l, q)]
        def rank_of(vs):
            if not vs:
                return 0
            if exact:
                return exact_rank(vs)
            return numerical_rank(np.array(vs, dtype=float), tol)

        basis = lie_closure(gens, rank_of)
        total += len(basis)
    return min(m.n, total)


# --------------------------------------------------------------------------- analysis

def _summary(g: Germ) -> tuple:
    return (g.local_dimension, g.type, len(g.half_branches), tuple(sorted(h.smooth for h in g.half_branches)),
            g.cone_order, g.cone_dimension)


def _confirm_regular(mech: Mechanism, red: Reduction, q: np.ndarray | None, tols: Tolerances) -> bool:
    """Newton-project points ``x(s a)`` of the parametrisation onto the TRUE ``V``: the gap must be tiny."""
    from .motions import LoopClosure, correct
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


def analyze(mechanism: Mechanism, q: Sequence[float] | None = None, order: int | None = None,
            tol: "float | Tolerances | None" = None, *, with_strata: bool = True) -> Analysis:
    """Local analysis of ``V`` at ``q`` (SPEC 5.2).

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
    mech = mechanism.substituted() if mechanism.parameters else mechanism
    tols = Tolerances.coerce(tol)
    tol = tols.rank
    if order is not None:
        schedule = (int(order),)
    else:
        first = reduce(mech, 1, q=q, tol=tols)
        schedule = _SCHEDULE_2D if first.d <= 2 else _SCHEDULE_HIGH
    prev = None
    result = None
    last_red = None
    last_err: Exception | None = None
    for K in schedule:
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
    notes = []
    if len(schedule) > 1 and result is prev and order is None and schedule[-1] == red.order:
        notes.append(f"answer determined at order {red.order} but not re-confirmed at a higher order")
    d_max = max(max_rank(mech, tol=tol), red.rank)
    bound = screw_algebra_bound(mech, None if red.q is None else red.q, tol)
    cone = tangent_cone(red, gm)
    branches = []
    for h in gm.half_branches:
        v = red.kernel @ h.tangent
        branches.append(Branch(v / np.linalg.norm(v), bool(h.smooth), int(h.ramification),
                               _point=(lambda s, h=h: red.x_at(h.point(s)))))
    confirmed = None
    if gm.type == "regular" and gm.min_order is None and red.d > 0:
        confirmed = _confirm_regular(mech, red, red.q, tols)
        if not confirmed:
            notes.append("numerical check: points of x(u) do not project onto V within tolerance; "
                         "the bifurcation equations may vanish only to the computed order")
    cspace = gm.type not in ("regular", "isolated")
    constraint = red.rank < d_max
    strata: list = []
    sr = None
    kinematic: bool | None = True if cspace else None   # a c-space singularity is always kinematic
    if with_strata:
        from .strata import rank_strata
        sr = rank_strata(mech, red, tol=tols)
        strata = [(int(k), int(dim)) for k, dim in sr.strata]
        if sr.kinematic is not None:
            kinematic = bool(sr.kinematic) or cspace
    elif not constraint:
        kinematic = False          # rank d_max is locally constant (lower semicontinuity)
    if gm.type == "isolated" and sr is None:
        kinematic = False          # V = {q0} near q0: the differential DOF is trivially constant on it
    return Analysis(mechanism=mech, q=red.q, exact=red.exact, tol=tol, closure_residual=red.residual,
                    rank=red.rank, max_rank=d_max, screw_algebra_bound=bound, differential_dof=red.d,
                    local_dof=gm.local_dimension, approximation_order=red.order, cone=cone,
                    branches=branches, type=gm.type,
                    singularity={"constraint": bool(constraint), "kinematic": kinematic, "cspace": bool(cspace)},
                    rank_strata=strata, strata=sr, reduction=red, germ=gm, confirmed=confirmed,
                    notes=notes, tolerances=tols)


# --------------------------------------------------------------------------- output

def analysis_json(a: Analysis) -> dict:
    """The SPEC 5.2 document."""
    m = a.mechanism
    return {"model": m.name, "joints": m.n, "joint_names": m.joint_names, "loops": m.gamma,
            "exact": bool(a.exact), "closure_residual": float(a.closure_residual),
            "rank": a.rank, "max_rank": a.max_rank, "differential_dof": a.differential_dof,
            "local_dof": a.local_dof, "approximation_order": a.approximation_order,
            "tangent_cone": {"order": a.cone.order, "dimension": a.cone.dimension},
            "branches": [{"tangent": [float(v) for v in b.tangent], "smooth": bool(b.smooth)} for b in a.branches],
            "type": a.type, "singularity": dict(a.singularity),
            "rank_strata": [{"k": k, "local_dimension": dim} for k, dim in a.rank_strata],
            "tolerances": a.tolerances.as_dict(),
            "actuation": a.actuation.json() if a.actuation is not None else None}


def _vec(v: np.ndarray) -> str:
    return "(" + ", ".join(f"{x:+.4f}" for x in v) + ")"


def analysis_text(a: Analysis) -> str:
    """Readable summary: ranks, DOFs, cone, type, branches and what each flag means here."""
    m = a.mechanism
    out = [f"{m.name}: {m.n} joints, {m.gamma} loop(s), {'exact' if a.exact else 'floating (tol %.1e)' % a.tol}",
           "variables: " + ", ".join(f"x{i + 1}={nm}" for i, nm in enumerate(m.joint_names)),
           f"closure residual: {a.closure_residual:.3g}",
           f"rank J(q0) = {a.rank}, max rank d_max = {a.max_rank} (screw-algebra bound {a.screw_algebra_bound})",
           f"differential DOF n - r = {a.differential_dof}",
           f"local DOF (real local dimension of V) = {a.local_dof}   [approximation order nu = {a.approximation_order}]"]
    c = a.cone
    if c.dimension == 0:
        cone_s = "{0} (no smooth motion through q0)"
    elif c.full:
        cone_s = f"ker J (dimension {c.dimension})"
    else:
        parts = []
        for v, ex in zip(c.lines, c.exact_lines):
            parts.append(linear_forms_text(ex) if ex is not None else "span" + _vec(v))
        cone_s = " ∪ ".join(parts)
    out.append(f"kinematic tangent cone C^K V = {cone_s}; K^i stable from i = {c.order}, dimension {c.dimension}")
    out.append("  dim K^i: " + ", ".join(f"K^{i} {'?' if dim is None else dim}" for i, dim in c.sequence))
    desc = {"isolated": "q0 is an isolated point of V: the linkage cannot move (rigid)",
            "regular": "V is a smooth manifold at q0",
            "bifurcation": "two or more smooth motion branches cross at q0",
            "cusp": "V is a curve with a cusp at q0: motion possible, but not along any smooth path",
            "singular": "V is not a manifold at q0 (non-smooth germ)"}
    out.append(f"type: {a.type} — {desc[a.type]}")
    if a.branches:
        out.append(f"real half-branches ({len(a.branches)}):")
        for i, b in enumerate(a.branches):
            out.append(f"  {i + 1}: tangent {_vec(b.tangent)}  {'smooth' if b.smooth else 'not smooth (ramification %d)' % b.ramification}")
    s = a.singularity
    out.append("singularities (seed's definitions):")
    out.append(f"  constraint: {s['constraint']} — rank {a.rank} {'<' if s['constraint'] else '='} d_max {a.max_rank}")
    kin = s["kinematic"]
    kin_s = {True: "the differential DOF is not constant on V near q0",
             False: "the differential DOF is constant on V near q0",
             None: ("undecided (V and L_{r+1} have the same dimension; containment not decided)"
                    if a.strata is not None else "undecided (rank strata not computed)")}[kin]
    out.append(f"  kinematic: {kin} — {kin_s}")
    out.append(f"  c-space: {s['cspace']} — V {'is not' if s['cspace'] else 'is'} a smooth manifold at q0")
    if a.rank_strata:
        eq = a.strata.equations if a.strata is not None else {}
        out.append("rank strata (L_k = points of V of rank < k):")
        for k, dim in a.rank_strata:
            counts = ""
            if k in eq.get("schur", {}):
                counts = (f"   [{eq['schur'][k]} Schur-complement minor(s); the seed's eq. Lknu: "
                          f"{eq['seed'][k]:,} {k}-minors]")
            out.append(f"  L_{k}: local dim {dim}{counts}")
    elif a.strata is None:
        out.append("rank strata: not computed")
    else:
        out.append("rank strata: none (rank J(q0) = d_max)")
    if a.confirmed is not None:
        out.append(f"numerical check on the true V (Newton projection): {'passed' if a.confirmed else 'FAILED'}")
    out.extend(f"note: {t}" for t in a.notes)
    if a.actuation is not None:
        out.append(a.actuation.text())
    return "\n".join(out)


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
        from .report import poly_to_sympy
        return [poly_to_sympy(self.expansion, p, j) for p, j in zip(self.polynomials, self._joints)]

    def text(self) -> str:
        return "V^%d = V(\n  " % self.nu + ",\n  ".join(str(sp.factor(e)) for e in self.sympy()) + "\n)"

    def latex(self) -> str:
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
                if _zero(p):
                    continue
                if any(_same_up_to_sign(p, o) for o in seen):
                    continue
                seen.append(p)
                polys.append(p)
                joints.append(loop.joints)
    return LocalSystem(nu, polys, e, joints)


def _zero(p: Any) -> bool:
    if isinstance(p, flint.fmpq_mpoly):
        return p.is_zero()
    if hasattr(p, "c"):
        return all(not np.any(v) for v in p.c.values())
    return p == 0


def _same_up_to_sign(p: Any, o: Any) -> bool:
    if isinstance(p, flint.fmpq_mpoly) and isinstance(o, flint.fmpq_mpoly):
        return p == o or p == -o
    return False
