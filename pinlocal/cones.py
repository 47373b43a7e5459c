"""The kinematic tangent cone ``C^K V`` through the sequence ``K^1 ⊇ K^2 ⊇ ...`` (seed eqs. CqV, Ki).

``K^i`` is the set of ``x`` for which there are ``y, z, ...`` with ``H^(1) = ... = H^(i) = 0``
(eq. Hi), i.e. the velocities of polynomial arcs ``q(t) = q0 + x t + y t^2/2 + ...`` with
``f_l(q(t)) = I + O(t^(i+1))``.

How it is computed (no CAS).  The reduction :func:`pinlocal.local.reduce` writes
``x = x(u)`` with ``x(u)`` analytic and ``x'(0) = kernel``; the map
``x -> (xi_c(x), x_f)`` is a local diffeomorphism and ``xi_rest = g(x_f) + O(xi_c)``, so an
arc has ``f(q(t)) = I + O(t^(i+1))`` iff its free part ``u(t)`` has ``g(u(t)) = O(t^(i+1))``
while the pivot part follows ``x(u(t))`` to that order.  Existence of ``y`` (order 2) is
the linear solvability of ``J y = -(quadratic)``, i.e. the quadratic part of ``g`` must
vanish at ``u'(0)``; at higher orders the free kernel components of ``y, z, ...`` are the
coefficients of ``u(t)``, which enter through ``g``.  Hence ``K^i = kernel . A^i`` with

* ``A^i = R^d`` for ``i < m`` (``m`` the lowest degree of a non-zero bifurcation equation),
* for ``i >= m`` and ``d = 1``: ``A^i = {0}``;
* for ``d = 2``: the union of the real tangent lines ``l`` whose best arc has contact
  ``>= i + 1``; the best arcs are the real integer-exponent prefixes of the Puiseux roots of
  one equation (:func:`pinlocal.local.germ`), exact for one bifurcation equation and a
  certified lower bound otherwise; verified smooth branches have infinite contact.

The sequence is reported with the order ``kappa`` from which it is constant (``C^K V = K^kappa``)
and its dimension.
"""
from __future__ import annotations

from dataclasses import dataclass

import flint
import numpy as np

from .local import Germ, Reduction

__all__ = ["TangentCone", "tangent_cone", "linear_forms_text"]


@dataclass(frozen=True)
class TangentCone:
    """``C^K V`` at ``q0`` (seed eq. CqV).

    Attributes
    ----------
    order : int
        ``kappa``: ``K^i = K^kappa`` for all ``i >= kappa`` (to the available order).
    dimension : int
        Dimension of ``C^K V`` (0: only the zero vector, no smooth motion).
    lines : list of ndarray (n,)
        When ``C^K V`` is a finite union of lines: unit directions in joint space.
    exact_lines : list of list of fmpq or None
        The same as rational direction vectors (exact models with rational tangents).
    sequence : list of (int, int)
        ``(i, dim K^i)`` for ``i = 1..order``.
    full : bool
        ``C^K V = ker J`` (every kernel vector is tangent to a smooth arc).
    """

    order: int
    dimension: int
    lines: list
    exact_lines: list
    sequence: list
    full: bool

    @property
    def stable_from(self) -> int:
        """``kappa``: the sequence ``K^i`` (seed eq. Ki) is constant from ``i = kappa`` on (same as ``order``)."""
        return self.order


def tangent_cone(reduction: Reduction, g: Germ) -> TangentCone:
    """Assemble ``C^K V`` from a reduction and the germ of its bifurcation equations (module docstring)."""
    d = reduction.d
    K = reduction.kernel
    if d == 0:
        return TangentCone(1, 0, [], [], [(1, 0)], True)
    if g.min_order is None:            # all bifurcation equations vanish: K^i = ker J
        return TangentCone(1, d, [], [], [(1, d)], True)
    m = g.min_order
    lines, exact_lines, seq = [], [], []
    if g.sequence is not None:
        return TangentCone(g.cone_order, g.cone_dimension, [], [], list(g.sequence), False)
    for i in range(1, g.cone_order + 1):
        if i < m:
            seq.append((i, d))
        else:
            seq.append((i, 1 if any(ln.contact is None or ln.contact >= i + 1 for ln in g.cone_lines) else 0))
    for ln in g.cone_lines:
        if ln.contact is not None:
            continue
        v = K @ ln.direction
        lines.append(v / np.linalg.norm(v))
        if reduction.exact and ln.exact_direction is not None:
            Kq = _exact_kernel(reduction)
            exact_lines.append([sum((Kq[a][b] * ln.exact_direction[b] for b in range(d)), flint.fmpq(0))
                                for a in range(reduction.n)])
        else:
            exact_lines.append(None)
    return TangentCone(g.cone_order, g.cone_dimension, lines, exact_lines, seq, False)


def _exact_kernel(reduction: Reduction) -> list:
    """The kernel basis as rationals (the linear part of the exact ``x(u)``)."""
    n, d = reduction.n, reduction.d
    out = [[flint.fmpq(0)] * d for _ in range(n)]
    for i, p in enumerate(reduction.x_of_u):
        for mon, c in p.terms():
            if sum(mon) == 1:
                out[i][list(mon).index(1)] = c
    return out


def linear_forms_text(direction: list, names: list[str] | None = None) -> str:
    """The line spanned by a rational ``direction`` as ``V(l_1, ..., l_{n-1})`` (canonical rref of its annihilator).

    >>> linear_forms_text([flint.fmpq(1), 0, flint.fmpq(-1), 0])
    'V(x1 + x3, x2, x4)'
    """
    n = len(direction)
    names = names or [f"x{i + 1}" for i in range(n)]
    v = [flint.fmpq(c) if not isinstance(c, flint.fmpq) else c for c in direction]
    k = next(i for i in range(n) if v[i] != 0)
    rows = []                      # annihilator of v: e_j - (v_j / v_k) e_k, j != k
    for j in range(n):
        if j == k:
            continue
        row = [flint.fmpq(0)] * n
        row[j] = flint.fmpq(1)
        row[k] = -v[j] / v[k]
        rows.append(row)
    if not rows:
        return "V()"
    A = flint.fmpq_mat(rows)
    R, rk = A.rref()
    forms = []
    for i in range(rk):
        coeffs = [R[i, j] for j in range(n)]
        den = 1
        for c in coeffs:
            den = den * int(c.q) // np.gcd(den, int(c.q))
        ints = [int(c * den) for c in coeffs]
        terms = []
        for j, a in enumerate(ints):
            if a == 0:
                continue
            sign = "-" if a < 0 else "+"
            mag = "" if abs(a) == 1 else f"{abs(a)}*"
            terms.append((sign, f"{mag}{names[j]}"))
        s = ("-" if terms[0][0] == "-" else "") + terms[0][1]
        for sign, t in terms[1:]:
            s += f" {sign} {t}"
        forms.append(s)
    return "V(" + ", ".join(forms) + ")"
