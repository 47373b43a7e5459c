"""The engine: the seed's recursive Taylor expansion of the loop constraints.

This module is the only place where the recursion is written (seed eqs.
dSk, hk, dkf, dkfinv).  It is generic over the coefficient ring
(:mod:`pinlocal.rings`), so the same code yields

* differentials evaluated at many numeric directions ``x`` (``NumericRing``),
* exact rational polynomial coefficients, parameters kept symbolic (``ExactRing``),
* floating polynomial coefficients for models given in floats (``FloatPolyRing``).

Notation.  For loop ``l`` with signed screws ``Z_j = s_j S_j(q)`` in loop
order and directions ``x``, ``d^k S_j`` is the ``k``-th derivative of
``t -> Z_j(q + t x)`` at ``t = 0``, a homogeneous polynomial of degree ``k``
in ``x``.  The seed's relation (dSk),

    d^k S_i = sum_{j<i} sum_{r=0}^{k-1} C(k-1, r) [d^r S_j, d^(k-r-1) S_i] x_j,

is evaluated with the sum over ``j`` moved inside the (bilinear) bracket:
``P_i^(r) = sum_{j<i} x_j d^r S_j`` is a running prefix sum, so

    d^k S_i = sum_{r=0}^{k-1} C(k-1, r) [P_i^(r), d^(k-r-1) S_i],

which costs ``O(m k)`` brackets per order instead of ``O(m^2 k)`` (the
``j = i`` term of (dSk) vanishes by antisymmetry).  Then
``h^(k) = P_{m+1}^(k-1)`` (eq. hk) and (eqs. dkf, dkfinv, with f(q) = I)

    d^k f    = hat h^(k) - sum_{i=1}^{k-1} C(k-1, i-1) d^i f d^(k-i) f^-1,
    d^k f^-1 = - sum_{i=1}^{k} C(k, i) d^i f d^(k-i) f^-1.

Matrices are stored as their top 3x4 block: every derivative of a curve in
SE(3) has a zero bottom row.
"""
from __future__ import annotations

from dataclasses import dataclass
from math import comb, factorial
from typing import Any, Sequence

import flint
import numpy as np

from .budget import checkpoint
from .errors import ModelError
from .mechanism import Mechanism
from .rings import ExactRing, FloatPolyRing, NumericRing
from .screws import bracket_c, hat_c, matmul_c

__all__ = ["LoopSeries", "Expansion", "expand_loop", "expand", "evaluate", "loop_constants", "poly_to_sympy"]


@dataclass(frozen=True)
class LoopSeries:
    """Differentials of one loop (ring elements).

    Attributes
    ----------
    joints : tuple of int
        Global joint indices in loop order (the loop's variables).
    dS : list of list of 6-lists
        ``dS[k][i]`` = d^k of the signed screw at loop position ``i`` (eq. dSk), ``k = 0..order-1``
        (``order`` when ``screw_order`` asked for more).
    df : list of 3x4 nested lists
        ``df[k]`` = d^k f_l (eq. dkf), ``k = 1..order``; ``df[0]`` is ``None`` (it is I).
    dfinv : list of 3x4 nested lists
        ``dfinv[k]`` = d^k f_l^-1 (eq. dkfinv), same indexing.
    """

    joints: tuple[int, ...]
    dS: list
    df: list
    dfinv: list


