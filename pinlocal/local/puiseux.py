"""Real germs in two kernel coordinates: the real Newton-Puiseux algorithm (:mod:`pinlocal.local` step 3).

Each equation (lowest order first) in turn is the one whose real Puiseux half-branches are
followed (Walker, IV.3), with precision tracking: every Newton-polygon edge used is certified by
the known terms of degree ``<= order``; rational tangent data are handled exactly, the rest in
floating point (``Tolerances.puiseux_zero``, ``root_cluster``, ``real_part``); each half-branch is
checked against all other equations (``Tolerances.membership``).
"""
from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from math import comb
from typing import Any

import flint
import numpy as np

from ..errors import UnsupportedError
from ..rings import to_fmpq
from ..tolerances import Tolerances
from .germ_types import ConeLine, Germ, HalfBranch, _contact, _series_mul


class _Undetermined(Exception):
    pass


def _eval_form(form: dict, v: tuple) -> Any:
    acc: Any = 0
    for (i, j), c in form.items():
        acc = acc + c * (v[0] ** i) * (v[1] ** j)
    return acc


def _linear_subst(F: dict, M: tuple) -> dict:
    """``F(M (s, y))`` for the 2x2 matrix ``M = ((a, b), (c, e))``: ``u1 = a s + b y``, ``u2 = c s + e y``."""
    (a, b), (c, e) = M
    out: dict = {}

    def binom_terms(p, q, k):
        # (p s + q y)^k as {(i, j): coeff}
        return {(k - t, t): comb(k, t) * p ** (k - t) * q ** t for t in range(k + 1)}

    for (i, j), coef in F.items():
        A = binom_terms(a, b, i)
        B = binom_terms(c, e, j)
        for (i1, j1), c1 in A.items():
            if c1 == 0:
                continue
            for (i2, j2), c2 in B.items():
                if c2 == 0:
                    continue
                key = (i1 + i2, j1 + j2)
                out[key] = out.get(key, 0) + coef * c1 * c2
    return {k: v for k, v in out.items() if v != 0}


def _zero_filter(F: dict, exact: bool, tols: Tolerances) -> dict:
    """Drop zero coefficients of ``F`` (floats: ``<= tols.puiseux_zero`` times the largest)."""
    if exact:
        return {k: v for k, v in F.items() if v != 0}
    if not F:
        return F
    s = max(abs(v) for v in F.values())
    return {k: v for k, v in F.items() if abs(v) > tols.puiseux_zero * s}


def _edge_roots(coeffs: list, exact: bool, tols: Tolerances) -> list[tuple[Any, int, bool]]:
    """Non-zero real roots of ``sum coeffs[k] c^k`` with multiplicities: ``[(root, mult, root_is_exact)]``."""
    out = []
    if exact and all(isinstance(c, (flint.fmpq, int)) for c in coeffs):
        P = flint.fmpq_poly([to_fmpq(c) for c in coeffs])
        _, facs = P.factor()
        for f, mlt in facs:
            deg = f.degree()
            if deg == 1:
                root = -f[0] / f[1]
                if root != 0:
                    out.append((root, int(mlt), True))
            elif deg > 1:
                cs = [float(f[k]) for k in range(deg, -1, -1)]
                for z in np.roots(cs):
                    if abs(z.imag) <= tols.real_part_algebraic * max(1.0, abs(z)) and abs(z) > 0:
                        out.append((float(z.real), int(mlt), False))
        return out
    cs = [float(c) for c in coeffs][::-1]
    while cs and cs[0] == 0:
        cs.pop(0)
    if len(cs) <= 1:
        return []
    zs = list(np.roots(cs))
    clusters: list[list] = []
    for z in zs:
        for cl in clusters:
            if abs(z - cl[0]) <= tols.root_cluster * max(1.0, abs(cl[0])):
                cl.append(z)
                break
        else:
            clusters.append([z])
    for cl in clusters:
        z = np.mean(cl)
        if abs(z.imag) <= tols.real_part * max(1.0, abs(z)) and abs(z) > 1e-12:
            out.append((float(z.real), len(cl), False))
    return out


@dataclass
class _Node:
    chain: list            # [(q, p, c, c_exact)]
    kind: str              # "prefix" | "terminal"
    F: dict | None = None
    N: int = 0
    tail_zero: bool = False


