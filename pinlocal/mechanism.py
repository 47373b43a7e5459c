"""The immutable description of a lower-pair linkage: joints, screws, fundamental cycles.

A :class:`Mechanism` is what the linkage *is* (like Pinocchio's ``Model``);
it never changes during a computation.  Expansions, local systems and
analyses are separate result objects computed from it.

Conventions (as in the README): joint screws ``Y_i`` are omega first and given
in the world frame at the reference configuration ``q = 0``; loop ``l`` is
an ordered list of joints with traversal signs ``s_j`` and
``f_l(q) = prod_j exp(s_j q_j hat(Y_j))`` (seed eq. f, fl).  The
configuration of interest ``q0`` is ``0`` for screw models and the assembled
configuration for robots; joint variables ``x_i`` are the coordinates of
``q - q0``, ``x_i`` belonging to ``joint_names[i-1]``.
"""
from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field, replace
from typing import Literal, Mapping, Sequence, get_args

from fractions import Fraction

import numpy as np

from .errors import ModelError, NotClosedError
from .expr import as_number as _entry, is_exact
from .screws import Ad, exp_factors, exp_screws

__all__ = ["Joint", "Mimic", "Loop", "Mechanism", "fundamental_cycles", "JOINT_TYPES", "JointType"]

JointType = Literal["revolute", "prismatic", "helical"]
"""The lower pairs of a joint variable (``Joint.type``, ``Mimic.type``)."""
JOINT_TYPES: tuple[str, ...] = get_args(JointType)


@dataclass(frozen=True)
class Joint:
    """One 1-DOF lower pair.

    Attributes
    ----------
    name : str
    type : {"revolute", "prismatic", "helical"}
    screw : tuple of 6 model numbers
        Reference screw ``Y = (w; v)`` in the world frame at ``q = 0``.
        Entries are exact rationals (``Fraction``), floats, or sympy polynomials in the
        parameters (:mod:`pinlocal.expr`; sympy numbers are accepted too).
    bodies : (str, str) or None
        ``(A, B)``: the joint moves body B relative to body A.
    """

    name: str
    type: JointType
    screw: tuple
    bodies: tuple[str, str] | None = None


@dataclass(frozen=True)
class Mimic:
    """A coupled (mimic) joint: its value is ``multiplier * x_leader + offset``.

    It is not a variable of the mechanism.  In a loop its factor is
    ``exp(s a x_j hat(Y_m))`` (``a`` the multiplier, ``j`` the leader, ``Y_m``
    its reference screw): by the chain rule its screw contributes ``a Y_m`` to
    the leader's variable, so the engine sees it as a loop position with
    variable ``x_j`` and signed screw ``s a Y_m``
    (:meth:`Mechanism.loop_reference_screws`).  The offset is absorbed in the
    reference configuration (``Y_m`` and everything it carries are taken with
    the mimic joint at ``a * 0 + offset``); it is kept for reports.

    Attributes
    ----------
    name, type : str
        As for :class:`Joint`.
    screw : tuple of 6 model numbers
        Reference screw ``Y_m`` (omega first, world frame, at ``q = 0``).
    leader : int
        Index of the joint (variable) it follows.
    multiplier : model number
        ``a``; exact when the file gives an integer or a rational.
    offset : float
    bodies : (str, str) or None
    limits : (float, float) or None
        Its own position limits (see :mod:`pinlocal.limits`).
    """

    name: str
    type: JointType
    screw: tuple
    leader: int
    multiplier: object = 1
    offset: float = 0.0
    bodies: tuple[str, str] | None = None
    limits: tuple[float, float] | None = None


@dataclass(frozen=True)
class Loop:
    """A fundamental cycle: joint indices in traversal order with signs ``s_j``.

    ``closure`` is an optional constant 4x4 transform ``C_l`` (nested tuples)
    with ``f_l(q) = prod_j exp(s_j q_j hat(Y_j)) C_l``; robots whose closure
    frames do not coincide at ``q = 0`` need it.  Screw models leave it
    ``None`` (``C_l = I``).  It never enters the differentials, which are
    taken at a closed configuration where ``f_l = I``.

    ``joints[k]`` is the *variable* of position ``k``.  ``mimic`` is empty, or
    per position ``-1`` (the joint ``joints[k]`` itself) or the index of a
    :class:`Mimic` of the mechanism whose leader is ``joints[k]`` (a coupled
    joint, factor ``exp(s_k a x_j hat(Y_m))``).  A variable may then occur at
    several positions of one loop.
    """

    name: str
    joints: tuple[int, ...]
    signs: tuple[int, ...]
    closure: tuple | None = None
    mimic: tuple[int, ...] = ()

    def __post_init__(self) -> None:
        if len(self.joints) != len(self.signs):
            raise ValueError("Loop: joints and signs differ in length")
        if self.mimic and len(self.mimic) != len(self.joints):
            raise ValueError("Loop: mimic must be empty or give one entry per position")


