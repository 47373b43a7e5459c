"""Rank decisions of the package: the one place where a matrix rank or a pivot set is decided.

Every module of pinlocal that needs the rank of a matrix, a set of independent rows or
columns, or a kernel basis calls this module (bottom layer: it imports only :mod:`pinlocal.tolerances`).

Conventions
-----------
* Floating matrices are ``numpy`` arrays of shape ``(m, n)``.  Their rank is the number of
  singular values ``s_i > tol * ref``; ``ref`` is the largest singular value ``s_0`` unless the
  caller passes another reference (e.g. the size of the entries of a larger matrix the block
  comes from); ``floor`` bounds ``ref`` from below.  A zero (or empty) matrix has rank 0.
* Exact matrices are python-flint ``fmpq_mat`` (rationals): their rank is exact and no
  tolerance is involved.
* Pivots: exact -- the pivot columns of the reduced row echelon form (first non-zero entry of
  each row of the rref); floats -- the first ``r`` columns chosen by QR with column pivoting
  (sorted).  Row pivots are the column pivots of the transpose.

Examples
--------
>>> import numpy as np
>>> numerical_rank(np.diag([1.0, 1e-3, 1e-12]), 1e-9)
2
>>> numerical_rank(np.zeros((2, 3)), 1e-9)
0
>>> import flint
>>> M = flint.fmpq_mat([[1, 2, 3], [2, 4, 6]])
>>> exact_rank(M), pivots(M, 1, exact=True)
(1, [0])
>>> pivots(np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 2.0]]), 2, exact=False)
[1, 2]
"""
from __future__ import annotations

from typing import Any

import flint
import numpy as np

from .tolerances import DEFAULT_TOLERANCES

__all__ = ["singular_values", "numerical_rank", "rank_and_singular_values", "pivots", "rref_pivots",
           "exact_rank", "exact_kernel", "kernel_basis", "to_fmpq_mat"]


def singular_values(A: Any) -> np.ndarray:
    """Singular values of a float matrix ``A`` (m, n), descending; empty for an empty matrix."""
    A = np.asarray(A, dtype=float)
    if A.size == 0:
        return np.zeros(0)
    return np.linalg.svd(np.atleast_2d(A), compute_uv=False)


def _count(s: np.ndarray, tol: float, reference: float | None, floor: float) -> int:
    """The rank idiom itself: singular values above ``tol * max(reference or s_0, floor)``."""
    if s.size == 0:
        return 0
    ref = float(s[0]) if reference is None else float(reference)
    ref = max(ref, floor)
    if ref <= 0:
        return 0
    return int(np.sum(s > tol * ref))


def numerical_rank(A: Any, tol: float, *, reference: float | None = None, floor: float = 0.0,
                   s: np.ndarray | None = None) -> int:
    """Numerical rank of a float matrix: the number of singular values ``> tol * max(ref, floor)``.

    Parameters
    ----------
    A : array_like of shape (m, n)
        Ignored when the singular values ``s`` are given.
    tol : float
        Relative tolerance (the package's :class:`pinlocal.tolerances.Tolerances` ``rank``).
    reference : float, optional
        The size the singular values are compared with (default: the largest one, ``s_0``).
    floor : float
        Lower bound of the reference (e.g. 1 for dimensionless screws).
    s : ndarray, optional
        Singular values of ``A`` already computed (descending).

    Returns
    -------
    int

    Examples
    --------
    >>> import numpy as np
    >>> numerical_rank(np.diag([2.0, 1e-10]), 1e-9)
    1
    >>> numerical_rank(np.diag([1e-3, 1e-11]), 1e-9, reference=1.0)
    1
    """
    return _count(singular_values(A) if s is None else np.asarray(s, dtype=float), tol, reference, floor)


def rank_and_singular_values(A: Any, tol: float) -> tuple[int, np.ndarray]:
    """``(numerical_rank(A, tol), singular values of A)`` with one SVD."""
    s = singular_values(A)
    return _count(s, tol, None, 0.0), s


