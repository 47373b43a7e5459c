"""Assembly: a closed configuration near a given one (README: Robots, ``--assemble``).

Robots exported from CAD are not closed at ``q = 0``.  :func:`assemble`
solves ``f_l(q) = I`` for all loops by nonlinear least squares
(``scipy.optimize.least_squares``) on the loop residuals of the package's one
loop evaluator (:class:`pinlocal.motions.LoopClosure`: the top 3x4 blocks of
``f_l(q) - I`` with their exact Jacobian, the columns of ``hat(s_j S_j(q)) f_l``,
seed eq. Si), followed by minimum-norm Gauss-Newton polishing steps:

* first from the given configuration (so that the result is a closed
  configuration near it), then, if that stalls in a local minimum of the
  residual, from random restarts around it (growing spread, joint limits
  respected), until one closes or the time limit is reached;
* joints named in ``hold`` (e.g. the inputs, ``--hold inputs``) keep their
  start values: forward kinematics of a parallel robot;
* joint limits (URDF/MJCF) are bounds of the solver when the model has them
  and the start lies inside them (:mod:`pinlocal.limits`);
* when nothing closes, the refusal names the worst loop, and tells whether
  that loop cannot close even on its own (every other joint free is not
  needed: its own joints cannot bring its two frames together).

Spherical joints made of three revolute joints (``robot.spherical_groups``)
are a chart of SO(3) with an artificial (gimbal) singularity where their
three instantaneous axes become coplanar.  When the assembled configuration
is near one (smallest singular value of the three unit axes below
``gimbal_threshold``), the triple is *re-based*: its variables are set to 0
there and the screws of everything carried by it are re-expressed
(``Y -> Ad_T Y``, ``T`` the triple's motion), so its axes at the assembled
configuration are the reference axes again (mutually orthogonal); loop
closure offsets are updated (``C_l -> T_B C_l T_A^-1``).  No artificial rank
drop is then reported.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, replace
from typing import Sequence

import numpy as np

from .errors import ModelError, NotClosedError
from .limits import bounds_for
from .mechanism import Mechanism
from .continuation import LoopClosure
from .progress import progress
from .screws import Ad, exp_screw, inverse_transform
from .tolerances import DEFAULT_TOLERANCES, Tolerances

__all__ = ["assemble", "at_configuration", "loop_residual", "gimbal_margins", "rebase_triple",
           "hold_indices", "AssemblyReport"]


def loop_residual(mech: Mechanism, q: Sequence[float] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Residual ``r(q)`` (shape ``(12 gamma,)``) and its exact Jacobian (shape ``(12 gamma, n)``).

    ``r`` stacks the top 3x4 blocks of ``f_l(q) - I`` (row major); it is
    :meth:`pinlocal.continuation.LoopClosure.evaluate` at ``q``.
    """
    m = mech.substituted() if mech.parameters else mech
    return LoopClosure(m, np.zeros(m.n)).evaluate(m.configuration(q))


@dataclass(frozen=True)
class AssemblyReport:
    """How a closed configuration was found (kept on nothing; returned by ``assemble(..., report=True)``).

    Attributes
    ----------
    configuration : tuple of float
        The closed configuration, model joint order (before any re-basing).
    residual : float
        Largest entry of ``f_l - I`` there.
    starts : int
        Starts tried (1 = the given configuration sufficed).
    seconds : float
    held : tuple of str
        Joints kept at their start values.
    """

    configuration: tuple[float, ...]
    residual: float
    starts: int
    seconds: float
    held: tuple[str, ...]


def hold_indices(mech: Mechanism, hold: Sequence[str] | str | None) -> list[int]:
    """Joint indices named by ``hold``: names, or ``"inputs"`` for the actuated joints (``mech.actuated``)."""
    where = mech.source or mech.name
    if hold is None:
        return []
    names = [h.strip() for h in (hold.split(",") if isinstance(hold, str) else hold) if h.strip()]
    out: list[int] = []
    for name in names:
        if name == "inputs":
            if not mech.actuated:
                raise ModelError(f"{where}: --hold inputs: the model names no inputs (name_mot / actuated)")
            group = [a for a in mech.actuated]
        else:
            group = [name]
        for g in group:
            try:
                out.append(mech.joint_index(g))
            except KeyError:
                mimic = next((mi for mi in mech.mimics if mi.name == g), None)
                if mimic is None:
                    raise ModelError(f"{where}: --hold: '{g}' is not a joint of the model") from None
                out.append(mimic.leader)
    return sorted(set(out))