@dataclass(frozen=True)
class Mechanism:
    """A closed-loop linkage of 1-DOF lower pairs (immutable).

    Attributes
    ----------
    name : str
    joints : tuple of Joint
    loops : tuple of Loop
        The ``gamma`` fundamental cycles.
    parameters : tuple of str
        Symbolic parameters that may occur in screw entries.
    parameter_values : mapping of str to model number
        Default values, substituted by :meth:`substituted` for analysis.
    q0 : tuple of float or None
        Configuration of interest in the joint variables of the screws;
        ``None`` means ``q = 0`` (the reference configuration itself).
    description, source : str
        Where the geometry comes from; the file it was read from.
    actuated : tuple of str
        Names of the actuated joints (robots: the closure YAML's ``name_mot``; TOML:
        ``actuated = true``); every joint is still a variable of the model, the actuation
        analysis (:mod:`pinlocal.actuation`) uses them as inputs.
    outputs : tuple of str
        Output bodies for the actuation analysis (closure YAML ``outputs:``); may be empty.
    mimics : tuple of Mimic
        Coupled joints (URDF ``<mimic>``), not variables; loops refer to them
        through :attr:`Loop.mimic`.
    limits : tuple of (float, float) or None
        Empty, or per joint its ``(lower, upper)`` position limits in the
        loader's joint values (``None``: unbounded); see :mod:`pinlocal.limits`.
    robot : object or None
        Robots read from URDF/MJCF/Pinocchio: a :class:`pinlocal.io.pinocchio.RobotModel`
        holding the ``pin.Model``, the closures and the map from the joint
        variables to Pinocchio's configuration vector.  Not compared.
    notes : tuple of str
        What the loader changed in the input (floating axes normalised), repeated in the
        ``notes`` of every analysis.
    """

    name: str
    joints: tuple[Joint, ...]
    loops: tuple[Loop, ...]
    parameters: tuple[str, ...] = ()
    parameter_values: Mapping[str, object] = field(default_factory=dict)
    q0: tuple[float, ...] | None = None
    description: str = ""
    source: str = ""
    actuated: tuple[str, ...] = ()
    outputs: tuple[str, ...] = ()
    robot: object | None = field(default=None, compare=False, repr=False)
    mimics: tuple[Mimic, ...] = ()
    limits: tuple = ()
    notes: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if self.limits and len(self.limits) != len(self.joints):
            raise ValueError(f"Mechanism {self.name}: {len(self.limits)} joint limits for {len(self.joints)} joints")
        for l in self.loops:
            for k, mi in enumerate(l.mimic):
                if mi >= 0 and (mi >= len(self.mimics) or self.mimics[mi].leader != l.joints[k]):
                    raise ModelError(f"{self.source or self.name}: loop '{l.name}' position {k + 1}: "
                                     "mimic entry does not follow its leader")

    # ------------------------------------------------------------------ basic
    @property
    def n(self) -> int:
        """Number of joint variables."""
        return len(self.joints)

    @property
    def gamma(self) -> int:
        """Number of fundamental cycles."""
        return len(self.loops)

    @property
    def joint_names(self) -> list[str]:
        return [j.name for j in self.joints]

    def joint_index(self, name: str) -> int:
        for i, j in enumerate(self.joints):
            if j.name == name:
                return i
        raise KeyError(name)

    @property
    def exact(self) -> bool:
        """True when every screw entry and parameter value is an exact rational
        and the configuration of interest is the reference one."""
        if self.q0 is not None and any(v != 0 for v in self.q0):
            return False
        for j in (*self.joints, *self.mimics):
            if not all(is_exact(e) for e in j.screw):
                return False
        if not all(is_exact(m.multiplier) for m in self.mimics):
            return False
        return all(is_exact(v) for v in self.parameter_values.values())

    @property
    def symbols(self) -> list:
        """The parameters as sympy symbols (imports sympy: only models with parameters need it)."""
        import sympy as sp
        return [sp.Symbol(p) for p in self.parameters]

    def substituted(self, values: Mapping[str, object] | None = None) -> "Mechanism":
        """The mechanism with parameters replaced by numbers (defaults, updated by ``values``)."""
        if not self.parameters and not values:
            return self
        import sympy as sp            # only models with symbolic parameters get here
        vals = {k: sp.sympify(v) for k, v in self.parameter_values.items()}
        for k, v in (values or {}).items():
            if k not in self.parameters:
                raise ModelError(f"{self.source or self.name}: --set names unknown parameter '{k}'")
            vals[k] = (v if isinstance(v, sp.Basic) else sp.Rational(v.numerator, v.denominator)
                       if isinstance(v, Fraction) else sp.nsimplify(v) if isinstance(v, (int, str)) else sp.Float(v))
        missing = [p for p in self.parameters if p not in vals]
        if missing:
            raise ModelError(f"{self.source or self.name}: parameter '{missing[0]}' has no value (use --set)")
        sub = {sp.Symbol(k): vals[k] for k in self.parameters}
        joints = tuple(replace(j, screw=tuple(sp.expand(sp.sympify(e).subs(sub)) for e in j.screw))
                       for j in self.joints)
        mimics = tuple(replace(j, screw=tuple(sp.expand(sp.sympify(e).subs(sub)) for e in j.screw))
                       for j in self.mimics)
        return replace(self, joints=joints, mimics=mimics, parameters=(), parameter_values={})

    # ------------------------------------------------------------ numeric
    def screw_array(self) -> np.ndarray:
        """Reference screws as a float array of shape ``(n, 6)`` (parameters at their values)."""
        cached = self.__dict__.get("_screw_array")
        if cached is None:      # the mechanism is immutable: convert the sympy entries once
            m = self.substituted() if self.parameters else self
            cached = np.array([[float(e) for e in j.screw] for j in m.joints], dtype=float).reshape(-1, 6)
            object.__setattr__(self, "_screw_array", cached)
        return cached.copy()

    def loop_reference_screws(self, l: int) -> list[tuple]:
        """Signed reference screws of loop ``l``'s positions, exact entries; one 6-tuple per position.

        Position ``k`` contributes ``exp(x_{joints[k]} hat(Z_k))`` at the
        reference with ``Z_k = s_k Y_{joints[k]}``, or ``Z_k = s_k a Y_m`` for a
        mimic position (chain rule).  Every consumer of loop screws goes
        through this method (or :meth:`loop_screw_array`), so that mimic
        positions are never read as their leader's screw.
        """
        return self.chain_reference_screws(self.loops[l])

    def chain_reference_screws(self, loop: Loop) -> list[tuple]:
        """:meth:`loop_reference_screws` of any chain of positions (a loop, or a body's tree path)."""
        out = []
        for k, (j, s) in enumerate(zip(loop.joints, loop.signs)):
            mi = loop.mimic[k] if loop.mimic else -1
            if mi < 0:
                out.append(tuple(s * _entry(e) for e in self.joints[j].screw))
            else:
                a = _entry(self.mimics[mi].multiplier)
                out.append(tuple(s * a * _entry(e) for e in self.mimics[mi].screw))
        return out

    def loop_position_names(self, l: int, signed: bool = True) -> list[str]:
        """Names of loop ``l``'s joints in traversal order, ``-name`` when traversed against its sense (``signed``).

        A mimic position is named by the mimic joint itself (its variable is its leader's).
        """
        loop = self.loops[l]
        out = []
        for k, (j, s) in enumerate(zip(loop.joints, loop.signs)):
            mi = loop.mimic[k] if loop.mimic else -1
            out.append(("-" if signed and s < 0 else "") + (self.mimics[mi].name if mi >= 0 else self.joints[j].name))
        return out

    def mimic_text(self) -> str:
        """``"mimic joints: 5 = 1/2*x2 + 0.25, ..."`` for reports, ``""`` without mimic joints."""
        if not self.mimics:
            return ""
        parts = []
        for mi in self.mimics:
            a, x = _entry(mi.multiplier), f"x{mi.leader + 1}"
            rhs = x if a == 1 else f"-{x}" if a == -1 else f"({a})*{x}" if is_exact(a) else f"{float(a):.6g}*{x}"
            parts.append(f"{mi.name} = {rhs}" + (f" + {mi.offset:g}" if mi.offset else ""))
        return "mimic joints: " + ", ".join(parts)

    def loop_screw_array(self, l: int) -> np.ndarray:
        """:meth:`loop_reference_screws` as floats (parameters at their values); shape ``(m, 6)``."""
        cache = self.__dict__.setdefault("_loop_screw_cache", {})
        if l not in cache:
            m = self.substituted() if self.parameters else self
            Z = np.array([[float(e) for e in z] for z in m.loop_reference_screws(l)], dtype=float)
            cache[l] = Z.reshape(-1, 6)
        return cache[l].copy()

    def configuration(self, q: Sequence[float] | None = None) -> np.ndarray:
        """``q`` as an array of shape ``(n,)``; ``None`` gives ``q0``."""
        if q is None:
            q = self.q0 if self.q0 is not None else np.zeros(self.n)
        q = np.asarray(q, dtype=float)
        if q.shape != (self.n,):
            raise ModelError(f"{self.source or self.name}: configuration has {q.size} values, expected {self.n}")
        return q

    def _loop_factors(self, l: int) -> tuple:
        """:func:`pinlocal.screws.exp_factors` of loop ``l``'s signed screws (cached: the mechanism is immutable)."""
        cache = self.__dict__.setdefault("_loop_factor_cache", {})
        if l not in cache:
            cache[l] = exp_factors(self.loop_screw_array(l))
        return cache[l]

    def loop_chain(self, l: int, q: Sequence[float] | None = None) -> tuple[np.ndarray, np.ndarray]:
        """``(f_l(q), G)``: the loop transform (seed eq. fl, with the closure offset) and the prefix products.

        ``G[k] = prod_{i<=k} exp(q_{v_i} hat(Z_i))`` along loop ``l`` with the signed reference screws
        ``Z`` of :meth:`loop_screw_array` (shape ``(m, 4, 4)``).  The package's one evaluation of a
        loop product: :meth:`loop_transform`, :meth:`loop_prefix_transforms` and
        :class:`pinlocal.continuation.LoopClosure` call it.
        """
        q = self.configuration(q)
        loop = self.loops[l]
        E = exp_screws(self.loop_screw_array(l), q[list(loop.joints)], self._loop_factors(l))
        pre = np.empty_like(E)
        g = np.eye(4)
        for k in range(len(E)):
            g = g @ E[k]
            pre[k] = g
        c = loop.closure
        return (g if c is None else g @ np.asarray(c, dtype=float)), pre

    def loop_prefix_transforms(self, l: int, q: Sequence[float] | None = None) -> np.ndarray:
        """``G_1, ..., G_m`` with ``G_k = prod_{j<=k} exp(s_j q_j hat(Y_j))`` along loop ``l``; shape ``(m, 4, 4)``."""
        return self.loop_chain(l, q)[1]

    def loop_transform(self, l: int, q: Sequence[float] | None = None) -> np.ndarray:
        """``f_l(q)`` (seed eq. fl) as a 4x4 array."""
        return self.loop_chain(l, q)[0]

    def loop_screws(self, l: int, q: Sequence[float] | None = None) -> np.ndarray:
        """Signed instantaneous screws ``s_j S_j(q) = s_j Ad_{G_j(q)} Y_j`` of loop ``l`` (seed eq. Si); shape ``(m, 6)``.

        These are the non-zero columns of ``J_l`` in loop order.  Since
        ``exp(s_j q_j Y_j)`` commutes with ``Y_j`` the prefix may include joint ``j``.
        """
        Z = self.loop_screw_array(l)
        pre = self.loop_prefix_transforms(l, q)
        return np.array([Ad(pre[k]) @ Z[k] for k in range(len(Z))]).reshape(-1, 6)

    def jacobian(self, q: Sequence[float] | None = None) -> np.ndarray:
        """Overall constraint Jacobian ``J`` (seed eq. J), shape ``(6 gamma, n)``, floats."""
        J = np.zeros((6 * self.gamma, self.n))
        for l, loop in enumerate(self.loops):
            S = self.loop_screws(l, q)
            for k, j in enumerate(loop.joints):
                J[6 * l:6 * l + 6, j] += S[k]
        return J

    def closure_residual(self, q: Sequence[float] | None = None) -> float:
        """Largest entry of ``f_l(q) - I`` over all loops."""
        res = 0.0
        for l in range(self.gamma):
            res = max(res, float(np.max(np.abs(self.loop_transform(l, q) - np.eye(4)))))
        return res

    def require_closed(self, q: Sequence[float] | None = None, tol: float = 1e-9) -> float:
        """Raise :class:`NotClosedError` naming the first open loop; return the residual."""
        scale = max(1.0, float(np.max(np.abs(self.screw_array()))) if self.n else 1.0)
        res = 0.0
        for l, loop in enumerate(self.loops):
            r = float(np.max(np.abs(self.loop_transform(l, q) - np.eye(4))))
            if r > tol * scale:
                raise NotClosedError(
                    f"{self.source or self.name}: loop '{loop.name}' does not close at the configuration "
                    f"of interest (residual {r:.3g}); use --assemble or --at")
            res = max(res, r)
        return res


