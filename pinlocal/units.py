"""Dimensionless screws: a characteristic length of the model before any rank or zero decision.

A joint screw ``Y = (w; v)`` mixes a direction ``w`` (dimensionless) with a moment ``v``
(a length): a relative tolerance on ``J`` therefore depends on the unit of length unless the
lengths are measured in a unit of the model itself.  :func:`dimensionless` returns the same
linkage with

* lengths divided by the characteristic length ``ell`` (revolute/helical moments ``v -> v / ell``,
  loop-closure translations ``/ ell``), ``ell`` the power of two nearest to the RMS distance of the
  joint axes from their centroid (a power of two so that the scaling is exact in rationals and
  in binary floating point);
* prismatic joint variables measured in units of ``ell`` (``q' = q / ell``; their screws
  ``(0; e)`` are unchanged): joint space becomes (rad, ell);
* the origin moved to the centroid when it lies far outside the linkage (``|c| > recentre ell``,
  ``Tolerances.recentre``, 8 by default),
  since the moment rows of ``J`` are otherwise dominated by ``c x w`` (ill-conditioned ``Ad``).

Revolute joint variables (radians) are never changed, so the joint space of a revolute linkage
is the same before and after; the answers (ranks, dimensions, types) do not depend on the unit
in which the model was drawn.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace
from fractions import Fraction
from typing import Sequence

import numpy as np

from .expr import as_number, is_exact, is_symbolic, is_zero
from .mechanism import Mechanism
from .tolerances import DEFAULT_TOLERANCES

__all__ = ["Units", "characteristic_length", "dimensionless"]

@dataclass(frozen=True)
class Units:
    """How a model was made dimensionless (:func:`dimensionless`).

    Attributes
    ----------
    length : float
        Characteristic length ``ell`` (a power of two) in the model's unit.
    origin : tuple of 3 float or None
        Centroid the origin was moved to (model units), ``None`` when not moved.
    prismatic : tuple of bool
        Per joint: the variable is a length (prismatic), measured in units of ``ell``.
    """

    length: float
    origin: tuple | None
    prismatic: tuple

    def scale(self) -> np.ndarray:
        """Factors ``q' = q * scale`` from model joint values to dimensionless ones; shape ``(n,)``."""
        return np.array([1.0 / self.length if p else 1.0 for p in self.prismatic])

    def to_dimensionless(self, q: Sequence[float] | None) -> np.ndarray | None:
        return None if q is None else np.asarray(q, dtype=float) * self.scale()

    def to_model(self, x: np.ndarray) -> np.ndarray:
        """Joint values or displacements ``(..., n)`` back in the model's units."""
        return np.asarray(x, dtype=float) / self.scale()


def _is_prismatic(j) -> bool:
    return j.type == "prismatic" or all(is_zero(e) for e in j.screw[:3])


def _foot_points(mech: Mechanism) -> list[tuple[np.ndarray, np.ndarray]]:
    """``(p, w_unit)`` for every revolute/helical axis, ``p = w x v / |w|^2`` its point nearest the origin."""
    out = []
    Y = mech.screw_array()
    for j, y in zip(mech.joints, Y):
        w, v = y[:3], y[3:]
        ww = float(w @ w)
        if _is_prismatic(j) or ww == 0.0:
            continue
        out.append((np.cross(w, v) / ww, w / math.sqrt(ww)))
    return out


def characteristic_length(mech: Mechanism) -> tuple[float, np.ndarray]:
    """RMS distance of the joint axes from their centroid, and the centroid (shape ``(3,)``).

    The centroid is the mean of the axes' points nearest the origin.  A linkage without
    revolute/helical joints, or whose axes all pass through one point, has no length of its
    own: ``ell = 1`` then (its moments carry no information a relative tolerance could mix).
    """
    feet = _foot_points(mech)
    if not feet:
        return 1.0, np.zeros(3)
    P = np.array([p for p, _ in feet])
    # scale before squaring: coordinates of 1e150 must not overflow
    big = float(np.max(np.abs(P)))
    if big == 0.0:
        return 1.0, np.zeros(3)
    c = P.mean(axis=0)
    d2 = [float(np.sum((np.cross((p - c) / big, w)) ** 2)) for p, w in feet]
    ell = math.sqrt(sum(d2) / len(d2)) * big
    return (ell if ell > 0.0 and math.isfinite(ell) else 1.0), c