def _scale(mech: Mechanism) -> float:
    Y = mech.screw_array()
    return max(1.0, float(np.max(np.abs(Y))) if mech.n else 1.0)


def _polish(system: LoopClosure, x: np.ndarray, free: np.ndarray, goal: float,
            tols: Tolerances = DEFAULT_TOLERANCES) -> tuple[np.ndarray, np.ndarray]:
    """Minimum-norm Gauss-Newton steps on the free joints (quadratic convergence onto V)."""
    r, A = system.evaluate(x)
    for _ in range(8):
        if float(np.max(np.abs(r))) <= tols.polish_goal * goal:
            break
        step = np.zeros_like(x)
        step[free] = -np.linalg.lstsq(A[:, free], r, rcond=1e-12)[0]
        rn, An = system.evaluate(x + step)
        if float(rn @ rn) >= float(r @ r):
            break
        x, r, A = x + step, rn, An
    return x, r


def _nearest(system: LoopClosure, x: np.ndarray, start: np.ndarray, free: np.ndarray, lo: np.ndarray,
             hi: np.ndarray, goal: float, tols: Tolerances = DEFAULT_TOLERANCES) -> np.ndarray:
    """Slide a closed ``x`` along V to a point nearest ``start`` (local foot of the perpendicular).

    Each step is a minimum-norm Newton step back onto V plus the part of
    ``start - x`` tangent to V (the orthogonal complement of the row space
    of ``dF``); a step is kept only if it stays closed, inside the bounds and
    gets nearer.  This is what makes the result "near the given configuration"
    whichever solver found the first closed point.
    """
    best = x
    for _ in range(30):
        r, A = system.evaluate(best)
        Af = A[:, free]
        d = (start - best)[free]
        tangent = d - np.linalg.lstsq(Af, Af @ d, rcond=1e-10)[0]
        if float(np.linalg.norm(tangent)) < tols.slide_stop:
            break
        cand = best.copy()
        cand[free] += tangent - np.linalg.lstsq(Af, r, rcond=1e-12)[0]
        cand, rc = _polish(system, cand, free, goal, tols)
        ok = (float(np.max(np.abs(rc))) <= goal and np.all(cand[free] >= lo) and np.all(cand[free] <= hi)
              and np.linalg.norm(cand - start) < np.linalg.norm(best - start) - tols.newton_step)
        if not ok:
            break
        best = cand
    return best


def _newton(system: LoopClosure, x: np.ndarray, free: np.ndarray, lo: np.ndarray, hi: np.ndarray,
            goal: float, iterations: int = 60, tols: Tolerances = DEFAULT_TOLERANCES) -> tuple[np.ndarray, np.ndarray]:
    """Minimum-norm Gauss-Newton with backtracking, kept inside the bounds (cheap first try)."""
    r, A = system.evaluate(x)
    cost = float(r @ r)
    for _ in range(iterations):
        if float(np.max(np.abs(r))) <= goal:
            break
        d = -np.linalg.lstsq(A[:, free], r, rcond=1e-12)[0]
        y = x[free]
        # the largest fraction of the step that stays inside the bounds
        with np.errstate(divide="ignore", invalid="ignore"):
            room = np.where(d > 0, (hi - y) / d, np.where(d < 0, (lo - y) / d, np.inf))
        t = min(1.0, float(np.min(room)) if room.size else 1.0)
        improved = False
        while t > tols.backtrack:
            xn = x.copy()
            xn[free] = y + t * d
            rn, An = system.evaluate(xn)
            if float(rn @ rn) < cost:
                x, r, A, cost, improved = xn, rn, An, float(rn @ rn), True
                break
            t *= 0.5
        if not improved:
            break
    return x, r


def _restricted(system: LoopClosure, x: np.ndarray, idx) -> tuple:
    """Residual and Jacobian of ``system`` as functions of the joints ``idx`` only (the others kept at ``x``)."""
    base = np.array(x, dtype=float)

    def fun(y):
        base[idx] = y
        return system.residual(base)

    def jac(y):
        base[idx] = y
        return system.jacobian(base)[:, idx]
    return fun, jac


