"""``d_max``: the maximal rank of ``J`` over ``V^n`` (the open chains; seed section 2).

Exact models (rational screws) decide it without floating point.  ``J(q)`` is a polynomial
matrix in ``(cos q_j, sin q_j)`` (revolute), ``q_j`` (prismatic) and, for helical joints, also in
``q_j`` through the translation ``h q_j`` along the axis.  The real configurations are Zariski
dense in the product of the cylinders ``{c^2 + s^2 = 1} x C`` (``q`` is transcendental over
``C(cos q, sin q)``), so ``d_max`` is the generic rank of that matrix on the product, and the rank
at any point of it is a lower bound.  Points are taken with rational cosines and sines from the
Pythagorean parametrisation ``c = (1 - t^2) / (1 + t^2)``, ``s = 2 t / (1 + t^2)`` and an independent
helical translation parameter, all over the prime field ``GF(p)``, ``p = 2^61 - 1``: a minor that is
non-zero there is non-zero over ``Q`` (the screws are ``p``-integral), so every sample is a
certified lower bound; the generic rank is reached except with probability ``<= deg / p`` per
sample (Schwartz-Zippel).  Together with the screw-algebra upper bound of the seed's remark,
``d_max`` is then decided exactly whenever both agree (the usual case) and with an error
probability below ``1e-15`` otherwise.  ``--tol`` plays no role here.

Floating models: numerical rank (:func:`pinlocal.linalg.numerical_rank` on the dimensionless ``J``)
at seeded random configurations.
"""
from __future__ import annotations

import random
from typing import Sequence

import flint
import numpy as np

from .expr import is_exact
from .linalg import exact_rank, numerical_rank
from .local import to_fmpq
from .mechanism import Mechanism
from .screws import lie_closure
from .tolerances import DEFAULT_TOL
from .units import dimensionless

__all__ = ["PRIME", "max_rank", "screw_algebra_bound", "max_rank_exact", "max_rank_float", "jacobian_mod_p"]

PRIME = 2 ** 61 - 1


def _mod(v, p: int) -> int:
    r = to_fmpq(v)
    q = int(r.q) % p
    if q == 0:
        raise ZeroDivisionError("denominator divisible by p")
    return int(r.p) * pow(q, -1, p) % p


def _mul4(A: list, B: list, p: int) -> list:
    return [[sum(A[i][k] * B[k][j] for k in range(4)) % p for j in range(4)] for i in range(4)]


def _exp_mod(w: Sequence[int], v: Sequence[int], prismatic: bool, t: int, theta: int, p: int) -> list:
    """``exp(q hat(Y))`` over GF(p) at the point ``(c, s)`` of parameter ``t`` (revolute/helical) or ``q = t``.

    Rotation ``R = I + s W + (1 - c) W^2 / |w|^2`` with ``(c, s)`` on the conic
    ``c^2 + |w|^2 s^2 = 1`` (rational for any rational ``w``), translation
    ``(I - R)(w x v) / |w|^2 + (w . v) / |w|^2 theta w``; prismatic: ``(I, t v)``.
    """
    if prismatic:
        return [[1, 0, 0, t * v[0] % p], [0, 1, 0, t * v[1] % p], [0, 0, 1, t * v[2] % p], [0, 0, 0, 1]]
    ww = sum(a * a for a in w) % p
    iww = pow(ww, -1, p)
    den = pow((1 + ww * t * t) % p, -1, p)
    c = (1 - ww * t * t) * den % p          # cos(|w| q)
    s = 2 * t * den % p                      # sin(|w| q) / |w|: rational on the conic c^2 + |w|^2 s^2 = 1
    W = [[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]]
    W2 = [[sum(W[i][k] * W[k][j] for k in range(3)) % p for j in range(3)] for i in range(3)]
    R = [[((1 if i == j else 0) + s * W[i][j] + (1 - c) * iww * W2[i][j]) % p for j in range(3)]
         for i in range(3)]
    wxv = [(w[1] * v[2] - w[2] * v[1]) * iww % p, (w[2] * v[0] - w[0] * v[2]) * iww % p,
           (w[0] * v[1] - w[1] * v[0]) * iww % p]
    pitch = sum(a * b for a, b in zip(w, v)) * iww % p
    tr = [(wxv[i] - sum(R[i][k] * wxv[k] for k in range(3)) + pitch * theta * w[i]) % p for i in range(3)]
    return [R[0] + [tr[0]], R[1] + [tr[1]], R[2] + [tr[2]], [0, 0, 0, 1]]


