"""Numeric ring: the differentials evaluated at ``B`` directions ``x`` at once (float arrays ``(B,)``)."""
from __future__ import annotations

from typing import Any, Sequence

import numpy as np

__all__ = ["NumericRing"]


class NumericRing:
    """Differentials evaluated at directions ``X`` of shape ``(B, n)``."""

    exact = False

    def __init__(self, X: np.ndarray):
        X = np.asarray(X, dtype=float)
        if X.ndim == 1:
            X = X[None, :]
        self.X = X

    def constant(self, value: Any, joints: Sequence[int] = ()) -> float:
        return float(value)

    def zero(self, joints: Sequence[int] = ()) -> float:
        return 0.0

    def variables(self, joints: Sequence[int]) -> list:
        return [self.X[:, j] for j in joints]

    def to_array(self, c: Any) -> np.ndarray:
        """Broadcast a coefficient (scalar or ``(B,)``) to shape ``(B,)``."""
        return np.broadcast_to(np.asarray(c, dtype=float), (self.X.shape[0],)).copy()

    def scale(self, c: Any, factor: Any) -> Any:
        return c * float(factor)