def _pow2(x: float) -> Fraction:
    k = int(round(math.log2(x)))
    return Fraction(2) ** k


def _exact_point(c: np.ndarray, exact: bool, symbolic: bool):
    """The centroid as model numbers (rational with a small denominator for exact models).

    sympy numbers when the screws are sympy numbers (robots read through Pinocchio), so that
    their arithmetic keeps its precision; ``Fraction`` / ``float`` otherwise (no sympy).
    """
    if exact:
        pts = [Fraction(float(v)).limit_denominator(2 ** 20) for v in c]
        if symbolic:
            import sympy as sp
            return [sp.Rational(v.numerator, v.denominator) for v in pts]
        return pts
    if symbolic:
        import sympy as sp
        return [sp.Float(float(v), 17) for v in c]
    return [float(v) for v in c]


def dimensionless(mechanism: Mechanism, recentre: float | None = None) -> tuple[Mechanism, Units]:
    """The linkage with lengths in units of its characteristic length (module docstring).

    Parameters
    ----------
    mechanism : Mechanism
        Parameters are substituted by their values first.
    recentre : float, optional
        Move the origin to the centroid when it is farther than this many ``ell``
        (default ``Tolerances.recentre``).

    Returns
    -------
    (Mechanism, Units)
        The dimensionless mechanism (exact iff the input is; ``robot`` dropped: the Pinocchio
        model keeps the original units) and the conversion.

    Examples
    --------
    >>> import pinlocal
    >>> m, u = dimensionless(pinlocal.load(pinlocal.model_path("flat_triangle")))
    >>> u.length, [str(e) for e in m.joints[2].screw]
    (1.0, ['0', '0', '1', '0', '-2', '0'])
    """
    mech = mechanism.substituted() if mechanism.parameters else mechanism
    prismatic = tuple(_is_prismatic(j) for j in mech.joints)
    ell, c = characteristic_length(mech)
    recentre = DEFAULT_TOLERANCES.recentre if recentre is None else float(recentre)
    L = _pow2(ell)
    exact = all(is_exact(e) for j in mech.joints for e in j.screw)
    symbolic = any(is_symbolic(e) for j in mech.joints + mech.mimics for e in j.screw)
    Ls = L
    if symbolic:
        import sympy as sp
        Ls = sp.Rational(L.numerator, L.denominator)
    shift = None
    if float(np.linalg.norm(c / ell)) > recentre:
        shift = _exact_point(c, exact, symbolic)
    joints = []
    mprism = tuple(_is_prismatic(mi) for mi in mech.mimics)
    for j, pr in zip(mech.joints + mech.mimics, prismatic + mprism):
        w = [as_number(e) for e in j.screw[:3]]
        v = [as_number(e) for e in j.screw[3:]]
        if shift is not None:      # v' = v - c x w (Ad of the translation by -c)
            cx = [shift[1] * w[2] - shift[2] * w[1], shift[2] * w[0] - shift[0] * w[2],
                  shift[0] * w[1] - shift[1] * w[0]]
            v = [a - b for a, b in zip(v, cx)]
        if not pr:
            v = [e / Ls for e in v]
        joints.append(replace(j, screw=tuple(w + v)))
    loops = []
    cf = None if shift is None else np.array([float(s) for s in shift])
    for lp in mech.loops:
        if lp.closure is None:
            loops.append(lp)
            continue
        C = np.array(lp.closure, dtype=float)
        if cf is not None:     # T C T^-1 with T the translation by -c
            C[:3, 3] = C[:3, 3] + C[:3, :3] @ cf - cf
        C[:3, 3] /= float(L)
        loops.append(replace(lp, closure=tuple(tuple(float(v) for v in row) for row in C)))
    q0 = mech.q0
    if q0 is not None:
        q0 = tuple(float(v) / float(L) if pr else float(v) for v, pr in zip(q0, prismatic))
    out = replace(mech, joints=tuple(joints[:mech.n]), mimics=tuple(joints[mech.n:]), loops=tuple(loops), q0=q0,
                  robot=None)
    units = Units(float(L), None if cf is None else tuple(float(v) for v in cf), prismatic)
    return out, units