def expand_loop(screws: Sequence[Sequence[Any]], variables: Sequence[Any], order: int,
                zero: Any, screw_order: int | None = None, exact: bool = False) -> LoopSeries:
    """Differentials of ``f = prod exp(x_j hat Z_j)`` at ``x = 0`` up to ``order`` (eqs. dSk, hk, dkf, dkfinv).

    Parameters
    ----------
    screws : sequence of m 6-sequences of ring elements
        Signed instantaneous screws ``Z_j`` in loop order.
    variables : sequence of m ring elements
        The joint variables ``x_j`` of those positions.
    order : int
        Highest differential ``K >= 1`` of ``f``.
    zero : ring element
        Additive identity (also used for the zero entries of matrices).
    screw_order : int, optional
        Highest differential of the screws to keep (default ``order - 1``,
        which is what ``f`` needs; minors need ``order``).
    exact : bool
        The ring's arithmetic is exact (any order of operations gives the same result): then
        ``d^k f^-1`` is accumulated without keeping the products (:func:`_next_inverse`).

    Returns
    -------
    LoopSeries
        With ``joints`` left empty (filled by :func:`expand`).

    Examples
    --------
    Two revolute joints with parallel axes 1 apart, first order:

    >>> s = expand_loop([[0, 0, 1, 0, 0, 0], [0, 0, 1, 0, -1, 0]], [2, 3], 1, 0)
    >>> s.df[1][1]   # second row of d f: (x1 + x2, 0, 0, -x2) at x = (2, 3)
    [5, 0, 0, -3]
    """
    if order < 1:
        raise ValueError("order must be at least 1")
    m = len(screws)
    smax = order - 1 if screw_order is None else max(screw_order, order - 1)
    # One pass over the loop positions.  P[r] holds the running prefix sum P_i^(r) = sum_{j<i} x_j d^r S_j
    # (r = 0..smax): position i needs P_i^(r) for r < k at level k, and only the totals P_{m+1}^(r) are
    # needed afterwards (eq. hk), so the m prefix sums of every degree are never stored (they dominated
    # the memory of long loops: P_i^(r) has O(i^(r+1)) terms).
    dS: list[list[list]] = [[list(z) for z in screws]] + [[None] * m for _ in range(smax)]
    P: list[list] = [[zero] * 6 for _ in range(max(smax, order))]
    for i in range(m):
        checkpoint("screw position", f"{i + 1}/{m}")      # cooperative --max-seconds; status line on a terminal
        for k in range(1, smax + 1):
            acc = [zero] * 6
            for r in range(k):
                b = bracket_c(P[r], dS[k - 1 - r][i])
                c = comb(k - 1, r)
                acc = [acc[t] + (b[t] * c if c != 1 else b[t]) for t in range(6)]
            dS[k][i] = acc
        xi = variables[i]
        for r in range(len(P)):
            P[r] = [P[r][c] + xi * dS[r][i][c] for c in range(6)]

    df: list = [None]
    dfinv: list = [None]
    for k in range(1, order + 1):
        checkpoint("degree", f"{k}/{order}")
        h = P[k - 1]                              # h^(k) = sum_i x_i d^(k-1) S_i  (eq. hk)
        P[k - 1] = None                           # not needed again
        fk = hat_c(h, zero)
        del h
        df.append(fk)
        dfinv.append(_next_inverse(fk, df, dfinv, k, exact) if k > 1 else [[-v for v in row] for row in fk])
    return LoopSeries(joints=(), dS=dS, df=df, dfinv=dfinv)


def _next_inverse(fk: list, df: list, dfinv: list, k: int, exact: bool) -> list:
    """Complete ``fk = hat h^(k)`` to ``d^k f`` in place (eq. dkf) and return ``d^k f^-1`` (eq. dkfinv).

    The products ``p_i = d^i f d^(k-i) f^-1`` (``i = 1..k-1``) occur in both equations: each is
    formed once (they dominate the cost at high order: polynomial products of degrees ``i`` and
    ``k - i``).  Exact rings use each ``p_i`` at once and drop it, with
    ``d^k f^-1 = -hat h^(k) - sum_i C(k-1, i) p_i`` (Pascal's rule applied to eqs. dkf, dkfinv),
    so only one product is alive at a time (memory of long loops); floating rings keep the
    products and the first release's order of operations (bit-identical floats).
    """
    gk = [[-v for v in row] for row in fk] if exact else None
    prods = []
    for i in range(1, k):
        p = matmul_c(df[i], dfinv[k - i])
        c = comb(k - 1, i - 1)
        for a in range(3):
            row = fk[a]
            for b in range(4):
                row[b] = row[b] - (p[a][b] * c if c != 1 else p[a][b])
        if exact:
            c2 = comb(k - 1, i)
            for a in range(3):
                row = gk[a]
                for b in range(4):
                    row[b] = row[b] - (p[a][b] * c2 if c2 != 1 else p[a][b])
        else:
            prods.append(p)
        del p
    if exact:
        return gk
    gk = [[-fk[a][b] for b in range(4)] for a in range(3)]   # i = k term: d^k f . f^-1(q) = d^k f
    for i in range(1, k):
        c = comb(k, i)
        p = prods[i - 1]
        gk = [[gk[a][b] - p[a][b] * c for b in range(4)] for a in range(3)]
    return gk


