"""One equation whose lowest form is quadratic, ``d >= 3``: Morse lemma, splitting lemma (:mod:`.splitting`).

``g = Q + O(|u|^3)`` with ``Q`` a quadratic form of rank ``k``.

* ``k = d`` (:func:`morse`): definite -> ``{0}`` (2-determined, certified); indefinite -> a
  quadric cone: one non-smooth piece of dimension ``d - 1``.
* ``0 < k < d`` (:func:`splitting_lemma`): coordinates ``u = T (y; z)`` with ``Q = y^T A y`` (``A``
  non-singular ``k x k``; orthonormal eigenvectors for floats, a rational range / kernel basis for
  exact forms), the critical manifold ``y = phi(z)`` of ``dg/dy = 0`` (implicit function theorem, series
  in ``z``) and ``g ~ Q(y) + h(z)``, ``h(z) = g(phi(z), z)`` (right equivalence, the splitting lemma).

The real germ is then decided by these facts (``H`` the lowest form of ``h``, degree ``p >= 3``):

1. *one irreducible non-smooth hypersurface piece* (dimension ``d - 1``) when ``g`` is irreducible in
   ``R{u}`` and takes both signs near 0: a sign change makes ``V`` of dimension ``d - 1`` with ideal
   ``(g)`` (real Nullstellensatz for hypersurfaces), hence irreducible; smooth would mean ``g = unit *
   (regular function)``, impossible for ``g`` of order 2.  Irreducible: ``Q`` has no real linear
   factor (rank ``>= 3``, or definite of rank 2), or ``Q = y1 y2`` with ``p = 3`` (a factor pair
   ``(y1 + a)(y2 + b)`` gives ``h = a b = O(|z|^4)`` on ``y = 0``), or ``Q = c y^2`` with ``-h`` not a
   square (``H`` takes both signs).  Both signs: ``Q`` indefinite, or ``Q`` definite and ``H`` takes
   the opposite sign somewhere (found at a sample point: a certificate, exact for exact forms).
   These answers rest on ``Q`` and ``H`` only (finitely determined): method ``morse``.
2. ``h = 0`` through the order, ``Q`` definite: ``V = {y = phi(z)}`` smooth of dimension ``d - k``
   (rests on the truncation: sampled, confirmed on the true ``V`` by the analysis).  ``Q = y1 y2`` with
   ``h = 0``: two smooth sheets, decided by the Hensel splitting of :mod:`.splitting`.
3. ``Q`` definite and ``H`` definite of the sign of ``Q``: ``{0}`` (isolated).

Anything else is refused with what is undecided (``H`` semidefinite with real zeros, or ``Q = c y^2``
with ``-h`` of one sign and possibly a square: two tangent sheets or one piece; for exact forms a lowest
form that is not a real square, :func:`_real_square`, decides one piece).
"""
from __future__ import annotations

from fractions import Fraction
import flint
import numpy as np

from ..errors import UnsupportedError
from ..linalg import numerical_rank
from ..rings import compose_terms, export, linear_combination, poly_dict, series_ring, to_fmpq
from ..tolerances import Tolerances
from .exact_real import no_common_real_zero
from .germ_numeric import _form_evaluator, _form_gradient, sphere_minimum
from .germ_types import HalfBranch, SplitGerm
from .polyforms import derivative, homogeneous, symmetric

__all__ = ["morse", "splitting_lemma"]


def _rational_matrix(G: dict, d: int):
    import sympy as sp
    M = sp.zeros(d, d)
    for m, c in G.items():
        idx = [i for i in range(d) for _ in range(m[i])]
        v = sp.Rational(int(c.p), int(c.q))
        if idx[0] == idx[1]:
            M[idx[0], idx[0]] += v
        else:
            M[idx[0], idx[1]] += v / 2
            M[idx[1], idx[0]] += v / 2
    return M