def to_fmpq_mat(M: Any) -> flint.fmpq_mat:
    """An exact matrix (``fmpq_mat`` or nested lists of rationals) as ``fmpq_mat``."""
    if isinstance(M, flint.fmpq_mat):
        return M
    rows = [list(r) for r in M]
    if not rows or not rows[0]:
        return flint.fmpq_mat(len(rows), 0)
    return flint.fmpq_mat([[v if isinstance(v, flint.fmpq) else flint.fmpq(v) for v in r] for r in rows])


def rref_pivots(M: Any) -> list[int]:
    """Pivot columns of the reduced row echelon form of an exact matrix (first non-zero of each row).

    >>> import flint
    >>> rref_pivots(flint.fmpq_mat([[0, 1, 1], [0, 2, 3]]))
    [1, 2]
    """
    M = to_fmpq_mat(M)
    if M.nrows() == 0 or M.ncols() == 0:
        return []
    R, r = M.rref()
    piv = []
    for i in range(r):
        for j in range(M.ncols()):
            if R[i, j] != 0:
                piv.append(j)
                break
    return piv


def exact_rank(M: Any) -> int:
    """Exact rank of a rational matrix (``fmpq_mat`` or nested lists)."""
    M = to_fmpq_mat(M)
    if M.nrows() == 0 or M.ncols() == 0:
        return 0
    return int(M.rank())


def exact_kernel(M: Any) -> list[list]:
    """A basis of the right kernel of a rational matrix ``M`` (m, n): ``n - rank`` vectors of ``n`` fmpq.

    Free columns get the unit vectors, pivot entries are read from the rref.

    >>> import flint
    >>> [[int(v) for v in k] for k in exact_kernel(flint.fmpq_mat([[1, 1, 0]]))]
    [[-1, 1, 0], [0, 0, 1]]
    """
    M = to_fmpq_mat(M)
    n = M.ncols()
    if M.nrows() == 0:
        return [[flint.fmpq(int(i == j)) for i in range(n)] for j in range(n)]
    R, r = M.rref()
    piv = rref_pivots(M)
    out = []
    for f in (j for j in range(n) if j not in piv):
        v = [flint.fmpq(0)] * n
        v[f] = flint.fmpq(1)
        for i, p in enumerate(piv):
            v[p] = -R[i, f]
        out.append(v)
    return out


def pivots(A: Any, r: int, exact: bool) -> list[int]:
    """``r`` independent columns of ``A`` (sorted): rref pivots (exact) or QR with column pivoting (floats).

    Parameters
    ----------
    A : fmpq_mat | nested lists (exact) or array_like (m, n) (floats)
    r : int
        The rank already decided (exact: ignored beyond checking, the rref decides).
    exact : bool
    """
    if exact:
        return rref_pivots(A)
    if not r:
        return []
    import scipy.linalg as sla     # heavy: only floating models need it
    return sorted(sla.qr(np.asarray(A, dtype=float), pivoting=True, mode="r")[1][:r].tolist())


def kernel_basis(A: Any, rtol: float | None = None) -> np.ndarray:
    """Orthonormal basis of the numerical kernel of ``A`` (m, n); shape ``(n, d)``.

    Singular values ``<= rtol * sigma_max`` count as zero (default ``Tolerances().kernel``).

    >>> kernel_basis(np.array([[1.0, 0.0]]), 1e-8).round(12).tolist()
    [[0.0], [1.0]]
    """
    A = np.atleast_2d(np.asarray(A, dtype=float))
    n = A.shape[1]
    if A.shape[0] == 0:
        return np.eye(n)
    _, s, Vt = np.linalg.svd(A, full_matrices=True)
    rank = _count(s, DEFAULT_TOLERANCES.kernel if rtol is None else rtol, None, 0.0)
    return Vt[rank:].T.copy()
