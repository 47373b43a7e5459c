"""Critical designs along a path: parameter values where the event structure of a path scan changes.

A design sweep with a joint sweep (:func:`pinlocal.scan.grid.scan_design`) scans the path at every
parameter value (:func:`design_path_scan`) and compares the kinds of the events in order
(:func:`signature`).  Between two neighbouring values of different structure the change is located
to ``1e-9`` (:func:`locate_change`):

* **A turning point that appears or disappears** (one side stops at a fold of the drive, the other
  does not).  Approaching the critical design the fold runs into a constraint singularity (a
  bifurcation: the four joints of a Grashof change-point four-bar collinear): near the crossing of
  two branches ``V`` looks like ``x y = eps(p)``, the fold lies at distance ``sqrt(eps)`` from it,
  so ``g(p) = (sigma_r / sigma_1)^2`` of the dimensionless ``J`` at the fold vanishes linearly in
  ``p``.  The fold is continued in ``p`` by Newton on its extended system
  (:func:`pinlocal.scan.events.newton_extended`, ``"drive"`` monitor) and ``g = 0`` is solved by a
  safeguarded secant inside the bracket (trial designs just inside the secant estimate, where the
  fold exists).  The value is confirmed by a path scan on each side, ``1e-3`` of the bracket away:
  they must show the two neighbours' structures.
* **Otherwise** (or when that is not confirmed): bisection on the structure, a path scan per trial,
  to ``1e-9`` relative.
"""
from __future__ import annotations

from typing import Sequence

import numpy as np

from ..mechanism import Mechanism
from .events import Monitors, frames, newton_extended, numerical_rank
from .path import ScanResult, scan_path
from .tracking import Drive, PathTracker

__all__ = ["design_path_scan", "signature", "locate_change"]

_REL = 1e-9          # required relative accuracy of a critical design


def design_path_scan(mechanism: Mechanism, pname: str, value: float, joint: str, jvals: np.ndarray, q,
                     inputs: Sequence[str], outputs: Sequence[str], tol: float) -> ScanResult:
    """The path scan of the design ``pname = value`` (joint ``joint`` through ``jvals``; no analyses)."""
    m = mechanism.substituted({pname: value})
    drive = Drive.from_table(m, [joint], np.asarray(jvals, dtype=float)[:, None], where="--sweep")
    return scan_path(m, drive, m.configuration(q), inputs=inputs, outputs=outputs, tol=tol, analyse=False,
                     show_progress=False)


def signature(r: ScanResult) -> str:
    """The event structure of a path scan: the kinds of its events in order (``"no event"`` if none)."""
    return " ".join("+".join(e.kinds) or "rank drop" for e in r.events) or "no event"


def _stops_at_fold(r: ScanResult) -> bool:
    return (not r.completed) and bool(r.events) and "turning" in r.events[-1].kinds


def locate_change(mechanism: Mechanism, pname: str, lo: float, hi: float, r_lo: ScanResult, r_hi: ScanResult,
                  joint: str, jvals: np.ndarray, q, inputs, outputs, tol: float) -> dict:
    """The critical design between ``lo`` and ``hi`` (scans ``r_lo``, ``r_hi`` of different structure).

    Returns ``{"value", "below", "above", "bracket": [a, b], "method"}`` (module docstring); the
    bracket holds designs of the two structures (its width is the accuracy of a bisection).
    """
    below, above = signature(r_lo), signature(r_hi)
    args = (mechanism, pname, joint, jvals, q, inputs, outputs, tol)
    out = {"value": None, "below": below, "above": above}
    if _stops_at_fold(r_lo) != _stops_at_fold(r_hi):
        inside, r_in = (lo, r_lo) if _stops_at_fold(r_lo) else (hi, r_hi)
        outside = hi if inside == lo else lo
        v = _fold_meets_singularity(mechanism, pname, inside, outside, r_in, joint, jvals, tol)
        if v is not None:
            d = 1e-3 * abs(hi - lo)
            s_lo = signature(design_path_scan(mechanism, pname, v - d, *args[2:]))
            s_hi = signature(design_path_scan(mechanism, pname, v + d, *args[2:]))
            if (s_lo, s_hi) == (below, above):
                out.update(value=v, bracket=[v - d, v + d],
                           method="fold continued in the parameter to a constraint singularity (secant on "
                                  "sigma_min(J)^2 at the fold), confirmed by path scans on both sides")
                return out
    a, b = _bisect(args, lo, hi, below, above)
    out.update(value=0.5 * (a + b), bracket=[a, b], method="bisection on the event structure (path scans)")
    return out