def morse(e: dict, d: int, order: int, exact: bool, tols: Tolerances) -> SplitGerm | None:
    """One equation with a non-degenerate quadratic part (module docstring), else ``None``."""
    G = homogeneous(e, 2)
    S = symmetric(G, d)
    if exact and _rational_matrix(G, d).rank() < d:
        return None
    w = np.linalg.eigvalsh(S)
    big = max(float(np.max(np.abs(w))), 1e-300)
    if numerical_rank(S, tols.rank) < d or np.min(np.abs(w)) <= tols.rank * big:
        return None
    pos, neg = int(np.sum(w > 0)), int(np.sum(w < 0))
    if pos == 0 or neg == 0:
        return SplitGerm(local_dimension=0, half_branches=[], type="isolated", order=order, min_order=2,
                         cone_lines=[], cone_order=2, cone_dimension=0, d=d, sequence=[(1, d), (2, 0)],
                         components=({"dimension": 0, "smooth": True},), method="morse")
    return _hypersurface_piece(d, order, d - 1, [(1, d), (2, d - 1)])


def _hypersurface_piece(d: int, order: int, cone_dim: int, seq: list, notes: tuple = ()) -> SplitGerm:
    """One irreducible non-smooth piece of dimension ``d - 1`` (module docstring, fact 1)."""
    return SplitGerm(local_dimension=d - 1, half_branches=[], type="singular", order=order, min_order=2,
                     cone_lines=[], cone_order=seq[-1][0], cone_dimension=cone_dim, d=d, sequence=seq,
                     components=({"dimension": d - 1, "smooth": False},), method="morse", notes=notes)


def _coordinates(G: dict, d: int, exact: bool, tols: Tolerances):
    """``(T, Ainv2, k, sign)``: ``u = T (y; z)``, ``(2 A)^-1``, the rank ``k`` and the sign of ``Q`` on ``y``
    (``+1`` / ``-1`` definite, ``0`` indefinite); ``None`` when ``k`` is 0 or ``d``."""
    if exact:
        import sympy as sp
        M = _rational_matrix(G, d)
        ker = M.nullspace()
        rng_ = M.columnspace()
        k = len(rng_)
        if not 0 < k < d:
            return None
        C = sp.Matrix.hstack(*rng_)
        A = C.T * M * C
        sign = 1 if A.is_positive_definite else (-1 if (-A).is_positive_definite else 0)
        Tm = sp.Matrix.hstack(C, *ker)
        T = [[to_fmpq(Tm[i, j]) for j in range(d)] for i in range(d)]
        Ai = (2 * A).inv()
        return T, [[to_fmpq(Ai[i, j]) for j in range(k)] for i in range(k)], k, sign
    S = symmetric(G, d)
    w, W = np.linalg.eigh(S)
    big = max(float(np.max(np.abs(w))), 1e-300)
    rng_ = [i for i in range(d) if abs(w[i]) > tols.rank * big]
    ker = [i for i in range(d) if i not in rng_]
    k = len(rng_)
    if not 0 < k < d:
        return None
    wr = w[rng_]
    sign = 1 if np.all(wr > 0) else (-1 if np.all(wr < 0) else 0)
    T = np.hstack([W[:, rng_], W[:, ker]])
    Ainv2 = np.diag(1.0 / (2.0 * wr))
    return T, Ainv2.tolist(), k, sign


def _reduce(e: dict, d: int, order: int, exact: bool, tols: Tolerances, T, Ainv2, k: int):
    """``(h, phi)``: ``h(z) = g(phi(z), z)`` and the critical manifold ``y = phi(z)`` (dicts in ``z``)."""
    R = series_ring(d, order, exact)
    conv = to_fmpq if exact else float
    lin = [linear_combination([conv(T[i][j]) for j in range(d)], [R.var(j) for j in range(d)]) for i in range(d)]
    coeffs = {m: (c if exact else float(c)) for m, c in e.items()}
    G = poly_dict(export(compose_terms(coeffs, lin, R), R), d)
    if not exact:
        top = max(abs(v) for v in G.values())
        G = {m: c for m, c in G.items() if abs(c) > tols.zero * top}
    dz = d - k
    Rz = series_ring(dz, order, exact)
    zs = [Rz.var(l) for l in range(dz)]
    ys: list = [0] * k
    grads = [derivative(G, j) for j in range(k)]
    for _ in range(order):
        vals = [compose_terms(gj, ys + zs, Rz) for gj in grads]
        ys = [ys[i] - linear_combination(Ainv2[i], vals) for i in range(k)]
    h = poly_dict(export(compose_terms(G, ys + zs, Rz), Rz), dz)
    scale = max(abs(float(v)) for v in e.values())
    h = {m: c for m, c in h.items() if sum(m) >= 1 and (exact and c != 0 or not exact and abs(c) > tols.zero * scale)}
    phi = [poly_dict(export(y, Rz), dz) if not isinstance(y, (int, float, flint.fmpq)) else {} for y in ys]
    return h, phi


