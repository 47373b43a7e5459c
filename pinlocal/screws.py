"""se(3) screw algebra in omega-first coordinates (SPEC section 2).

Conventions, stated once for the whole package:

* A screw (twist) is ``Y = (w; v)`` in R^6, angular part first.  A revolute
  joint with unit axis ``e`` through point ``p`` has ``Y = (e; p x e)``, a
  prismatic joint ``Y = (0; e)``, a helical joint of pitch ``h``
  ``Y = (e; p x e + h e)``.
* ``hat(Y) = [[skew(w), v], [0, 0]]`` (4x4), the matrix form in se(3).
* Lie bracket ``[X, Y] = (wX x wY; wX x vY - wY x vX) = ad_X Y``, equal to
  ``hat(X) hat(Y) - hat(Y) hat(X)``.
* ``Ad_g = [[R, 0], [skew(p) R, R]]`` for ``g = (R, p)``.

Two families of functions live here:

* ``bracket_c``, ``hat_c``, ``matmul_c``, ``cross_c`` work on sequences of
  *coefficients of any commutative ring* (numbers, numpy arrays of a batch,
  exact polynomials, floating polynomials).  They are the single
  implementation of the algebra the expansion engine uses.
* ``skew``, ``hat``, ``vee``, ``bracket``, ``ad``, ``Ad``, ``exp_screw`` are
  the usual numpy versions for numeric work (placements, Jacobians).

Pinocchio stores Motion vectors linear first, ``(v; w)``; use
:func:`from_pinocchio` / :func:`to_pinocchio` to swap.
"""
from __future__ import annotations

from typing import Any, Sequence

import numpy as np

__all__ = [
    "cross_c", "bracket_c", "hat_c", "matmul_c",
    "skew", "hat", "vee", "bracket", "ad", "Ad", "exp_screw", "inverse_transform",
    "revolute_screw", "prismatic_screw", "helical_screw",
    "from_pinocchio", "to_pinocchio",
]


# --------------------------------------------------------------------------
# Ring-generic algebra (coefficients only need +, - and *)
# --------------------------------------------------------------------------

def cross_c(a: Sequence[Any], b: Sequence[Any]) -> list:
    """Cross product of two 3-vectors over any commutative ring."""
    return [a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0]]


def bracket_c(x: Sequence[Any], y: Sequence[Any]) -> list:
    """Lie bracket ``[X, Y] = (wX x wY; wX x vY - wY x vX)`` over any ring.

    Examples
    --------
    >>> bracket_c([0, 0, 1, 0, 0, 0], [0, 0, 1, 0, -1, 0])
    [0, 0, 0, 1, 0, 0]
    """
    wx, vx, wy, vy = x[:3], x[3:], y[:3], y[3:]
    w = cross_c(wx, wy)
    a = cross_c(wx, vy)
    b = cross_c(wy, vx)
    return w + [a[0] - b[0], a[1] - b[1], a[2] - b[2]]


def hat_c(x: Sequence[Any], zero: Any = 0) -> list:
    """Top 3x4 block of ``hat(X)`` as nested lists over any ring.

    The bottom row of every element of se(3) and of every derivative of a
    curve in SE(3) is zero, so the engine only stores the top three rows.
    """
    w1, w2, w3, v1, v2, v3 = x
    return [[zero, -w3, w2, v1],
            [w3, zero, -w1, v2],
            [-w2, w1, zero, v3]]


def matmul_c(a: Sequence[Sequence[Any]], b: Sequence[Sequence[Any]]) -> list:
    """Product of two 4x4 matrices with zero bottom rows, given as 3x4 blocks.

    ``[[A, a], [0, 0]] [[B, b], [0, 0]] = [[A B, A b], [0, 0]]``: the
    translation column of the right factor is multiplied by ``A`` only.
    """
    out = []
    for i in range(3):
        ai = a[i]
        row = [ai[0] * b[0][j] + ai[1] * b[1][j] + ai[2] * b[2][j] for j in range(4)]
        out.append(row)
    return out


# --------------------------------------------------------------------------
# numpy versions
# --------------------------------------------------------------------------

def skew(w: np.ndarray) -> np.ndarray:
    """3x3 skew-symmetric matrix with ``skew(w) @ u == cross(w, u)``; batched over leading axes."""
    w = np.asarray(w)
    z = np.zeros_like(w[..., 0])
    return np.stack([np.stack([z, -w[..., 2], w[..., 1]], -1),
                     np.stack([w[..., 2], z, -w[..., 0]], -1),
                     np.stack([-w[..., 1], w[..., 0], z], -1)], -2)


def hat(y: np.ndarray) -> np.ndarray:
    """4x4 matrix form ``[[skew(w), v], [0, 0]]`` of a screw ``y = (w; v)``."""
    y = np.asarray(y, dtype=float)
    m = np.zeros(y.shape[:-1] + (4, 4))
    m[..., :3, :3] = skew(y[..., :3])
    m[..., :3, 3] = y[..., 3:]
    return m


