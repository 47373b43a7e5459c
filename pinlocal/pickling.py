"""Pickle support for the python-flint objects held in results (process pools, Dask).

Exact results keep python-flint polynomials (``fmpq_mpoly`` in a cached
context) and matrices (``fmpq_mat``), which python-flint 0.9 does not
pickle.  Registering reducers with :mod:`copyreg` (the standard extension
hook, idempotent) makes every analysis, reduction and mechanism picklable;
contexts are rebuilt through ``fmpq_mpoly_ctx.get``, which returns the
cached context, so polynomials unpickled in one process still combine.
"""
from __future__ import annotations

import copyreg

import flint

__all__ = ["register"]


def _ctx(names, ordering):
    return flint.fmpq_mpoly_ctx.get(tuple(names), ordering)


def _poly(ctx, terms):
    return ctx.from_dict(terms) if terms else ctx.constant(0)


def _mat(rows, cols, entries):
    return flint.fmpq_mat(rows, cols, entries)


def _reduce_ctx(ctx):
    return _ctx, (tuple(ctx.names()), ctx.ordering().name)


def _reduce_poly(p):
    return _poly, (p.context(), p.to_dict())


def _reduce_mat(M):
    return _mat, (M.nrows(), M.ncols(), [M[i, j] for i in range(M.nrows()) for j in range(M.ncols())])


def register() -> None:
    """Install the reducers (done once on ``import pinlocal``)."""
    copyreg.pickle(flint.fmpq_mpoly_ctx, _reduce_ctx)
    copyreg.pickle(flint.fmpq_mpoly, _reduce_poly)
    copyreg.pickle(flint.fmpq_mat, _reduce_mat)


register()
