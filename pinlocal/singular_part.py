"""Which joints take part in a rank drop of ``J(q0)``: the singular part of a configuration.

At a constraint singularity ``rank J(q0) = r < d_max`` some joint screws have
become dependent that are independent at a generic configuration of the open
chains (seed section 2).  For a set ``S`` of joints let ``rho_0(S)`` be the
rank of the columns ``S`` of ``J(q0)`` and ``rho_g(S)`` their generic rank
(largest rank at random configurations in ``[-pi, pi]^n``, as ``d_max``);
``delta(S) = rho_g(S) - rho_0(S) >= 0`` is the rank defect of ``S``.

A joint is *singular* when it belongs to a minimal set of joints with a
positive defect (a dependency that exists at ``q0`` only): e.g. three of the
four collinear joints of the folded 4-bar, hence all four.  For every joint
``j`` a set in which ``j`` is essential (removing it lowers the defect) is
searched among all joints and ``trials`` random subsets (fixed seed), then
shrunk greedily while ``j`` stays essential; the joints essential in the
result are singular.  This is ``O(trials n^2)`` rank evaluations; it can
miss a joint that is essential only in sets the random starts do not reach,
and never marks one that is essential in none.  At a configuration with ``rank J(q0) = d_max`` no joint is singular.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from .linalg import numerical_rank
from .mechanism import Mechanism
from .tolerances import DEFAULT_TOL

__all__ = ["SingularPart", "singular_part"]


@dataclass(frozen=True)
class SingularPart:
    """Joints taking part in the rank drop at ``q0``.

    Attributes
    ----------
    joints : tuple of int
        0-based indices of the singular joints (empty at ``rank = d_max``).
    defect : int
        ``d_max - rank J(q0)`` (generic rank of all columns minus their rank at ``q0``).
    tol : float
        Relative singular-value tolerance of the rank decisions.
    """

    joints: tuple[int, ...]
    defect: int
    tol: float


def singular_part(mechanism: Mechanism, q: Sequence[float] | None = None, *, samples: int = 4,
                  tol: float | None = None, seed: int = 0, trials: int = 24) -> SingularPart:
    """The singular joints at ``q`` (module docstring); floating ranks with relative tolerance ``tol``."""
    tol = DEFAULT_TOL if tol is None else float(tol)
    m = mechanism.substituted() if mechanism.parameters else mechanism
    J0 = np.asarray(m.jacobian(m.configuration(q)), dtype=float)
    rng = np.random.default_rng(seed)
    generic = [np.asarray(m.jacobian(rng.uniform(-np.pi, np.pi, m.n)), dtype=float) for _ in range(samples)]

    def defect(cols: list[int]) -> int:
        if not cols:
            return 0
        rg = max(numerical_rank(G[:, cols], tol) for G in generic)
        return rg - numerical_rank(J0[:, cols], tol)

    every = list(range(m.n))
    total = defect(every)
    found: set[int] = set()
    if total > 0:
        for j in every:
            if j not in found:
                found.update(_defective_set_with(j, every, defect, rng, trials))
    return SingularPart(tuple(sorted(found)), int(total), tol)


def _defective_set_with(j: int, every: list[int], defect, rng, trials: int) -> list[int]:
    """A minimal set of joints in which ``j`` is essential for the defect, or ``[]`` if none was found.

    Start sets: all joints, then random subsets holding ``j``; a start in which
    removing ``j`` lowers the defect is shrunk while ``j`` stays essential.
    """
    def essential(S: list[int], k: int) -> bool:
        return defect(S) > defect([x for x in S if x != k])

    for t in range(trials):
        S = every if t == 0 else [x for x in every if x == j or rng.random() < 0.5]
        if not essential(S, j):
            continue
        for k in rng.permutation([x for x in S if x != j]).tolist():
            T = [x for x in S if x != k]
            if essential(T, j):
                S = T
        return [k for k in S if essential(S, k)]
    return []
