"""Results of the real germ algorithms and the evaluation of equations along arcs.

:class:`Germ`, :class:`HalfBranch`, :class:`ConeLine` (frozen results) and the float series
helpers shared by :mod:`.puiseux` and :mod:`.germ_numeric`: :func:`_eval_along` (an equation along
an arc ``u(tau)``, with a cancellation-free bound) and :func:`_contact` (contact order of an arc
with a set of equations, ``Tolerances.membership``).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Literal, Sequence

import numpy as np

from ..tolerances import Tolerances

__all__ = ["HalfBranch", "ConeLine", "Germ", "GermType", "SplitGerm", "germ_components"]

GermType = Literal["isolated", "regular", "bifurcation", "cusp", "singular"]


@dataclass(frozen=True)
class HalfBranch:
    """A real half-branch of a curve germ in ``u``-space (d <= 2 after elimination).

    Attributes
    ----------
    tangent : ndarray of shape (d,)
        Unit tangent ray (limit of the secant directions).
    smooth : bool
        The branch it belongs to is an analytic curve through 0 (no fractional Puiseux exponent).
    ramification : int
        ``Q``: the half-branch is ``u(tau)`` with ``s = +-tau^Q`` the coordinate along the tangent.
    coeffs : ndarray of shape (d, L)
        ``u(tau) = sum_k coeffs[:, k] tau^k`` (floats; correct for ``k < L``).
    """

    tangent: np.ndarray
    smooth: bool
    ramification: int
    coeffs: np.ndarray

    def point(self, s: float) -> np.ndarray:
        """The point ``u`` of the half-branch at parameter ``s > 0`` (``tau = s^(1/Q)``)."""
        tau = float(s) ** (1.0 / self.ramification)
        return self.coeffs @ (tau ** np.arange(self.coeffs.shape[1]))


@dataclass(frozen=True)
class ConeLine:
    """A line of the tangent-cone computation: direction and the best contact order of arcs along it.

    ``contact`` is the largest ``k`` found with an arc ``u(t) = t a + O(t^2)`` and
    ``g(u(t)) = O(t^k)``; ``None`` means at least ``order + 1`` (to the available order).
    The line belongs to ``K^i`` (seed eq. Ki) iff ``contact >= i + 1``.
    """

    direction: np.ndarray
    exact_direction: tuple | None
    contact: int | None


@dataclass(frozen=True)
class Germ:
    """Real germ at 0 of ``{g = 0}`` in ``R^d``.

    Attributes
    ----------
    local_dimension : int
        Real local dimension.
    half_branches : list of HalfBranch
        When ``local_dimension == 1``: every real half-branch; ``[]`` otherwise.
    type : {"isolated", "regular", "bifurcation", "cusp", "singular"}
    order : int
        Truncation order of the equations the answer rests on.
    min_order : int or None
        Lowest degree of a non-zero equation (``None``: all vanish to ``order``).
    cone_lines : list of ConeLine
        Candidate tangent lines with contact orders (``d >= 1`` with some non-zero equation).
    cone_order, cone_dimension : int
        The sequence ``K^1 ⊇ K^2 ⊇ ...`` of the germ (seed eqs. CqV, Ki) is stable from
        ``cone_order`` on, with this dimension.
    d : int
        Number of variables.
    sequence : list of (int, int or None) or None
        ``(i, dim K^i)`` when the germ computed it directly (``None`` entries: not decided).
    """

    local_dimension: int
    half_branches: list
    type: GermType
    order: int
    min_order: int | None
    cone_lines: list
    cone_order: int
    cone_dimension: int
    d: int
    sequence: list | None = None

    @classmethod
    def isolated(cls, d: int, order: int, *, min_order: int | None = None, cone_lines: list | None = None,
                 cone_order: int = 1, sequence: list | None = None) -> "Germ":
        """``{g = 0} = {0}`` near 0 in ``R^d`` (real local dimension 0)."""
        return cls(0, [], "isolated", order, min_order, list(cone_lines or []), cone_order, 0, d, sequence)

    @classmethod
    def regular(cls, d: int, order: int, *, half_branches: list | None = None) -> "Germ":
        """The equations vanish to ``order``: ``R^d`` itself (a smooth germ of dimension ``d``)."""
        return cls(d, list(half_branches or []), "regular", order, None, [], 1, d, d)


@dataclass(frozen=True)
class SplitGerm(Germ):
    """A :class:`Germ` decided by :func:`split_germ`, with its pieces.

    Attributes
    ----------
    components : tuple of dict
        ``{"dimension": int, "smooth": bool}`` per local irreducible piece (docs/json.md: analyze).
    method : str
        ``"morse"`` (finitely determined: certified by the lowest forms), ``"sheets"``, ``"union"``
        or ``"product"`` (through the truncation order: to be confirmed on the true ``V``).
    sampler : callable or None
        ``sampler(s, rng)`` -> list of points ``u`` (shape ``(d,)``), at least one on every piece,
        at distance about ``s`` from 0, solving the truncated equations of that piece.
    notes : tuple of str
        What the decision rests on that the analysis reports (numerical factoring and its residual,
        parts of the cone sequence not decided).
    """

    components: tuple = ()
    method: str = ""
    sampler: Callable | None = field(default=None, repr=False, compare=False)
    notes: tuple = ()

    def samples(self, s: float, seed: int = 0) -> list:
        return [] if self.sampler is None else self.sampler(float(s), np.random.default_rng(seed))


def germ_components(g: Germ) -> list[dict]:
    """Local irreducible pieces ``(dimension, smooth)`` of a germ (``components`` in docs/json.md).

    A real analytic curve germ is a union of irreducible branches, each made of two real
    half-branches (it is homeomorphic to a line through 0), smooth or not.
    """
    if isinstance(g, SplitGerm) and g.components:
        return [dict(c) for c in g.components]
    if g.type == "isolated" or g.local_dimension == 0:
        return [{"dimension": 0, "smooth": True}]
    if g.local_dimension == 1 and g.half_branches:
        smooth = sum(1 for h in g.half_branches if h.smooth)
        rough = len(g.half_branches) - smooth
        return ([{"dimension": 1, "smooth": True}] * (smooth // 2)
                + [{"dimension": 1, "smooth": False}] * max(rough // 2, 1 if rough else 0))
    return [{"dimension": g.local_dimension, "smooth": g.type == "regular"}]


def _type_of(components: Sequence[dict]) -> str:
    if all(c["dimension"] == 0 for c in components):
        return "isolated"
    if all(c["smooth"] for c in components):
        return "regular" if len(components) == 1 else "bifurcation"
    if max(c["dimension"] for c in components) == 1:
        return "cusp"
    return "singular"


def _series_mul(a: np.ndarray, b: np.ndarray, L: int) -> np.ndarray:
    return np.convolve(a, b)[:L]


def _eval_along(eq: dict, u: np.ndarray, L: int) -> tuple[np.ndarray, np.ndarray]:
    """Series of ``eq(u(tau))`` and of the same with absolute values (cancellation bound), length ``L``."""
    u = u[:, :L]
    if u.shape[1] < L:
        u = np.hstack([u, np.zeros((u.shape[0], L - u.shape[1]))])
    ua = np.abs(u)
    pw, pwa = {}, {}

    def P(i, k, absv):
        store, base = (pwa, ua) if absv else (pw, u)
        if (i, k) not in store:
            if k == 0:
                store[(i, k)] = np.eye(1, L, 0).ravel()
            else:
                store[(i, k)] = _series_mul(P(i, k - 1, absv), base[i], L)
        return store[(i, k)]

    val = np.zeros(L)
    bnd = np.zeros(L)
    for mon, c in eq.items():
        t = np.eye(1, L, 0).ravel()
        ta = t.copy()
        for i, k in enumerate(mon):
            if k:
                t = _series_mul(t, P(i, k, False), L)
                ta = _series_mul(ta, P(i, k, True), L)
        val += float(c) * t
        bnd += abs(float(c)) * ta
    return val, bnd


def _contact(eqs: list[dict], u: np.ndarray, L: int, tols: Tolerances) -> int | None:
    """Smallest ``k`` with a non-zero ``tau^k`` coefficient of some equation along ``u(tau)``; ``None``: none below ``L``."""
    best = None
    for e in eqs:
        val, bnd = _eval_along(e, u, L)
        nz = [k for k in range(L) if abs(val[k]) > tols.membership * max(bnd[k], 1e-300)]
        if nz:
            best = nz[0] if best is None else min(best, nz[0])
    return best