def _signs(H: dict, dz: int, exact: bool, tols: Tolerances, samples: int = 64) -> tuple[bool, bool]:
    """Does the form ``H`` take positive / negative values?  Sample points (axes, sums of two axes, seeded
    random ones); exact forms are evaluated exactly at rational points (a certificate), floating forms
    count a value beyond ``Tolerances.isolated`` times the cancellation-free bound."""
    rng = np.random.default_rng(99)
    pts = [np.eye(dz)[i] * s for i in range(dz) for s in (1, -1)]
    pts += [np.eye(dz)[i] + s * np.eye(dz)[j] for i in range(dz) for j in range(i) for s in (1, -1)]
    pts += list(rng.normal(size=(samples, dz)))
    pos = neg = False
    for a in pts:
        if exact:
            q = [Fraction(float(v)).limit_denominator(1000) for v in a]
            val = sum(Fraction(int(c.p), int(c.q)) * np.prod([x ** k for x, k in zip(q, m)]) for m, c in H.items())
            if val > 0:
                pos = True
            elif val < 0:
                neg = True
        else:
            mon = [float(np.prod(a ** np.array(m))) for m in H]
            vals = [float(c) * v for c, v in zip(H.values(), mon)]
            val, bound = sum(vals), sum(abs(v) for v in vals)
            if abs(val) > tols.isolated * bound:
                pos, neg = pos or val > 0, neg or val < 0
        if pos and neg:
            break
    return pos, neg


def _real_square(H: dict, dz: int) -> bool:
    """Is the exact form ``+-H`` the square of a real polynomial?  Over ``Q``: ``H = c prod f_i^m_i`` with
    ``f_i`` irreducible (hence squarefree over ``C``), a real square iff every ``m_i`` is even (either sign
    of ``c`` is allowed: the caller asks about ``-sign(Q) h``)."""
    import sympy as sp
    zs = sp.symbols(f"z1:{dz + 1}")
    expr = sum(sp.Rational(int(c.p), int(c.q)) * sp.Mul(*[x ** k for x, k in zip(zs, m)]) for m, c in H.items())
    _, facs = sp.factor_list(sp.expand(expr), *zs)
    return all(mult % 2 == 0 for _, mult in facs)


def _definite(H: dict, dz: int, p: int, exact: bool, tols: Tolerances) -> bool:
    """The form ``H`` (degree ``p``, of one sign at the samples) has no real zero but 0."""
    if dz == 1:
        return p % 2 == 0
    if exact:
        return no_common_real_zero([H], dz) is True
    act = [(_form_evaluator(H, dz), _form_gradient(H, dz))]
    return sphere_minimum(act, dz, tols=tols) > tols.isolated