def _ad_mod(g: list, y: Sequence[int], p: int) -> list:
    R = [row[:3] for row in g[:3]]
    pt = [g[i][3] for i in range(3)]
    Rw = [sum(R[i][k] * y[k] for k in range(3)) % p for i in range(3)]
    Rv = [sum(R[i][k] * y[3 + k] for k in range(3)) % p for i in range(3)]
    pxRw = [(pt[1] * Rw[2] - pt[2] * Rw[1]) % p, (pt[2] * Rw[0] - pt[0] * Rw[2]) % p,
            (pt[0] * Rw[1] - pt[1] * Rw[0]) % p]
    return Rw + [(a + b) % p for a, b in zip(pxRw, Rv)]


def jacobian_mod_p(mech: Mechanism, rng: random.Random, p: int = PRIME) -> flint.nmod_mat:
    """``J`` (seed eq. J) over GF(p) at a random point of the product of cylinders; shape ``(6 gamma, n)``."""
    Y = [[_mod(e, p) for e in j.screw] for j in mech.joints]
    prism = [all(v == 0 for v in y[:3]) for y in Y]
    params = []
    for _ in range(mech.n):
        while True:
            t = rng.randrange(1, p)
            if (1 + t * t) % p:
                break
        params.append((t, rng.randrange(1, p)))
    rows = [[0] * mech.n for _ in range(6 * mech.gamma)]
    for l, loop in enumerate(mech.loops):
        g = [[1 if i == j else 0 for j in range(4)] for i in range(4)]
        for j, sgn in zip(loop.joints, loop.signs):
            t, th = params[j]
            ys = [sgn * e % p for e in Y[j]]
            g = _mul4(g, _exp_mod(ys[:3], ys[3:], prism[j], t, th, p), p)
            col = _ad_mod(g, ys, p)
            for c in range(6):
                rows[6 * l + c][j] = (rows[6 * l + c][j] + col[c]) % p
    return flint.nmod_mat(rows, p) if rows else flint.nmod_mat(0, mech.n, [], p)


def max_rank_exact(mech: Mechanism, samples: int = 3, seed: int = 0, bound: int | None = None) -> int:
    """Exact ``d_max`` of a rational model (module docstring); stops early at ``bound``."""
    rng = random.Random(seed)
    best = 0
    for _ in range(samples):
        try:
            best = max(best, jacobian_mod_p(mech, rng).rank())
        except ZeroDivisionError:      # a denominator divisible by p (never for p = 2^61 - 1 in practice)
            rng = random.Random(rng.random())
            continue
        if bound is not None and best >= bound:
            break
    return best


def max_rank_float(mech: Mechanism, tol: float, samples: int = 4, seed: int = 0) -> int:
    """Numerical ``d_max`` of a floating model: singular values above ``tol * s_max`` at random configurations."""
    rng = np.random.default_rng(seed)
    best = 0
    for _ in range(samples):
        J = mech.jacobian(rng.uniform(-np.pi, np.pi, mech.n))
        if J.size:
            best = max(best, numerical_rank(J, tol))
    return best


def _screws_exact(m: Mechanism) -> bool:
    return (all(is_exact(e) for j in (*m.joints, *m.mimics) for e in j.screw)
            and all(is_exact(mi.multiplier) for mi in m.mimics))


def max_rank(mechanism: Mechanism, samples: int = 4, tol: float | None = None, seed: int = 0) -> int:
    """``d_max``: maximal rank of ``J(q)`` over ``V^n`` (the open chains; seed section 2).

    Rational models: exact (:func:`pinlocal.maxrank.max_rank_exact`, ``tol`` is not used);
    floating ones: numerical rank of the dimensionless ``J`` (:mod:`pinlocal.units`) at
    ``samples`` random configurations in ``[-pi, pi]^n``; the loops need not close there.
    """
    tol = DEFAULT_TOL if tol is None else tol
    m, _ = dimensionless(mechanism)
    if _screws_exact(m):
        return max_rank_exact(m, samples=samples, seed=seed, bound=screw_algebra_bound(m))
    return max_rank_float(m, tol, samples=samples, seed=seed)


def screw_algebra_bound(mechanism: Mechanism, q: Sequence[float] | None = None, tol: float | None = None) -> int:
    """Upper bound of ``d_max``: ``min(n, sum_l dim alg_l)`` with ``alg_l`` the involutive closure of loop ``l``'s screws.

    The closure of ``span(Y_i, [Y_i, Y_j], [Y_i, [Y_j, Y_k]], ...)`` (seed's remark in section 2);
    exact for rational models.  The algebra does not depend on ``q`` (it is ``Ad``-invariant), so
    rational models are always closed over their reference screws.
    """
    m = mechanism.substituted() if mechanism.parameters else mechanism
    exact = _screws_exact(m)
    tol = DEFAULT_TOL if tol is None else tol
    total = 0
    for l, loop in enumerate(m.loops):
        if exact:
            gens = [[to_fmpq(e) for e in z] for z in m.loop_reference_screws(l)]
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