def _puiseux(F: dict, N: int, chain: list, exact: bool, out: list, prefixes: list, tols: Tolerances) -> None:
    """Real Newton-Puiseux from the current level (``F`` known for t-exponent ``< N``; level 1: degree ``< N``)."""
    F = _zero_filter(F, exact, tols)
    if all(q == 1 for q, *_ in chain):
        prefixes.append(list(chain))
    if not F:
        raise _Undetermined("an equation vanishes identically along a Puiseux branch to the available order")
    j0 = min(j for (i, j) in F if i == 0) if any(i == 0 for (i, j) in F) else None
    if j0 is None:
        raise _Undetermined("Newton polygon not determined")
    cur = (0, j0)
    while cur[1] > 0:
        ic, jc = cur
        cands = [(i, j) for (i, j) in F if j < jc]
        if not cands:
            if jc == 1:
                out.append(_Node(list(chain), "terminal", F, N - ic, tail_zero=True))
                return
            raise _Undetermined(f"a root of multiplicity {jc} is not separated at the available order")
        gam = min(Fraction(i - ic, jc - j) for (i, j) in cands)
        w = ic + gam * jc
        if not (w < N):
            if jc == 1:
                out.append(_Node(list(chain), "terminal", F, N - ic, tail_zero=True))
                return
            raise _Undetermined(f"Newton polygon edge not determined at the available order (multiplicity {jc})")
        edge = sorted([(i, j) for (i, j) in F if i + gam * j == w] + [cur], key=lambda t: t[1])
        edge = sorted(set(edge), key=lambda t: t[1])
        jend = edge[0][1]
        coeffs = [0] * (jc - jend + 1)
        for (i, j) in edge:
            coeffs[j - jend] = F[(i, j)]
        p, q = gam.numerator, gam.denominator
        for c, mult, c_exact in _edge_roots(coeffs, exact, tols):
            ex = exact and c_exact
            F1: dict = {}
            N1 = q * N - int(q * w)
            base = int(q * w)
            for (i, j), a in F.items():
                e = q * i + p * j - base
                if e >= N1:
                    continue
                av = a if ex else float(a)
                cv = c if ex else float(c)
                for k in range(j + 1):
                    val = av * comb(j, k) * cv ** (j - k)
                    F1[(e, k)] = F1.get((e, k), 0) + val
            F1 = {k: v for k, v in F1.items() if k[0] < N1}
            if not ex:
                F1 = {k: float(v) for k, v in F1.items()}
            F1.pop((0, 0), None)      # P(c) = 0
            newchain = chain + [(q, p, c, ex)]
            if mult == 1:
                out.append(_Node(newchain, "terminal", _zero_filter(F1, ex, tols), N1))
                if q == 1:
                    prefixes.append(list(newchain))
            else:
                _puiseux(F1, N1, newchain, ex, out, prefixes, tols)
        cur = edge[0]


def _simple_root_series(F: dict, N: int, tail_zero: bool) -> np.ndarray:
    """Float series ``y(tau)``, ``y(0) = 0``, of the simple root of ``F`` (length ``max(N, 1)``)."""
    L = max(int(N), 1)
    y = np.zeros(L)
    if tail_zero or not F:
        return y
    a = float(F.get((0, 1), 0.0))
    if a == 0:
        return y
    items = [(i, j, float(v)) for (i, j), v in F.items()]
    for _ in range(L + 1):
        val = np.zeros(L)
        pw = [np.eye(1, L, 0).ravel()]
        maxj = max(j for _, j, _ in items)
        for _k in range(maxj):
            pw.append(_series_mul(pw[-1], y, L))
        for i, j, v in items:
            if i < L:
                val[i:] += v * pw[j][:L - i]
        y = y - val / a
    return y


def _branch_series(node: _Node, sigma: int, M: np.ndarray) -> tuple[np.ndarray, int, int]:
    """``u(tau)`` of a terminal chain: coefficient array ``(2, L)``, ramification ``Q``, valid length ``L``."""
    chain = node.chain
    y_last = _simple_root_series(node.F or {}, node.N, node.tail_zero)
    Lmax = node.N
    qs = [q for q, *_ in chain]
    Q = int(np.prod(qs)) if qs else 1
    E = [int(np.prod(qs[l + 1:])) if l + 1 < len(qs) else 1 for l in range(len(qs))]
    Y = y_last
    prec = Lmax
    for l in range(len(chain) - 1, -1, -1):
        q, p, c, _ = chain[l]
        sh = E[l] * p
        L2 = prec + sh
        Z = np.zeros(L2)
        Z[sh] += float(c)
        Z[sh:sh + len(Y)] += Y[:L2 - sh]
        Y, prec = Z, L2
    L = max(prec, Q + 1)
    s = np.zeros(L)
    s[Q] = sigma
    y = np.zeros(L)
    y[:min(L, len(Y))] = Y[:L]
    u = M @ np.vstack([s, y])
    return u, Q, prec