def _smooth_graph(d: int, order: int, k: int, T, phi: list) -> SplitGerm:
    """``h = 0`` with ``Q`` definite: ``V = {y = phi(z)}``, smooth of dimension ``d - k`` (module docstring, 2)."""
    dz = d - k
    Tf = np.array([[float(v) for v in row] for row in T])
    phif = [{m: float(c) for m, c in p.items()} for p in phi]

    def sampler(s: float, rng) -> list:
        z = rng.normal(size=dz)
        z = s * z / np.linalg.norm(z)
        y = np.array([sum(c * np.prod(z ** np.array(m)) for m, c in p.items()) for p in phif])
        return [Tf @ np.concatenate([y, z])]
    halves = []
    if dz == 1:                    # the smooth curve u(tau) = T (phi(tau), tau), both half-branches
        co = np.zeros((d, order + 1))
        for j, pj in enumerate(phif):
            for m, c in pj.items():
                if m[0] <= order:
                    co[:, m[0]] += Tf[:, j] * c
        co[:, 1] += Tf[:, k]
        sgn = (-1.0) ** np.arange(order + 1)
        t = co[:, 1] / np.linalg.norm(co[:, 1])
        halves = [HalfBranch(t, True, 1, co), HalfBranch(-t, True, 1, co * sgn)]
    return SplitGerm(local_dimension=dz, half_branches=halves, type="regular", order=order, min_order=2,
                     cone_lines=[], cone_order=1, cone_dimension=dz, d=d, sequence=[(1, d), (2, dz)],
                     components=({"dimension": dz, "smooth": True},), method="sheets", sampler=sampler)


def splitting_lemma(e: dict, d: int, order: int, exact: bool, tols: Tolerances) -> SplitGerm | None:
    """One equation, quadratic part of rank ``0 < k < d`` (module docstring): a germ, ``None`` (not this
    case: left to the Hensel sheets) or UnsupportedError (this case, undecided)."""
    co = _coordinates(homogeneous(e, 2), d, exact, tols)
    if co is None:
        return None
    T, Ainv2, k, sign = co
    dz = d - k
    if sign == 0 and k >= 3:           # Q indefinite without a linear factor: irreducible, changes sign
        return _hypersurface_piece(d, order, d - 1, [(1, d), (2, d - 1)])
    h, phi = _reduce(e, d, order, exact, tols, T, Ainv2, k)
    p = min((sum(m) for m in h), default=None)
    if sign == 0:                      # Q = y1 y2 (up to scale)
        if p == 3:
            return _hypersurface_piece(d, order, d - 1, [(1, d), (2, d - 1)])
        return None
    if p is None:
        return _smooth_graph(d, order, k, T, phi)
    H = {m: c for m, c in h.items() if sum(m) == p}
    pos, neg = _signs(H, dz, exact, tols)
    opposite, same = (neg, pos) if sign > 0 else (pos, neg)
    what = (f"real germ in {d} kernel coordinates: the splitting lemma gives g ~ Q(y) + h(z) with Q definite "
            f"of rank {k} and h of order {p}")
    if opposite and (k >= 2 or same):
        return _hypersurface_piece(d, order, dz, [(1, d), (2, dz)], notes=(
            f"splitting lemma g ~ Q(y) + h(z) (Q definite of rank {k}, h of order {p} taking the opposite sign): "
            f"V is one non-smooth piece of dimension {d - 1}; the cone sequence K^i is given through i = 2 only",))
    if opposite and exact and not _real_square(H, dz):
        # Q = c y^2 and -h not a square (its lowest form is not): g is irreducible (fact 1)
        return _hypersurface_piece(d, order, dz, [(1, d), (2, dz)], notes=(
            f"splitting lemma g ~ Q(y) + h(z) (Q of rank 1, h of order {p} of one sign, not minus a square): V is "
            f"one non-smooth piece of dimension {d - 1}; the cone sequence K^i is given through i = 2 only",))
    if opposite:
        raise UnsupportedError(f"{what} whose lowest form takes one sign only: V may be two tangent smooth "
                               "sheets or one non-smooth piece; not decided")
    if same and _definite(H, dz, p, exact, tols):
        seq = [(i, dz if i < p else 0) for i in range(1, p + 1)]
        seq[0] = (1, d)
        return SplitGerm(local_dimension=0, half_branches=[], type="isolated", order=order, min_order=2,
                         cone_lines=[], cone_order=p, cone_dimension=0, d=d, sequence=seq,
                         components=({"dimension": 0, "smooth": True},), method="morse")
    raise UnsupportedError(f"{what} whose lowest form is semidefinite with real zeros (or vanishes at the "
                           "sample points): higher terms of h decide; not decided")