def _bisect(args, lo: float, hi: float, below: str, above: str) -> tuple[float, float]:
    """Bisection on the signature between ``lo`` (``below``) and ``hi`` (``above``) to ``1e-9`` relative.

    A trial of a third structure ends it (the bracket then holds more than one change)."""
    mechanism, pname = args[0], args[1]
    while abs(hi - lo) > _REL * max(1.0, abs(lo), abs(hi)):
        mid = 0.5 * (lo + hi)
        s = signature(design_path_scan(mechanism, pname, mid, *args[2:]))
        if s == below:
            lo = mid
        elif s == above:
            hi = mid
        else:
            break
    return lo, hi


def _fold_at(mechanism, pname, p, joint, jvals, tol, q_reg, q0, t0):
    """The fold of the design ``p`` near ``(q0, t0)``: ``(q, t, g)`` or ``None`` (no fold there).

    ``q_reg`` is a regular point of the path (frames of the drive monitor); ``g`` the squared
    relative ``sigma_r`` of ``J`` at the fold (``r`` its rank at ``q_reg``).
    """
    m = mechanism.substituted({pname: p})
    drive = Drive.from_table(m, [joint], np.asarray(jvals, dtype=float)[:, None])
    tracker = PathTracker(m, drive, tol=tol)
    mon = Monitors(m, drive.joints, drive.joints, (), tol)
    ranks = mon.ranks(tracker.system, q_reg)
    R = frames(mon.matrices(tracker.system, q_reg)["drive"], ranks["drive"][0])[1]
    qf, tf, ok = newton_extended(tracker, mon, "drive", q0, t0, R, (0.0, drive.samples - 1.0))
    if not ok:
        return None
    _, s = numerical_rank(mon.matrices(tracker.system, qf)["J"], tol)
    rho = ranks["J"][0]
    return qf, tf, float(s[rho - 1] / s[0]) ** 2 if s[0] > 0 else 0.0


def _fold_meets_singularity(mechanism, pname, inside: float, outside: float, r_in: ScanResult, joint: str,
                            jvals, tol: float) -> float | None:
    """Safeguarded secant for ``g(p) = 0`` (module docstring); ``None`` when it does not converge."""
    ev = r_in.events[-1]
    q_reg = r_in.trace.q[-1]
    first = _fold_at(mechanism, pname, inside, joint, jvals, tol, q_reg, ev.configuration, ev.t)
    if first is None:
        return None
    pts = [(inside, first[2], first[0], first[1])]        # designs with a fold: (p, g, q, t)
    est_old = None
    for _ in range(80):
        pts.sort(key=lambda x: abs(x[0] - outside))
        (p2, g2, q2, t2) = pts[0]
        est = 0.5 * (inside + outside)
        if len(pts) >= 2 and pts[1][1] != g2:
            p1, g1 = pts[1][0], pts[1][1]
            sec = p2 - g2 * (p2 - p1) / (g2 - g1)
            if min(inside, outside) < sec < max(inside, outside):
                est = sec
        if est_old is not None and abs(est - est_old) <= 1e-3 * _REL * max(1.0, abs(est)):
            return est
        est_old = est
        trial = est - 0.01 * (est - inside) if len(pts) >= 2 else est
        fold = _fold_at(mechanism, pname, trial, joint, jvals, tol, q_reg, q2, t2)
        if fold is None:
            outside, est_old = trial, None
            continue
        inside = trial
        pts.append((trial, fold[2], fold[0], fold[1]))
    return None