def vee(m: np.ndarray) -> np.ndarray:
    """Inverse of :func:`hat` (the antisymmetric part of the rotation block is read)."""
    m = np.asarray(m, dtype=float)
    w = np.stack([m[..., 2, 1] - m[..., 1, 2], m[..., 0, 2] - m[..., 2, 0],
                  m[..., 1, 0] - m[..., 0, 1]], -1) / 2
    return np.concatenate([w, m[..., :3, 3]], -1)


def bracket(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Numeric Lie bracket ``[X, Y]``, batched over leading axes."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    w = np.cross(x[..., :3], y[..., :3])
    v = np.cross(x[..., :3], y[..., 3:]) - np.cross(y[..., :3], x[..., 3:])
    return np.concatenate([w, v], -1)


def ad(x: np.ndarray) -> np.ndarray:
    """6x6 matrix ``ad_X`` with ``ad(X) @ Y == bracket(X, Y)``."""
    x = np.asarray(x, dtype=float)
    out = np.zeros(x.shape[:-1] + (6, 6))
    out[..., :3, :3] = skew(x[..., :3])
    out[..., 3:, 3:] = skew(x[..., :3])
    out[..., 3:, :3] = skew(x[..., 3:])
    return out


def Ad(g: np.ndarray) -> np.ndarray:
    """6x6 adjoint ``[[R, 0], [skew(p) R, R]]`` of a 4x4 rigid transformation."""
    g = np.asarray(g, dtype=float)
    R, p = g[..., :3, :3], g[..., :3, 3]
    out = np.zeros(g.shape[:-2] + (6, 6))
    out[..., :3, :3] = R
    out[..., 3:, 3:] = R
    out[..., 3:, :3] = skew(p) @ R
    return out


def exp_screw(y: np.ndarray, q: float | np.ndarray) -> np.ndarray:
    """Closed-form ``exp(q hat(Y))`` (Rodrigues / Chasles), for any screw.

    Works for unit or non-unit angular parts (revolute, helical) and for
    ``w = 0`` (prismatic).  ``q`` may be an array; the result then has shape
    ``q.shape + (4, 4)``.

    Examples
    --------
    >>> g = exp_screw(np.array([0, 0, 1, 0, -1, 0]), np.pi / 2)
    >>> np.round(g[:3, 3], 12).tolist()   # rotation about the axis through (1, 0, 0)
    [1.0, -1.0, 0.0]
    """
    y = np.asarray(y, dtype=float)
    q = np.asarray(q, dtype=float)
    w, v = y[:3], y[3:]
    th = float(np.linalg.norm(w))
    W = skew(w)
    W2 = W @ W
    qq = q[..., None, None]
    g = np.zeros(q.shape + (4, 4))
    g[..., 3, 3] = 1.0
    if th < 1e-300:
        g[..., :3, :3] = np.eye(3)
        g[..., :3, 3] = q[..., None] * v
        return g
    t = q * th
    s = np.sin(t)[..., None, None]
    c = np.cos(t)[..., None, None]
    # exp(q W) = I + sin(q|w|)/|w| W + (1-cos(q|w|))/|w|^2 W^2
    g[..., :3, :3] = np.eye(3) + s / th * W + (1 - c) / th**2 * W2
    # V(q) = q I + (1-cos)/|w|^2 W + (q|w| - sin)/|w|^3 W^2
    Vm = qq * np.eye(3) + (1 - c) / th**2 * W + (qq * th - s) / th**3 * W2
    g[..., :3, 3] = Vm @ v
    return g


def inverse_transform(g: np.ndarray) -> np.ndarray:
    """Inverse of a 4x4 rigid transformation."""
    g = np.asarray(g, dtype=float)
    out = np.zeros_like(g)
    Rt = np.swapaxes(g[..., :3, :3], -1, -2)
    out[..., :3, :3] = Rt
    out[..., :3, 3] = -(Rt @ g[..., :3, 3, None])[..., 0]
    out[..., 3, 3] = 1.0
    return out


def revolute_screw(axis: Sequence[Any], point: Sequence[Any]) -> list:
    """``(e; p x e)`` for a revolute joint; entries may be of any ring."""
    e = list(axis)
    return e + cross_c(point, e)


def prismatic_screw(axis: Sequence[Any]) -> list:
    """``(0; e)`` for a prismatic joint."""
    e = list(axis)
    return [e[0] * 0, e[0] * 0, e[0] * 0] + e


def helical_screw(axis: Sequence[Any], point: Sequence[Any], pitch: Any) -> list:
    """``(e; p x e + h e)`` for a helical joint of pitch ``h``."""
    e = list(axis)
    m = cross_c(point, e)
    return e + [m[i] + pitch * e[i] for i in range(3)]


def from_pinocchio(motion_or_jacobian: np.ndarray) -> np.ndarray:
    """Convert Pinocchio's linear-first ``(v; w)`` rows to omega-first ``(w; v)``."""
    a = np.asarray(motion_or_jacobian)
    return np.concatenate([a[3:6], a[0:3]], axis=0)


def to_pinocchio(screw: np.ndarray) -> np.ndarray:
    """Convert omega-first ``(w; v)`` rows to Pinocchio's linear-first ``(v; w)``."""
    a = np.asarray(screw)
    return np.concatenate([a[3:6], a[0:3]], axis=0)