def fundamental_cycles(joint_bodies: Sequence[tuple[str, str]], ground: str | None = None,
                       where: str = "model") -> list[tuple[tuple[int, ...], tuple[int, ...]]]:
    """Fundamental cycles of the topological graph (bodies = vertices, joints = edges).

    A spanning tree is grown breadth-first from the ground body; each
    co-tree joint closes one cycle.  The cycle is traversed from the last
    common tree ancestor of its two bodies out along the tree to body A of
    the co-tree joint, across it to B, and back along the tree: joints passed
    from their body A to their body B get sign +1, the others -1.

    Parameters
    ----------
    joint_bodies : sequence of (A, B)
        For each joint, the body it moves relative to (A) and the moved body (B).
    ground : str, optional
        Root of the spanning tree; default "ground" if present, else the first body named.

    Returns
    -------
    list of (joints, signs)
        One tuple of joint indices and one tuple of signs per co-tree joint,
        in increasing co-tree joint order.

    Examples
    --------
    >>> fundamental_cycles([("ground", "a"), ("a", "b"), ("b", "c"), ("ground", "c")])
    [((0, 1, 2, 3), (1, 1, 1, -1))]
    """
    bodies: list[str] = []
    for a, b in joint_bodies:
        for x in (a, b):
            if x not in bodies:
                bodies.append(x)
    if not bodies:
        return []
    root = ground if ground is not None else ("ground" if "ground" in bodies else bodies[0])
    adj: dict[str, list[tuple[int, str]]] = {b: [] for b in bodies}
    for j, (a, b) in enumerate(joint_bodies):
        if a == b:
            raise ModelError(f"{where}: joint {j + 1} connects body '{a}' to itself")
        adj[a].append((j, b))
        adj[b].append((j, a))
    parent: dict[str, tuple[int, str] | None] = {root: None}
    depth = {root: 0}
    tree: set[int] = set()
    queue = deque([root])
    while queue:
        u = queue.popleft()
        for j, v in sorted(adj[u]):
            if v not in parent:
                parent[v] = (j, u)
                depth[v] = depth[u] + 1
                tree.add(j)
                queue.append(v)
    unreached = [b for b in bodies if b not in parent]
    if unreached:
        raise ModelError(f"{where}: body '{unreached[0]}' is not connected to '{root}'")

    def path_up(b: str) -> list[tuple[int, str]]:
        """Joints from body b up to the root, each with the body it enters going up."""
        out = []
        while parent[b] is not None:
            j, p = parent[b]
            out.append((j, p))
            b = p
        return out

    def sign(j: int, frm: str) -> int:
        return 1 if joint_bodies[j][0] == frm else -1

    cycles = []
    for c in range(len(joint_bodies)):
        if c in tree:
            continue
        a, b = joint_bodies[c]
        up_a, up_b = path_up(a), path_up(b)
        anc_a = [a] + [p for _, p in up_a]
        anc_b = [b] + [p for _, p in up_b]
        set_b = set(anc_b)
        lca = next(x for x in anc_a if x in set_b)
        # down from the common ancestor to A (reverse of A's upward path)
        seg_a = []
        x = a
        while x != lca:
            j, p = parent[x]
            seg_a.append((j, sign(j, p)))
            x = p
        seg_a.reverse()
        seg_b = []
        x = b
        while x != lca:
            j, p = parent[x]
            seg_b.append((j, sign(j, x)))
            x = p
        seq = seg_a + [(c, 1)] + seg_b
        cycles.append((tuple(j for j, _ in seq), tuple(s for _, s in seq)))
    return cycles
