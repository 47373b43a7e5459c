"""Model readers: TOML screw models, URDF + closure YAML, MJCF, Pinocchio models (README: Model formats)."""
from __future__ import annotations

import os

from ..errors import ModelError
from ..mechanism import Mechanism
from .toml_model import load_toml

__all__ = ["load", "load_toml"]


def load(path: str | os.PathLike, **options) -> Mechanism:
    """Read a model file, choosing the reader by extension.

    ``.toml``: screw model (README: TOML screw model); ``.urdf``: URDF with a closure YAML
    sidecar (README: Robots, option ``closures=``); ``.xml``/``.mjcf``: MJCF (README: Robots).
    """
    path = os.fspath(path)
    ext = os.path.splitext(path)[1].lower()
    if ext == ".toml":
        if options:
            raise ModelError(f"{path}: options {sorted(options)} do not apply to TOML screw models")
        return load_toml(path)
    if ext == ".urdf":
        try:
            from .urdf import load_urdf
        except ImportError:  # pragma: no cover - reader not built yet
            raise ModelError(f"{path}: URDF models are not supported in this build") from None
        return load_urdf(path, **options)
    if ext in (".xml", ".mjcf"):
        try:
            from .mjcf import load_mjcf
        except ImportError:  # pragma: no cover
            raise ModelError(f"{path}: MJCF models are not supported in this build") from None
        return load_mjcf(path, **options)
    if not os.path.exists(path):
        raise ModelError(f"{path}: no such file")
    raise ModelError(f"{path}: unknown model format '{ext}' (expected .toml, .urdf, .xml)")
