"""Decoupled loops: a linkage whose loops fall into groups sharing no joints is a product.

If the fundamental cycles split into groups ``G_1, ..., G_m`` with pairwise disjoint joint sets
(joints in no loop are free), the loop constraints of ``G_a`` involve only its joints, so near
``q0``

* ``V = V_1 x ... x V_m x R^(free)``: local dimensions add, the local irreducible pieces are the
  products of the factors' pieces (smooth iff every factor is), ``J`` is block diagonal so
  ``rank`` and ``d_max`` add;
* ``rank J(q) = sum_a rank J_a(q_a)``, hence ``L_k = {q in V : sum_a rank_a <= k - 1}`` is the
  union over splits ``s_a`` (``r_a <= s_a <= d_max_a``, ``sum_a s_a <= k - 1``) of the products of
  ``{rank_a <= s_a}``; its local dimension is the maximum over the splits of the sums
  (:func:`strata_dimension`);
* the kinematic tangent cone is the product of the cones: ``dim K^i`` add.

Each group is analysed on its own (much smaller series: a flat parallelogram is a 2-variable germ,
eight of them are not a 16-variable one).
"""
from __future__ import annotations

from dataclasses import replace
from itertools import product
from typing import Sequence

from .mechanism import Loop, Mechanism

__all__ = ["loop_groups", "sub_mechanism", "strata_dimension", "product_components", "product_sequence"]


def loop_groups(mech: Mechanism) -> tuple[list[tuple[list[int], list[int]]], list[int]]:
    """Groups of loops connected by shared joints: ``([(joints, loops), ...], free joints)``, sorted."""
    parent = list(range(mech.gamma))

    def find(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i
    owner: dict[int, int] = {}
    for l, loop in enumerate(mech.loops):
        for j in loop.joints:
            if j in owner:
                parent[find(l)] = find(owner[j])
            else:
                owner[j] = l
    groups: dict[int, list[int]] = {}
    for l in range(mech.gamma):
        groups.setdefault(find(l), []).append(l)
    out = []
    for loops in groups.values():
        joints = sorted({j for l in loops for j in mech.loops[l].joints})
        out.append((joints, sorted(loops)))
    free = [j for j in range(mech.n) if j not in owner]
    return sorted(out), free


def sub_mechanism(mech: Mechanism, joints: Sequence[int], loops: Sequence[int]) -> Mechanism:
    """The linkage made of ``loops`` (and their ``joints``), joints renumbered in model order."""
    index = {j: k for k, j in enumerate(joints)}
    # mimic joints follow their leader into the piece (their loop entries are renumbered with it)
    mkeep = [k for k, mi in enumerate(mech.mimics) if mi.leader in index]
    mindex = {k: i for i, k in enumerate(mkeep)}
    new_loops = tuple(Loop(mech.loops[l].name, tuple(index[j] for j in mech.loops[l].joints),
                           mech.loops[l].signs, mech.loops[l].closure,
                           tuple(mindex[m] if m >= 0 else -1 for m in mech.loops[l].mimic)) for l in loops)
    q0 = None if mech.q0 is None else tuple(mech.q0[j] for j in joints)
    names = ", ".join(mech.loops[l].name for l in loops)
    return replace(mech, name=f"{mech.name} [loops {names}]", joints=tuple(mech.joints[j] for j in joints),
                   mimics=tuple(replace(mech.mimics[k], leader=index[mech.mimics[k].leader]) for k in mkeep),
                   limits=tuple(mech.limits[j] for j in joints) if mech.limits else (),
                   loops=new_loops, q0=q0, robot=None,
                   actuated=tuple(a for a in mech.actuated if a in {mech.joints[j].name for j in joints}))


def product_components(factors: Sequence[list[dict]], free: int) -> list[dict]:
    """Pieces of a product germ: one per choice of a piece in every factor (dimensions add)."""
    out = []
    for choice in product(*factors):
        out.append({"dimension": sum(c["dimension"] for c in choice) + free,
                    "smooth": all(c["smooth"] for c in choice)})
    return out


def product_sequence(sequences: Sequence[list], free: int) -> tuple[list, int]:
    """``dim K^i`` of the product (sums, each factor's sequence continued by its last value); stable order."""
    top = max([len(s) for s in sequences] + [1])

    def at(seq: list, i: int) -> int:
        if not seq:
            return 0
        vals = dict(seq)
        k = min(i, max(vals))
        v = vals.get(k)
        return 0 if v is None else int(v)
    seq = [(i, sum(at(s, i) for s in sequences) + free) for i in range(1, top + 1)]
    return seq, top


def strata_dimension(k: int, factors: Sequence[tuple[int, int, int, dict]], free: int) -> int | None:
    """Local dimension of ``L_k`` of the product (module docstring).

    ``factors``: per group ``(rank r_a, d_max_a, local_dof_a, {k': dim L^a_k'})``; ``None`` when a
    needed factor stratum is unknown, ``-1`` when ``L_k`` is empty near ``q0`` (cannot happen for
    ``k > r``).
    """
    ranges = [range(r, dm + 1) for r, dm, _, _ in factors]
    best = -1
    for split in product(*ranges):
        if sum(split) > k - 1:
            continue
        total = free
        for s, (r, dm, dof, strata) in zip(split, factors):
            if s >= dm:
                total += dof
            elif s + 1 in strata:
                total += strata[s + 1]
            else:
                return None
        best = max(best, total)
    return best
