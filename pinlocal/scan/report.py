"""Reports of :func:`pinlocal.scan`: the ``scan --json`` document and the text summary.

The JSON document has the fields ``model, drive, samples, completed, stopped, events, trace``;
each event carries the ``analyze --json`` document of its configuration.  Grids add ``grid``
(axes, the smallest singular values per cell and the located points of the singular curves),
design sweeps add ``designs`` (the type of the configuration per parameter value and the
located critical values).
"""
from __future__ import annotations

import numpy as np

from ..validate import one_line

__all__ = ["scan_json", "scan_text"]


def _f(v) -> float | None:
    v = float(v)
    return v if np.isfinite(v) else None


def _event_json(e) -> dict:
    return {"t": float(e.t), "drive": [float(v) for v in np.atleast_1d(e.drive)],
            "configuration": [float(v) for v in e.configuration], "kinds": list(e.kinds),
            "analysis": e.analysis}


def scan_json(r) -> dict:
    """The ``scan --json`` document of a :class:`pinlocal.scan.ScanResult`."""
    doc = {"model": r.model, "drive": list(r.drive.names), "samples": int(r.samples),
           "completed": bool(r.completed),
           "stopped": None if r.stopped is None else {"t": float(r.stopped["t"]), "reason": str(r.stopped["reason"])},
           "events": [_event_json(e) for e in r.events],
           "trace": {"t": [float(t) for t in r.trace.t], "sigma_min": [_f(s) for s in r.trace.sigma_min],
                     "sigma_min_passive": [_f(s) for s in r.trace.sigma_min_passive]}}
    if r.grid is not None:
        doc["grid"] = r.grid.json()
    if r.designs is not None:
        doc["designs"] = r.designs.json()
    return doc


def scan_text(r) -> str:
    """Readable summary: drive, reach, events with their kinds and type, stop reason."""
    out = [f"{r.model}: scan of {', '.join(r.drive.names)} over {r.samples} samples "
           f"(inputs {', '.join(r.inputs) or '-'}; outputs {', '.join(r.outputs) or '-'}; rank tolerance {r.tol:.1e})"]
    # a design sweep along a path: one path scan per value, summarised by its events' kinds
    along = r.designs is not None and not np.any(np.isfinite(r.trace.sigma_min))
    if r.designs is not None:
        out.extend(r.designs.text_lines())
    if along:
        out.extend(f"  {r.designs.parameter} = {v:.10g}: {t}" for v, t in zip(r.designs.values, r.designs.types))
    if r.grid is not None:
        out.extend(r.grid.text_lines())
    if not r.events and not along:
        out.append("no singular configuration found" + ("" if r.completed else " before the scan stopped"))
    for k, e in enumerate(r.events, 1):
        d = ", ".join(f"{nm}={v:+.9g}" for nm, v in zip(r.drive.names, np.atleast_1d(e.drive)))
        typ = (e.analysis or {}).get("type", "?")
        extra = ""
        if e.branches:
            extra = f"; forward half-branches {list(e.branches)}" + (f", continued on {e.chosen}" if e.chosen else "")
        out.append(f"  {k}: t = {e.t:.10f}  ({d})  {', '.join(e.kinds) or 'rank drop'}  [type {typ}{extra}]")
    if np.any(np.isfinite(r.trace.sigma_min)):      # (a design sweep along a path has no per-sample values)
        i = int(np.nanargmin(r.trace.sigma_min))
        out.append(f"smallest sigma_r/sigma_1 of J at the samples: {r.trace.sigma_min[i]:.3g} (t = {r.trace.t[i]:g})")
    if along:
        out.append("every design scanned along the path (events per value above)")
    elif r.completed:
        out.append("path completed")
    else:
        out.append(f"stopped at t = {r.stopped['t']:.10f}: {r.stopped['reason']}")
    out.extend(f"note: {n}" for n in r.notes)
    return "\n".join(one_line(line) for line in out)     # names from the model never break a line
