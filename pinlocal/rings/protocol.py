"""The ring protocol: what the engine and the local algorithms need of a coefficient ring.

The engine (:func:`pinlocal.expansion.expand_loop`) is written once over "a commutative ring whose
elements support ``+``, ``-``, ``*``" plus the three verbs below; the local algorithms
(reduction, minors, strata) also use the optional verbs of :class:`PolynomialRing`.
"""
from __future__ import annotations

from typing import Any, Protocol, Sequence, runtime_checkable

__all__ = ["Ring", "PolynomialRing"]


@runtime_checkable
class Ring(Protocol):
    """Coefficient ring of the engine.

    Attributes
    ----------
    exact : bool
        Elements have exact rational coefficients (decisions are exact).
    """

    exact: bool

    def constant(self, value: Any, joints: Sequence[int] = ()) -> Any:
        """A screw entry (number or sympy expression of the parameters) as a ring element."""

    def zero(self, joints: Sequence[int] = ()) -> Any:
        """The zero element (of the polynomials in ``joints``)."""

    def variables(self, joints: Sequence[int]) -> list:
        """The joint variables ``x_j`` of ``joints`` (numbers, polynomials or series)."""


@runtime_checkable
class PolynomialRing(Protocol):
    """Polynomials (or truncated series) with the verbs of the local systems.

    ``zero()``, ``is_zero(p, atol)``, ``scale(p, c)``, ``mul(a, b)`` (truncated where the ring
    truncates), ``truncate(p, K)``, ``without_constant(p)``, ``degree_part(p, k)``,
    ``constant_value(p)``, ``max_abs(p)``, ``evaluate(p, x)``.
    """

    exact: bool

    def zero(self) -> Any: ...

    def is_zero(self, p: Any, atol: float = 0.0) -> bool: ...

    def scale(self, p: Any, c: Any) -> Any: ...

    def mul(self, a: Any, b: Any) -> Any: ...

    def truncate(self, p: Any, d: int) -> Any: ...

    def without_constant(self, p: Any) -> Any: ...
