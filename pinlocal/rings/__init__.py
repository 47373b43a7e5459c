"""Coefficient rings for the expansion engine and the local systems (one package, one protocol).

The engine (:mod:`pinlocal.expansion`) is written once over "a commutative ring whose elements
support ``+``, ``-``, ``*``" (:class:`~pinlocal.rings.protocol.Ring`).  A ring object supplies the
three things the recursion needs from outside: constants (screw entries), the joint variables
``x_j`` of a loop, and zero.  Rings provided:

``NumericRing`` (:mod:`.numeric`)
    Elements are float arrays of shape ``(B,)``: the differentials evaluated at ``B`` numeric
    directions ``x`` at once.
``ExactRing`` (:mod:`.exact`)
    Elements are python-flint ``fmpq_mpoly`` in the joint variables followed by the symbolic
    parameters: exact rational polynomial coefficients.
``FloatPolyRing`` (:mod:`.floating`)
    Elements are :class:`FPoly`, dense floating polynomials (one coefficient vector per degree)
    in the loop's own variables, embedded into all joint variables on output.
``QSeriesRing`` / ``FSeriesRing`` (:mod:`.series`)
    Truncated power series in the kernel coordinates ``u`` (exact / floating), on which the
    Lyapunov-Schmidt reduction runs the engine.
``PolyOps`` (:mod:`.ops`)
    The polynomial verbs of the local systems (truncation, constant part, zero tests) for
    ``fmpq_mpoly`` and ``FPoly`` elements.
"""
from __future__ import annotations

from .exact import ExactRing, fmpq_mpoly_to_sympy, sympy_to_fmpq_mpoly, to_fmpq
from .floating import FloatPolyRing, FPoly, monomials
from .numeric import NumericRing
from .protocol import PolynomialRing, Ring
from .series import (FS, QS, FSeriesRing, QSeriesRing, SeriesOps, compose_terms, export, float_coeff_matrix,
                     graded_monomials, is_zero, linear_combination, poly_dict, series_ring)

__all__ = ["Ring", "PolynomialRing", "NumericRing", "ExactRing", "FloatPolyRing", "FPoly", "monomials",
           "sympy_to_fmpq_mpoly", "fmpq_mpoly_to_sympy", "to_fmpq", "QSeriesRing", "QS", "FSeriesRing",
           "FS", "SeriesOps", "graded_monomials", "poly_dict", "export", "compose_terms", "is_zero",
           "linear_combination", "float_coeff_matrix", "series_ring"]