def _exact_contact(eqs: list[dict], M: tuple, chain: list, K: int) -> int | None:
    """Exact contact of the polynomial arc ``y = sum c_l s^(P_l)`` (rational prefix) with all equations."""
    ctx = flint.fmpq_mpoly_ctx.get(("s",), "deglex")
    s = ctx.gens()[0]
    y = ctx.constant(0)
    P = 0
    for q, p, c, _ in chain:
        P += p
        y = y + to_fmpq(c) * s ** P
    (a, b), (c2, e2) = M
    u1 = s * a + y * b
    u2 = s * c2 + y * e2
    best = None
    for eq in eqs:
        acc = ctx.constant(0)
        for (i, j), cf in eq.items():
            acc = acc + (u1 ** i) * (u2 ** j) * cf
        ords = [m[0] for m, v in acc.terms() if m[0] <= K]
        if ords:
            o = min(ords)
            best = o if best is None else min(best, o)
    return best


def _germ2(eqs: list[dict], order: int, exact: bool, tols: Tolerances, m_min: int) -> Germ:
    """Two unknowns: try each equation (lowest order first) as the one whose real Puiseux branches are followed."""
    cands = sorted(range(len(eqs)), key=lambda k: (min(sum(m) for m in eqs[k]), len(eqs[k])))
    reasons = []
    for k in cands:
        try:
            return _germ2_with(eqs, k, order, exact, tols, m_min)
        except _Undetermined as exc:
            reasons.append(str(exc))
    if len(eqs) > 1:
        # a generic combination of all equations may be reduced where each one is not
        for lam in ([1, 2, 3, 5, 7, 11, 13, 17], [1, -3, 4, -7, 9, -2, 5, 8]):
            combo: dict = {}
            for e, c in zip(eqs, lam * (len(eqs) // len(lam) + 1)):
                for mm, v in e.items():
                    combo[mm] = combo.get(mm, 0) + v * c
            combo = {mm: v for mm, v in combo.items() if v != 0}
            if not combo:
                continue
            try:
                return _germ2_with(eqs + [combo], len(eqs), order, exact, tols, m_min)
            except _Undetermined as exc:
                reasons.append(str(exc))
    raise UnsupportedError("germ not determined at order %d: %s" % (order, reasons[0] if reasons else "?"))


def _germ2_with(eqs: list[dict], k: int, order: int, exact: bool, tols: Tolerances, m_min: int) -> Germ:
    """Two unknowns, following the real Puiseux half-branches of equation ``k`` (Walker, IV.3).

    eqs: ``{(i, j): coeff}``; the half-branches of ``eqs[k]`` are checked against all others
    (``tols.membership``); returns the :class:`Germ` with its tangent-cone lines.  Raises
    ``_Undetermined`` when this equation does not decide at ``order``.
    """
    G = eqs[k]
    m = min(sum(mm) for mm in G)
    low = {mm: c for mm, c in G.items() if sum(mm) == m}
    best, bv = None, -1.0
    for v in [(0, 1), (1, 0), (1, 1), (1, -1), (1, 2), (2, 1), (1, -2), (2, -1), (1, 3), (3, 1), (2, 3), (3, -2)]:
        val = _eval_form(low, v)
        if val == 0:
            continue
        score = abs(float(val)) / (float(v[0] ** 2 + v[1] ** 2) ** (m / 2))
        if score > bv:
            best, bv = v, score
    if best is None:
        raise _Undetermined("no non-tangent direction found")
    v1, v2 = best
    Mq = ((v2, v1), (-v1, v2))            # u = Mq (s, y): y axis along (v1, v2), s axis along (v2, -v1)
    if exact:
        Mq = tuple(tuple(flint.fmpq(z) for z in row) for row in Mq)
    Mf = np.array([[float(z) for z in row] for row in Mq])
    F = _zero_filter(_linear_subst(G, Mq), exact, tols)
    halves: list[HalfBranch] = []
    lines: dict = {}
    others = [e for i, e in enumerate(eqs) if i != k]
    all_eqs = eqs
    prefixes_plus: list = []
    for sigma in (1, -1):
        Fs = {(i, j): c * (sigma ** i) for (i, j), c in F.items()}
        out: list[_Node] = []
        prefixes: list = []
        _puiseux(Fs, order + 1, [], exact, out, prefixes, tols)
        if sigma == 1:
            prefixes_plus = prefixes
        for node in out:
            u, Q, L = _branch_series(node, sigma, Mf)
            Lchk = min(L, Q * (order + 1))
            if others and _contact(others, u, Lchk, tols) is not None:
                continue
            lead = None
            for kk in range(u.shape[1]):
                if np.linalg.norm(u[:, kk]) > 1e-14 * max(1.0, np.max(np.abs(u))):
                    lead = u[:, kk]
                    break
            t = lead / np.linalg.norm(lead)
            halves.append(HalfBranch(t, Q == 1, Q, u[:, :max(L, 2)]))
    # ---- tangent-cone lines from the integer-exponent real prefixes (sigma = +1 tree)
    s_axis_tangent = (m, 0) not in F           # the s axis is a root line of the lowest form
    for chain in prefixes_plus:
        if not chain and not s_axis_tangent:
            continue
        if chain and chain[0][1] == chain[0][0]:      # first slope 1: tangent y = c s
            key_dir = (1, chain[0][2])
        else:
            key_dir = (1, 0)
        if chain and all(ex for *_, ex in chain) and exact:
            ct = _exact_contact(all_eqs, Mq, chain, order)
        else:
            y = np.zeros(order + 2)
            P = 0
            for q, p, c, _ in chain:
                P += p
                if P < len(y):
                    y[P] += float(c)
            s = np.zeros(order + 2)
            s[1] = 1.0
            ct = _contact(all_eqs, Mf @ np.vstack([s, y]), order + 1, tols)
        kd = (key_dir[0], (key_dir[1] if exact and isinstance(key_dir[1], flint.fmpq) else round(float(key_dir[1]), 9)))
        prev = lines.get(kd, ("unset",))
        if prev == ("unset",):
            lines[kd] = ct
        else:
            lines[kd] = None if (prev is None or ct is None) else max(prev, ct)
    # a line (1, 0) tangent to roots of slope > 1 is reached by the empty prefix, already included
    # smooth branches found: their lines have infinite contact
    cone_lines = []
    for (a0, c), ct in lines.items():
        direction = Mf @ np.array([1.0, float(c)])
        direction = direction / np.linalg.norm(direction)
        exd = None
        if exact and isinstance(c, flint.fmpq) or (exact and c == 0):
            cq = to_fmpq(c) if not isinstance(c, flint.fmpq) else c
            exd = (Mq[0][0] + Mq[0][1] * cq, Mq[1][0] + Mq[1][1] * cq)
        cone_lines.append(ConeLine(direction, exd, ct))
    # a verified smooth half-branch is itself an arc of infinite contact (to the available order)
    for h in halves:
        if not h.smooth:
            continue
        for i, ln in enumerate(cone_lines):
            if abs(abs(float(h.tangent @ ln.direction)) - 1) < tols.membership:
                cone_lines[i] = ConeLine(ln.direction, ln.exact_direction, None)
                break
        else:
            cone_lines.append(ConeLine(h.tangent.copy(), None, None))
    finite = [ln.contact for ln in cone_lines if ln.contact is not None]
    cone_order = max([m_min] + finite)
    cone_dim = 1 if any(ln.contact is None for ln in cone_lines) else 0
    # ---- classification
    nh = len(halves)
    if nh == 0:
        typ, dim = "isolated", 0
    else:
        dim = 1
        if nh % 2:
            raise _Undetermined("odd number of real half-branches")
        nb = nh // 2
        if all(h.smooth for h in halves):
            typ = "regular" if nb == 1 else "bifurcation"
        elif nb == 1:
            typ = "cusp"
        else:
            typ = "singular"
    if dim == 0:
        halves = []
    return Germ(local_dimension=dim, half_branches=halves, type=typ, order=order, min_order=m_min,
                cone_lines=cone_lines, cone_order=cone_order, cone_dimension=cone_dim, d=2)
