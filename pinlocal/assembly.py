"""Assembly: a closed configuration near a given one (SPEC 4.3, ``--assemble``).

Robots exported from CAD are not closed at ``q = 0``.  :func:`assemble`
solves ``f_l(q) = I`` for all loops by damped least squares
(Levenberg-Marquardt) on the loop residuals, started at the given
configuration, so that the result is a closed configuration near it:

* residual ``r(q)``: the top 3x4 blocks of ``f_l(q) - I`` stacked over the
  loops (12 per loop; rotation entries and translations);
* its exact derivative: ``d f_l = hat(s_j S_j(q)) f_l dq_j`` with the signed
  instantaneous screws of :meth:`Mechanism.loop_screws` (seed eq. Si), i.e.
  the columns of the constraint Jacobian ``J`` (seed eq. J) act on ``f_l``;
* step ``(A^T A + lambda D) dq = -A^T r`` with ``D = diag(A^T A)`` floored,
  lambda adapted (divided by 3 on success, multiplied by 4 on failure),
  followed by minimum-norm Gauss-Newton polishing steps.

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

from dataclasses import replace
from typing import Sequence

import numpy as np
import sympy as sp

from .errors import ModelError, NotClosedError
from .mechanism import Mechanism
from .screws import Ad, exp_screw, hat, inverse_transform

__all__ = ["assemble", "at_configuration", "loop_residual", "gimbal_margins", "rebase_triple"]


def loop_residual(mech: Mechanism, q: Sequence[float] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Residual ``r(q)`` (shape ``(12 gamma,)``) and its Jacobian (shape ``(12 gamma, n)``).

    ``r`` stacks the top 3x4 blocks of ``f_l(q) - I`` (row major); column
    ``j`` of the Jacobian is the top 3x4 block of ``hat(s_j S_j(q)) f_l(q)``
    summed over the loop positions of joint ``j`` (exact derivative).
    """
    q = mech.configuration(q)
    r = np.zeros(12 * mech.gamma)
    A = np.zeros((12 * mech.gamma, mech.n))
    for l, loop in enumerate(mech.loops):
        f = mech.loop_transform(l, q)
        r[12 * l:12 * l + 12] = (f - np.eye(4))[:3, :].ravel()
        S = mech.loop_screws(l, q)
        for k, j in enumerate(loop.joints):
            A[12 * l:12 * l + 12, j] += (hat(S[k]) @ f)[:3, :].ravel()
    return r, A


def _scale(mech: Mechanism) -> float:
    Y = mech.screw_array()
    return max(1.0, float(np.max(np.abs(Y))) if mech.n else 1.0)


def assemble(mech: Mechanism, q: Sequence[float] | None = None, *, tol: float = 1e-12, max_iter: int = 500,
             rebase_spherical: bool = True, gimbal_threshold: float = 0.3,
             hold: Sequence[str] = ()) -> Mechanism:
    """A closed configuration near ``q`` by damped least squares; returns the mechanism with ``q0`` set.

    Parameters
    ----------
    mech : Mechanism
    q : sequence of float, optional
        Start (default ``mech.q0``, else ``0``); shape ``(n,)``.
    tol : float
        Required closure: every entry of ``f_l - I`` below ``tol * scale``
        (scale: the largest reference screw entry, at least 1).
    max_iter : int
        Levenberg-Marquardt iterations before giving up.
    rebase_spherical : bool
        Re-base spherical revolute triples that are near their gimbal
        singularity at the result (see the module docstring).
    gimbal_threshold : float
        Smallest singular value of a triple's three unit axes below which it is re-based.
    hold : sequence of str
        Joints kept at their start values (e.g. the actuated joints
        ``mech.actuated``: forward kinematics of a parallel robot).

    Returns
    -------
    Mechanism
        ``dataclasses.replace(mech, q0=q*)`` (screws, loops and ``robot``
        also replaced when a triple was re-based).

    Raises
    ------
    NotClosedError
        No closed configuration was found (names the worst loop and its residual).
    """
    where = mech.source or mech.name
    if mech.parameters:
        mech = mech.substituted()
    if mech.gamma == 0:
        raise ModelError(f"{where}: the model has no loops; nothing to assemble")
    x = mech.configuration(q).copy()
    scale = _scale(mech)
    goal = tol * scale
    free = np.ones(mech.n, dtype=bool)
    for name in hold:
        try:
            free[mech.joint_index(name)] = False
        except KeyError:
            raise ModelError(f"{where}: hold: '{name}' is not a joint of the model") from None
    r, A = loop_residual(mech, x)
    A[:, ~free] = 0.0
    cost = float(r @ r)
    lam = 1e-3
    it = 0
    while it < max_iter and float(np.max(np.abs(r))) > goal:
        it += 1
        H = A.T @ A
        g = A.T @ r
        d = np.maximum(np.diag(H), 1e-9 * max(1.0, float(np.max(np.diag(H)))))
        try:
            step = -np.linalg.solve(H + lam * np.diag(d), g)
        except np.linalg.LinAlgError:
            lam *= 4
            continue
        xn = x + step
        rn, An = loop_residual(mech, xn)
        An[:, ~free] = 0.0
        cn = float(rn @ rn)
        if cn < cost:
            x, r, A, cost = xn, rn, An, cn
            lam = max(lam / 3, 1e-12)
        else:
            lam *= 4
            if lam > 1e12:
                break
    # minimum-norm Gauss-Newton polishing (quadratic convergence on the manifold)
    for _ in range(5):
        if float(np.max(np.abs(r))) <= 1e-3 * goal:
            break
        step = -np.linalg.lstsq(A, r, rcond=1e-12)[0]
        xn = x + step
        rn, An = loop_residual(mech, xn)
        An[:, ~free] = 0.0
        if float(rn @ rn) >= cost:
            break
        x, r, A, cost = xn, rn, An, float(rn @ rn)
    res = float(np.max(np.abs(r)))
    if res > goal:
        worst = int(np.argmax([np.max(np.abs(r[12 * l:12 * l + 12])) for l in range(mech.gamma)]))
        raise NotClosedError(
            f"{where}: cannot assemble near the given configuration: loop '{mech.loops[worst].name}' "
            f"keeps a residual of {res:.3g} after {it} iterations (no closed configuration found nearby)")
    # wrap angles of revolute/helical joints to (-pi, pi] (the loops are 2 pi periodic in them)
    Y = mech.screw_array()
    rot = np.linalg.norm(Y[:, :3], axis=1) > 0
    hel = np.abs(np.einsum("ij,ij->i", Y[:, :3], Y[:, 3:])) > 1e-12
    wrap = rot & ~hel & free
    x[wrap] = (x[wrap] + np.pi) % (2 * np.pi) - np.pi
    out = replace(mech, q0=tuple(float(v) for v in x))
    if rebase_spherical:
        out = _rebase_locked_triples(out, gimbal_threshold)
    return out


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
    return replace(mech, joints=tuple(joints), loops=tuple(loops), q0=tuple(float(v) for v in q0), robot=new_robot)