def loop_constants(mechanism: Mechanism, l: int, ring: Any, q: Sequence[float] | None = None) -> list[list]:
    """Signed screws ``s_j S_j(q)`` of loop ``l`` as ring constants.

    At the reference configuration the model's own entries are used, so exact
    models stay exact; elsewhere ``S_j(q) = Ad_{G_j(q)} Y_j`` is computed in floats.
    """
    loop = mechanism.loops[l]
    if q is None and mechanism.q0 is None:
        return [[ring.constant(e, loop.joints) for e in z] for z in mechanism.loop_reference_screws(l)]
    S = mechanism.loop_screws(l, q)
    return [[ring.constant(float(e), loop.joints) for e in row] for row in S]


@dataclass(frozen=True)
class Expansion:
    """Taylor expansion of all loop constraints of a mechanism at a configuration.

    Attributes
    ----------
    mechanism : Mechanism
    order : int
    ring : NumericRing | ExactRing | FloatPolyRing
    q : ndarray or None
        Configuration of interest (``None``: the mechanism's ``q0``).
    loops : tuple of LoopSeries
    """

    mechanism: Mechanism
    order: int
    ring: Any
    q: np.ndarray | None
    loops: tuple[LoopSeries, ...]

    @property
    def exact(self) -> bool:
        return bool(self.ring.exact)

    def taylor_term(self, l: int, k: int) -> list[list]:
        """``T_k = (1/k!) d^k f_l`` (top 3x4 block; the bottom row is zero)."""
        d = self.loops[l].df[k]
        return [[self.ring.scale(e, _inv_factorial(k, self.ring)) for e in row] for row in d]

    def partial_sum(self, l: int, k: int) -> list[list]:
        """``T_1 + ... + T_k`` for loop ``l`` (the seed's display (df4bar))."""
        acc = self.taylor_term(l, 1)
        for i in range(2, k + 1):
            t = self.taylor_term(l, i)
            acc = [[acc[a][b] + t[a][b] for b in range(4)] for a in range(3)]
        return acc


def poly_to_sympy(expansion: Expansion, c: Any, joints: Sequence[int], tol: float = 0.0) -> Any:
    """One coefficient ``c`` of ``expansion`` as a sympy expression in ``x1..xn`` (and the parameters).

    A conversion of a ring element, used by :class:`pinlocal.analysis.LocalSystem` and the
    reports; ``joints`` are the loop's joint indices (floating terms are stored per loop),
    ``tol`` drops floating terms of smaller magnitude.
    """
    import sympy as sp

    ring = expansion.ring
    if ring.exact:
        return ring.sympy(c)
    xs = sp.symbols(f"x1:{expansion.mechanism.n + 1}")
    out = sp.Integer(0)
    for e, v in ring.terms(c, joints, tol):
        t = sp.Float(v, 15)
        for x, k in zip(xs, e):
            if k:
                t *= x ** k
        out += t
    return out


def _inv_factorial(k: int, ring: Any) -> Any:
    if ring.exact:
        return flint.fmpq(1, factorial(k))
    return 1.0 / factorial(k)