def _solve(system: LoopClosure, x0: np.ndarray, free: np.ndarray, bounds, goal: float,
           deadline: float, tols: Tolerances = DEFAULT_TOLERANCES) -> tuple[np.ndarray, np.ndarray]:
    """Gauss-Newton from ``x0`` (free joints only); if it stalls, one least-squares run, then polishing."""
    from scipy.optimize import least_squares
    x, r = _newton(system, x0, free, bounds[0], bounds[1], goal, tols=tols)
    if float(np.max(np.abs(r))) <= goal:
        return x, r
    fun, jac = _restricted(system, x0, free)
    y0 = x0[free]
    lo, hi = bounds
    boxed = np.isfinite(lo).any() or np.isfinite(hi).any()
    method = "trf" if boxed or 12 * system.mechanism.gamma < int(free.sum()) else "lm"
    budget = max(20, min(400, int(50 * max(0.0, deadline - time.monotonic()))))
    stop = tols.solver_stop
    kw = dict(jac=jac, method=method, xtol=stop, ftol=stop, gtol=stop, max_nfev=budget)
    if boxed:
        kw["bounds"] = (lo, hi)
    sol = least_squares(fun, y0, **kw)
    x = x0.copy()
    x[free] = sol.x
    return _polish(system, x, free, goal, tols)


def _worst_loop(r: np.ndarray, gamma: int) -> int:
    return int(np.argmax([np.max(np.abs(r[12 * l:12 * l + 12])) for l in range(gamma)]))


def _worst_alone(system: LoopClosure, x: np.ndarray, r: np.ndarray, rng: np.random.Generator,
                 tols: Tolerances) -> tuple[int, float]:
    """The loop with the largest residual at ``x`` and its best residual when closed on its own (:func:`_alone`)."""
    worst = _worst_loop(r, system.mechanism.gamma)
    return worst, _alone(system, worst, x, rng, tols=tols)


def _alone(system: LoopClosure, l: int, x: np.ndarray, rng: np.random.Generator, starts: int = 16,
           tols: Tolerances = DEFAULT_TOLERANCES) -> float:
    """Smallest residual of loop ``l`` alone over ``starts`` runs moving only its own joints."""
    from scipy.optimize import least_squares
    m = system.mechanism
    one = LoopClosure(replace(m, loops=(m.loops[l],), mimics=m.mimics), np.zeros(m.n))
    joints = sorted(set(m.loops[l].joints))
    best = np.inf
    fun, jac = _restricted(one, x, joints)
    for k in range(starts):
        start = x.copy()
        if k:
            start[joints] = rng.uniform(-np.pi, np.pi, len(joints))
        sol = least_squares(fun, start[joints], jac=jac, method="trf", xtol=tols.solver_stop,
                            ftol=tols.solver_stop, gtol=tols.solver_stop, max_nfev=200)
        best = min(best, float(np.max(np.abs(sol.fun))))
    return best


