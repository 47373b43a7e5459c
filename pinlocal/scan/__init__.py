"""Finding singularities: ``pinlocal scan`` along paths, over grids and design parameters.

Modules: :mod:`~pinlocal.scan.tracking` (continuation along a prescribed motion: series predictor
from the seed's expansion, corrector on the true loops, step control), :mod:`~pinlocal.scan.events`
(monitors, test functions, event location), :mod:`~pinlocal.scan.path` (the path scan and its
result objects), :mod:`~pinlocal.scan.grid` (grids, design sweeps, Dask), :mod:`~pinlocal.scan.api`
(the entry point :func:`scan`), :mod:`~pinlocal.scan.report` (JSON and text),
:mod:`~pinlocal.scan.command` (the CLI command).  ``pinlocal.scan(...)`` calls :func:`scan`.
"""
from __future__ import annotations

import sys
import types

from .api import parse_sweep, read_path_csv, scan
from .path import ScanEvent, ScanResult, ScanTrace, scan_path
from .tracking import Drive

__all__ = ["scan", "scan_path", "ScanResult", "ScanEvent", "ScanTrace", "Drive", "parse_sweep", "read_path_csv"]


class _CallableModule(types.ModuleType):
    """``pinlocal.scan`` is this package and, called, the function :func:`scan` (one name, one topic)."""

    def __call__(self, *args, **kwargs):
        return scan(*args, **kwargs)


sys.modules[__name__].__class__ = _CallableModule