def _choose_ring(mechanism: Mechanism, q: Sequence[float] | None, exact: bool | None) -> Any:
    can_exact = mechanism.exact and (q is None or not np.any(np.asarray(q, dtype=float)))
    if exact is None:
        exact = can_exact
    if exact and not can_exact:
        raise ModelError(f"{mechanism.source or mechanism.name}: exact expansion needs rational screws "
                         "at the reference configuration")
    if exact:
        return ExactRing(mechanism.n, mechanism.parameters)
    return FloatPolyRing(mechanism.n)


def expand(mechanism: Mechanism, order: int, *, q: Sequence[float] | None = None,
           exact: bool | None = None, ring: Any = None, screw_order: int | None = None,
           check_closure: bool = True) -> Expansion:
    """Taylor expansion of every loop constraint up to ``order`` (seed eqs. fTaylor, dkf).

    Parameters
    ----------
    mechanism : Mechanism
    order : int
        ``K >= 1``.
    q : array_like of shape (n,), optional
        Configuration of interest (default: ``mechanism.q0``, else 0).  It must close the loops.
    exact : bool, optional
        Force exact (rational) or floating coefficients; default: exact when the model is.
        Floating models keep parameters only in exact mode, so parameters are
        substituted by their values for floating expansions.
    ring : optional
        A ring object (e.g. ``NumericRing(X)``) overriding ``exact``.
    screw_order : int, optional
        Also keep ``d^k S`` up to this order (minors need ``order``).

    Returns
    -------
    Expansion

    Examples
    --------
    >>> import pinlocal
    >>> m = pinlocal.load(pinlocal.model_path("four_bar"))
    >>> e = expand(m, 1)
    >>> e.ring.sympy(e.taylor_term(0, 1)[1][3])
    -L*x1 - 2*L*x2 - L*x3
    """
    if not isinstance(order, int) or order < 1:
        raise ModelError(f"{mechanism.source or mechanism.name}: order must be an integer >= 1")
    if ring is None:
        ring = _choose_ring(mechanism, q, exact)
    mech = mechanism
    if mech.parameters and not getattr(ring, "parameters", ()):
        mech = mech.substituted()
    if check_closure:
        mech.require_closed(q)
    series = []
    for l, loop in enumerate(mech.loops):
        checkpoint("loop", f"{l + 1}/{mech.gamma}")
        consts = loop_constants(mech, l, ring, q)
        s = expand_loop(consts, ring.variables(loop.joints), order, ring.zero(loop.joints),
                        screw_order=screw_order, exact=bool(getattr(ring, "exact", False)))
        series.append(LoopSeries(joints=loop.joints, dS=s.dS, df=s.df, dfinv=s.dfinv))
    return Expansion(mechanism=mechanism, order=order, ring=ring,
                     q=None if q is None else np.asarray(q, dtype=float), loops=tuple(series))


def evaluate(mechanism: Mechanism, X: np.ndarray, order: int, *, q: Sequence[float] | None = None
             ) -> np.ndarray:
    """Taylor terms ``T_k(x)`` of every loop at many directions at once.

    Parameters
    ----------
    X : ndarray of shape (B, n) or (n,)
    order : int

    Returns
    -------
    ndarray of shape (B, gamma, order, 4, 4)
        ``out[b, l, k-1] = (1/k!) d^k f_l(X[b])`` (bottom rows zero).
    """
    ring = NumericRing(X)
    e = expand(mechanism, order, q=q, ring=ring)
    B = ring.X.shape[0]
    out = np.zeros((B, mechanism.gamma, order, 4, 4))
    for l in range(mechanism.gamma):
        for k in range(1, order + 1):
            t = e.taylor_term(l, k)
            for a in range(3):
                for b in range(4):
                    out[:, l, k - 1, a, b] = ring.to_array(t[a][b])
    return out
