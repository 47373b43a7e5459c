"""``pinlocal.scan``: one entry point for paths, grids and design sweeps (the ``scan`` command).

Paths: :func:`pinlocal.scan.path.scan_path`; grids and design sweeps: :mod:`pinlocal.scan.grid`.
"""
from __future__ import annotations

from typing import Any, Sequence

import numpy as np

from ..errors import ModelError
from ..mechanism import Mechanism
from .grid import scan_design, scan_grid
from .tracking import Drive
from .path import ScanResult, scan_path

__all__ = ["scan", "parse_sweep", "read_path_csv"]


def parse_sweep(text: str) -> tuple[str, float, float, int]:
    """``NAME=A:B:N`` -> ``(name, a, b, N)``; :class:`ModelError` naming the option otherwise."""
    if "=" not in text:
        raise ModelError(f"--sweep {text}: expected NAME=A:B:N")
    name, rng = text.split("=", 1)
    parts = rng.split(":")
    if len(parts) != 3:
        raise ModelError(f"--sweep {text}: expected NAME=A:B:N (start:stop:samples)")
    try:
        a, b = float(parts[0]), float(parts[1])
        N = int(parts[2])
    except ValueError:
        raise ModelError(f"--sweep {text}: A and B must be numbers and N an integer") from None
    if not (np.isfinite(a) and np.isfinite(b)):
        raise ModelError(f"--sweep {text}: A and B must be finite")
    if N < 2:
        raise ModelError(f"--sweep {text}: N must be at least 2")
    return name.strip(), a, b, N


def read_path_csv(path: str) -> tuple[list[str], np.ndarray]:
    """The ``--path`` CSV: a header row of joint names and one row of numbers per sample."""
    import csv
    try:
        with open(path, newline="") as fh:
            rows = [r for r in csv.reader(fh) if r and any(c.strip() for c in r)]
    except OSError as exc:
        raise ModelError(f"{path}: cannot read the path file ({exc.strerror})") from None
    except UnicodeDecodeError:
        raise ModelError(f"{path}: not a text CSV file") from None
    if len(rows) < 3:
        raise ModelError(f"{path}: expected a header row of joint names and at least 2 sample rows")
    names = [c.strip() for c in rows[0]]
    if any(not nm for nm in names):
        raise ModelError(f"{path}: line 1: empty joint name in the header")
    table = []
    for ln, r in enumerate(rows[1:], start=2):
        if len(r) != len(names):
            raise ModelError(f"{path}: line {ln}: {len(r)} values, the header names {len(names)} joints")
        try:
            vals = [float(c) for c in r]
        except ValueError:
            raise ModelError(f"{path}: line {ln}: values must be numbers") from None
        if not all(np.isfinite(vals)):
            raise ModelError(f"{path}: line {ln}: values must be finite")
        table.append(vals)
    return names, np.array(table)


def scan(mechanism: Mechanism, sweep: dict | None = None, path: Any = None, *, names: Sequence[str] | None = None,
         q: Sequence[float] | None = None, inputs: Sequence[str] | None = None, outputs: Sequence[str] = (),
         branch: Sequence[int] = (), tol: float = 1e-9, workers: int | None = None,
         scheduler: str | None = None, show_progress: bool = True) -> ScanResult:
    """Find the singular configurations along a path, over a grid or over design parameters.

    Parameters
    ----------
    mechanism : Mechanism
    sweep : dict, optional
        ``{name: (a, b, N)}``: one entry is a path (``N`` values from ``a`` to ``b``; ``t = 0..N-1``),
        two entries a grid (see :func:`pinlocal.scan.grid.scan_grid`).  A name may be a model
        parameter (``[parameters]``): a design sweep (:func:`pinlocal.scan.grid.scan_design`).
    path : ndarray (N, k) or dict, optional
        Absolute joint values per sample for the joints ``names`` (or ``{name: values}``).
    q : array_like (n,), optional
        Closed start configuration (default: the mechanism's ``q0``).
    inputs : sequence of str, optional
        Input joints (default: ``mechanism.actuated``, else the driven joints).
    outputs : sequence of str
        Output bodies (type I monitor).
    branch : sequence of int
        Choices at undecided bifurcations (1 = straight on), in order of occurrence.
    tol : float
        Relative rank tolerance of the floating decisions (reported).
    workers, scheduler
        Run grids and design sweeps on Dask: a local cluster with ``workers`` processes, or the
        scheduler at ``scheduler``.

    Returns
    -------
    ScanResult

    Examples
    --------
    >>> import numpy as np, pinlocal
    >>> m = pinlocal.load(pinlocal.model_path("slider_crank"))
    >>> r = pinlocal.scan(m, sweep={"A": (-np.pi / 2, np.pi, 13)}, outputs=["slider"], show_progress=False)
    >>> [(round(float(e.drive[0]), 6), e.kinds) for e in r.events]     # the dead centres
    [(-0.785398, ('type_I',)), (2.356194, ('type_I',))]
    """
    mech = mechanism.substituted() if mechanism.parameters and not _sweeps_parameters(mechanism, sweep) else mechanism
    if (sweep is None) == (path is None):
        raise ModelError(f"{mechanism.source or mechanism.name}: scan needs exactly one of sweep= and path=")
    if inputs is None:
        inputs = tuple(mech.actuated)
    if sweep is not None:
        items = list(sweep.items())
        if len(items) == 0 or len(items) > 2:
            raise ModelError("scan: give one sweep (a path) or two (a grid)")
        params = [nm for nm, _ in items if nm in mechanism.parameters]
        if params or len(items) == 2:
            if params:
                return scan_design(mechanism, items, q=q, inputs=inputs, outputs=outputs, tol=tol, workers=workers,
                                   scheduler=scheduler, show_progress=show_progress)
            return scan_grid(mech, items, q=q, inputs=inputs, outputs=outputs, tol=tol, workers=workers,
                             scheduler=scheduler, show_progress=show_progress)
        (nm, (a, b, N)), = items
        drive = Drive.from_table(mech, [nm], np.linspace(float(a), float(b), int(N))[:, None], where="--sweep")
    else:
        if isinstance(path, dict):
            names = list(path.keys())
            table = np.column_stack([np.asarray(v, dtype=float) for v in path.values()])
        else:
            table = np.asarray(path, dtype=float)
            if table.ndim == 1:
                table = table[:, None]
            if names is None:
                raise ModelError("scan: path= as an array needs names= (the joints of its columns)")
        drive = Drive.from_table(mech, list(names), table, where="path")
    q_start = mech.configuration(q)
    return scan_path(mech, drive, q_start, inputs=inputs, outputs=outputs, branch=branch, tol=tol,
                     show_progress=show_progress)


def _sweeps_parameters(mechanism: Mechanism, sweep: dict | None) -> bool:
    return bool(sweep) and any(nm in mechanism.parameters for nm in sweep)