def assemble(mech: Mechanism, q: Sequence[float] | None = None, *, tol: float = 1e-12, max_iter: int = 500,
             rebase_spherical: bool = True, gimbal_threshold: float = 0.3,
             hold: Sequence[str] | str | None = (), time_limit: float | None = 30.0, seed: int = 0,
             report: bool = False, progress_stream=None, tolerances: Tolerances | None = None):
    """A closed configuration near ``q`` by least squares with restarts; returns the mechanism with ``q0`` set.

    Parameters
    ----------
    mech : Mechanism
    q : sequence of float, optional
        Start (default ``mech.q0``, else ``0``); shape ``(n,)``.
    tol : float
        Required closure: every entry of ``f_l - I`` below ``tol * scale``
        (scale: the largest reference screw entry, at least 1).
    max_iter : int
        Most starts (the given one and random restarts around it).
    rebase_spherical : bool
        Re-base spherical revolute triples that are near their gimbal
        singularity at the result (see the module docstring).
    gimbal_threshold : float
        Smallest singular value of a triple's three unit axes below which it is re-based.
    hold : sequence of str or str
        Joints kept at their start values: names, or ``"inputs"`` for the
        actuated joints (``mech.actuated``); a mimic joint holds its leader.
    time_limit : float or None
        Seconds before giving up (``None``: no limit).
    seed : int
        Seed of the restarts (results are reproducible).
    report : bool
        Also return an :class:`AssemblyReport`.
    tolerances : Tolerances, optional
        Stopping criteria of the solvers (``solver_stop``, ``polish_goal``, ``slide_stop``,
        ``backtrack``, ``newton_step``) and ``unclosable``; default :class:`Tolerances()`.

    Returns
    -------
    Mechanism or (Mechanism, AssemblyReport)
        ``dataclasses.replace(mech, q0=q*)`` (screws, loops and ``robot``
        also replaced when a triple was re-based).

    Raises
    ------
    NotClosedError
        No closed configuration was found (names the worst loop, its
        residual, the starts tried, and whether that loop cannot close on its own).
    """
    t0 = time.monotonic()
    tols = Tolerances.coerce(tolerances)
    deadline = np.inf if time_limit is None else t0 + float(time_limit)
    where = mech.source or mech.name
    if mech.parameters:
        mech = mech.substituted()
    if mech.gamma == 0:
        raise ModelError(f"{where}: the model has no loops; nothing to assemble")
    x0 = mech.configuration(q).copy()
    held = hold_indices(mech, hold)
    free = np.ones(mech.n, dtype=bool)
    free[held] = False
    goal = tol * _scale(mech)
    system = LoopClosure(mech, np.zeros(mech.n))
    lo_all, hi_all = bounds_for(mech, x0)
    lo, hi = lo_all[free], hi_all[free]
    rng = np.random.default_rng(seed)
    best_x, best_r, starts = x0, system.residual(x0), 0
    rev = np.linalg.norm(mech.screw_array()[:, :3], axis=1) > 0
    alone = None
    closed = float(np.max(np.abs(best_r))) <= goal     # already closed: nothing to solve
    for k in progress(range(0 if closed else max(1, int(max_iter))), desc="assembling", stream=progress_stream):
        if k and time.monotonic() > deadline:
            break
        start = x0.copy()
        if k:
            # restarts around the given configuration, spread growing to the whole circle
            spread = min(np.pi, 0.15 * 2 ** ((k - 1) // 2))
            d = rng.normal(0.0, spread, mech.n) * np.where(rev, 1.0, 0.1 * _scale(mech))
            start[free] += d[free]
            start[free] = np.clip(start[free], lo + 1e-9 * (hi - lo), hi - 1e-9 * (hi - lo)) \
                if np.isfinite(lo).any() or np.isfinite(hi).any() else start[free]
        x, r = _solve(system, start, free, (lo, hi), goal, deadline, tols)
        starts = k + 1
        if float(np.max(np.abs(r))) < float(np.max(np.abs(best_r))):
            best_x, best_r = x, r
        if float(np.max(np.abs(best_r))) <= goal:
            break
        if k == 0:
            # a loop that does not close even with only its own joints moving makes restarts futile
            worst, alone = _worst_alone(system, best_x, best_r, rng, tols)
            if alone > tols.unclosable * goal:
                break
    res = float(np.max(np.abs(best_r)))
    elapsed = time.monotonic() - t0
    if res > goal:
        if alone is None or worst != _worst_loop(best_r, mech.gamma):
            worst, alone = _worst_alone(system, best_x, best_r, rng, tols)
        name = mech.loops[worst].name
        why = (f"; this loop does not close even on its own (best residual {alone:.3g} over 16 starts "
               f"moving only its {len(set(mech.loops[worst].joints))} joints): the model seems to have "
               "no closed configuration" if alone > tols.unclosable * goal else "")
        limit = (f" within the time limit of {time_limit:g} s" if time_limit is not None and
                 time.monotonic() > deadline else "")
        raise NotClosedError(
            f"{where}: cannot assemble{limit}: loop '{name}' keeps a residual of {res:.3g} "
            f"after {starts} start(s) near the given configuration" + why)
    x = _nearest(system, best_x, x0, free, lo, hi, goal, tols)
    # wrap angles of revolute/helical joints to (-pi, pi] (the loops are 2 pi periodic in them)
    Y = mech.screw_array()
    hel = np.abs(np.einsum("ij,ij->i", Y[:, :3], Y[:, 3:])) > 1e-12
    # (joints with limits keep their value: the limits fix the chart)
    wrap = rev & ~hel & free & np.isinf(lo_all) & np.isinf(hi_all)
    x[wrap] = (x[wrap] + np.pi) % (2 * np.pi) - np.pi
    out = replace(mech, q0=tuple(float(v) for v in x))
    rep = AssemblyReport(out.q0, res, starts, elapsed, tuple(mech.joints[i].name for i in held))
    if rebase_spherical:
        out = _rebase_locked_triples(out, gimbal_threshold)
    return (out, rep) if report else out


def at_configuration(mech: Mechanism, q: Sequence[float], *, tol: float = 1e-9,
                     gimbal_threshold: float = 0.3) -> Mechanism:
    """The mechanism with ``q0 = q`` (``--at Q``) after checking that ``q`` is closed.

    Spherical revolute triples near their gimbal singularity at ``q`` are
    re-based there (see :func:`rebase_triple`), so that analysing at ``q``
    reports no artificial singularity.  Raises :class:`NotClosedError` when a
    loop does not close at ``q`` (relative tolerance ``tol``).
    """
    q = mech.configuration(q)
    mech.require_closed(q, tol)
    out = replace(mech, q0=tuple(float(v) for v in q))
    return _rebase_locked_triples(out, gimbal_threshold)


# ------------------------------------------------------------- gimbal guard

def _groups(mech: Mechanism) -> list[tuple[int, ...]]:
    robot = mech.robot
    return [tuple(g) for g in getattr(robot, "spherical_groups", ()) if len(g) == 3]


def gimbal_margins(mech: Mechanism, q: Sequence[float] | None = None) -> dict[tuple[int, ...], float]:
    """For each spherical revolute triple: smallest singular value of its three unit axes at ``q`` (1 = orthogonal, 0 = gimbal lock)."""
    from .io.pinocchio import world_screws
    groups = _groups(mech)
    if not groups:
        return {}
    S = world_screws(mech, q)
    out = {}
    for g in groups:
        W = S[list(g), :3]
        W = W / np.linalg.norm(W, axis=1, keepdims=True)
        out[g] = float(np.linalg.svd(W, compute_uv=False)[-1])
    return out


def _rebase_locked_triples(mech: Mechanism, threshold: float) -> Mechanism:
    margins = gimbal_margins(mech)
    locked = [g for g, s in margins.items() if s < threshold]
    for g in locked:
        mech = rebase_triple(mech, g)
    return mech


def rebase_triple(mech: Mechanism, group: Sequence[int]) -> Mechanism:
    """Re-base a spherical revolute triple at ``mech.q0``: its variables become 0 there.

    With ``T = exp(q1 Y1) exp(q2 Y2) exp(q3 Y3)`` (the triple's motion at
    ``q0``, world frame at the reference), every joint carried by the triple
    gets ``Y -> Ad_T Y``, each loop ``C_l -> T_B C_l T_A^-1`` (``T_X = T`` when
    the triple lies on the tree path to the loop's frame X), and the robot
    metadata records the chart so that :meth:`RobotModel.pin_configuration`
    still maps to Pinocchio's configuration.
    """
    import sympy as sp
    from .io.pinocchio import RobotModel
    robot = mech.robot
    if not isinstance(robot, RobotModel):
        return mech
    g = tuple(group)
    Y = mech.screw_array()
    q0 = np.array(mech.configuration(None))
    T = np.eye(4)
    for i in g:
        T = T @ exp_screw(Y[i], q0[i])
    AdT = Ad(T)
    last = g[-1]
    carried = [i for i, path in enumerate(robot.tree_paths) if last in path and i not in g]
    joints = list(mech.joints)
    for i in carried:
        y = AdT @ Y[i]
        joints[i] = replace(joints[i], screw=tuple(sp.Float(float(v), 17) if abs(v) > 0 else sp.Integer(0) for v in y))
    mimics = list(mech.mimics)
    for k, path in enumerate(robot.mimic_paths):
        if last in path:
            y = AdT @ np.array([float(e) for e in mimics[k].screw])
            mimics[k] = replace(mimics[k], screw=tuple(sp.Float(float(v), 17) if abs(v) > 0 else sp.Integer(0)
                                                       for v in y))
    loops, closures = [], []
    for loop, c in zip(mech.loops, robot.closures):
        TA = T if last in c.path_A else np.eye(4)
        TB = T if last in c.path_B else np.eye(4)
        C = np.eye(4) if loop.closure is None else np.asarray(loop.closure, dtype=float)
        C = TB @ C @ inverse_transform(TA)
        loops.append(replace(loop, closure=tuple(tuple(float(v) for v in row) for row in C)))
        sphere_of_b = c.kind == "3d" and last in c.path_B[-3:]
        closures.append(replace(c, world_A0=TA @ c.world_A0, world_B0=c.world_B0 if sphere_of_b else TB @ c.world_B0))
    charts = dict(robot.charts)
    prev = charts.get(g)
    R = T[:3, :3] if prev is None else T[:3, :3] @ prev[0]
    axes = np.stack([Y[i, :3] for i in g]) if prev is None else prev[1]
    theta = robot.original_configuration(q0)[list(g)]
    charts[g] = (R, axes, theta)
    q0[list(g)] = 0.0
    new_robot = replace(robot, closures=tuple(closures), charts=charts)
    return replace(mech, joints=tuple(joints), mimics=tuple(mimics), loops=tuple(loops),
                   q0=tuple(float(v) for v in q0), robot=new_robot)
