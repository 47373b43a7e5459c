"""The tolerances of the floating decisions: one frozen object, carried on every result and reported.

Exact (rational) models decide everything exactly; the tolerances are then reported but do not
change the answer.  Floating models use these numbers and nothing else: every floating rank,
zero, root or membership decision of the package reads its threshold from a
:class:`Tolerances` (bottom layer: no pinlocal imports).

``--tol`` / ``tol=`` sets :attr:`Tolerances.rank` and :attr:`Tolerances.zero` (README: Command line); the
other fields are the inner thresholds of the algorithms, with the defaults below.

Examples
--------
>>> t = Tolerances.from_tol(1e-6)
>>> t.rank, t.zero, t.residual
(1e-06, 1e-06, 1e-10)
>>> Tolerances.coerce(None) == Tolerances()
True
>>> sorted(Tolerances().as_dict())[:3]
['backtrack', 'common_zero', 'concurrent_axes']
"""
from __future__ import annotations

from dataclasses import asdict, dataclass, replace
from typing import Any

__all__ = ["Tolerances", "DEFAULT_TOLERANCES", "DEFAULT_TOL", "attribute_docs"]


@dataclass(frozen=True)
class Tolerances:
    """Relative thresholds of the floating decisions (all dimensionless).

    Attributes
    ----------
    rank : float
        Singular values ``<= rank * s_max`` are zero (rank of ``J``, of linear parts, of blocks; ``--tol``).
    zero : float
        A series coefficient ``<= zero *`` (size of the terms of the same degree) is zero (``--tol``).
    noise_floor : float
        The size of a degree is at least ``noise_floor *`` the largest degree size when
        coefficients are cleaned (a degree whose terms all cancel is not its own reference).
    puiseux_zero : float
        Zero threshold (relative to the largest coefficient) inside the floating Newton-Puiseux steps.
    root_cluster : float
        Floating roots closer than this (relative) are one multiple root.
    real_part : float
        A floating root ``z`` is real when ``|Im z| <= real_part * max(1, |z|)``.
    real_part_algebraic : float
        The same for the numerical roots of an irreducible rational factor of degree ``>= 2``.
    membership : float
        A branch satisfies another equation when its coefficients are ``<= membership *`` their
        cancellation-free bound; a floating factorisation or linear system is consistent within
        this (relative).
    isolated : float
        ``d >= 3``: the lowest forms have no common real zero on the unit sphere when the minimum
        of ``sum G_j^2`` (forms scaled to unit largest coefficient) exceeds this.
    degenerate : float
        Rank tolerance of the lowest forms' Jacobian at a tangent direction (``d >= 3``).
    residual : float
        Closure residual accepted by the corrector, relative to the screw scale.
    projection : float
        A point ``x(s a)`` of a regular parametrisation is confirmed on the true ``V`` when its
        Newton projection moves it by at most ``projection * s``.
    kernel : float
        Numerical kernel of a constraint Jacobian during continuation (relative to ``s_max``).
    rank_close : float
        A rank decision with ``sigma_r / sigma_1`` (or the largest neglected singular value) within
        this factor of ``rank`` is reported as close (``certified`` false, a note).
    near_singular : float
        The text warns when a regular configuration is closer than this (joint space, rad /
        characteristic lengths) to a configuration of lower rank.
    nearest_radius : float
        The search for the nearest configuration of lower rank stops at this distance (joint
        space, rad / characteristic lengths): ``nearest_singular`` is null beyond it.
    recentre : float
        Units: the origin is moved to the centroid of the joint axes when it lies farther than
        this many characteristic lengths from it (the moments are otherwise dominated by ``c x w``).
    smooth_gap : float
        Constant-rank check: a point ``q0 + s k`` (``k`` a unit kernel direction, ``s = 1e-3``)
        must project onto the true ``V`` within ``smooth_gap * s^2`` (dimensionless units).
    same_tangent : float
        Two smooth pieces have the same tangent space when the (Frobenius) norm of the difference
        of their orthogonal projectors is at most this (such pieces are not decided as sheets).
    same_point : float
        Continuation: points corrected onto a small sphere of radius ``rho`` closer than
        ``same_point * rho`` are one point (one real half-branch).
    tangent_zero : float
        Continuation: tracing stops ("no tangent direction") when the part of the secant in
        ``ker J`` is shorter than ``tangent_zero * max(1, |secant|)``.
    solver_stop : float
        ``xtol``, ``ftol`` and ``gtol`` of the least-squares solver runs (assembly; the search for
        tangent directions of germs in ``d >= 3`` kernel coordinates).
    newton_step : float
        Newton iterations stop when the step is shorter than this (the polishing of a tangent
        direction, ``d >= 3``); assembly's sliding towards the given configuration keeps a step
        only when it gets nearer by more than this.
    common_zero : float
        ``d >= 3``: a polished tangent direction is a common zero of the lowest forms (scaled to
        unit largest coefficient) when every form is at most this there; otherwise: not decided.
    same_start : float
        ``d >= 3``: a least-squares solution closer than this to a tangent direction found already
        (up to sign, unit sphere) is not polished again.
    same_direction : float
        ``d >= 3``: two polished tangent directions closer than this (up to sign) are one.
    polish_goal : float
        Assembly: Gauss-Newton polishing stops at ``polish_goal *`` the closure goal.
    slide_stop : float
        Assembly: sliding along ``V`` towards the given configuration stops when the tangent
        part of the remaining displacement is shorter than this.
    backtrack : float
        Assembly: the backtracking line search gives up below this fraction of the Newton step.
    unclosable : float
        Assembly: a loop whose best residual with only its own joints moving exceeds
        ``unclosable *`` the closure goal cannot close (restarts stop; the error says so).
    snap : float
        Pinocchio (URDF, MJCF) reader: screw entries below ``snap *`` the largest entry are rounding noise of
        the placements and set to zero (so axis-aligned models stay exact).
    spherical_axes : float
        Pinocchio reader: three revolute joints in a row form a spherical joint only when the
        smallest singular value of their unit axes exceeds this (independent axes).
    concurrent_axes : float
        Pinocchio reader: the axes of such a triple must meet in one point to
        ``concurrent_axes * max(1, largest screw entry)``.
    """

    rank: float = 1e-9
    zero: float = 1e-9
    noise_floor: float = 1e-3
    puiseux_zero: float = 1e-8
    root_cluster: float = 1e-5
    real_part: float = 1e-7
    real_part_algebraic: float = 1e-9
    membership: float = 1e-7
    isolated: float = 1e-6
    degenerate: float = 1e-6
    residual: float = 1e-10
    projection: float = 1e-4
    kernel: float = 1e-8
    rank_close: float = 10.0
    near_singular: float = 1e-2
    nearest_radius: float = 1.0
    recentre: float = 8.0
    smooth_gap: float = 100.0
    same_tangent: float = 1e-6
    same_point: float = 1e-4
    tangent_zero: float = 1e-12
    solver_stop: float = 1e-15
    newton_step: float = 1e-15
    common_zero: float = 1e-12
    same_start: float = 1e-4
    same_direction: float = 1e-6
    polish_goal: float = 1e-3
    slide_stop: float = 1e-12
    backtrack: float = 1e-4
    unclosable: float = 1e3
    snap: float = 1e-13
    spherical_axes: float = 1e-6
    concurrent_axes: float = 1e-9

    @classmethod
    def from_tol(cls, tol: float) -> "Tolerances":
        """The defaults with the user's relative tolerance for ranks and zero coefficients."""
        return cls(rank=float(tol), zero=float(tol))

    @classmethod
    def coerce(cls, tol: "Tolerances | float | None") -> "Tolerances":
        """``None`` -> defaults; a float -> :meth:`from_tol`; a :class:`Tolerances` unchanged."""
        if tol is None:
            return DEFAULT_TOLERANCES
        if isinstance(tol, Tolerances):
            return tol
        return cls.from_tol(float(tol))

    def with_(self, **changes: Any) -> "Tolerances":
        """A copy with some fields changed."""
        return replace(self, **changes)

    def as_dict(self) -> dict[str, float]:
        """The fields as a JSON-ready dict (the ``tolerances`` object of ``analyze --json``)."""
        return {k: float(v) for k, v in asdict(self).items()}


DEFAULT_TOLERANCES = Tolerances()
DEFAULT_TOL = DEFAULT_TOLERANCES.rank      # the historical name of the default relative tolerance


def attribute_docs() -> dict[str, str]:
    """``{field: description}`` from the Attributes section of :class:`Tolerances` (one line each, Markdown quotes).

    The one description of every field: docs/json.md's ``tolerances.*`` rows are this text
    (tests/test_json_docs.py checks it), so a new field is documented once, here.
    """
    doc = Tolerances.__doc__.split("Attributes\n    ----------\n", 1)[1]
    out: dict[str, str] = {}
    name = None
    for line in doc.splitlines():
        if line.startswith("    ") and not line.startswith("        ") and " : " in line:
            name = line.strip().split(" : ")[0]
            out[name] = ""
        elif name is not None and line.strip():
            out[name] = (out[name] + " " + line.strip()).strip()
    return {k: v.replace("``", "`") for k, v in out.items()}
