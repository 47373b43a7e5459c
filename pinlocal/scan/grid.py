"""Grids of two driven joints and sweeps of design parameters (``pinlocal scan``, two ``--sweep``).

* **Grid** (:func:`scan_grid`): both joints driven.  Row 0 (second joint at its first value) is
  continued from the start configuration; every column ``a_i`` is then continued from row 0's
  configuration at ``a_i``, and every row ``b_j`` from column 0's configuration at ``b_j``, so each
  cell is reached from a neighbour on the same assembly mode.  Columns and rows are independent
  tasks (Dask).  Every event located on a grid line is a point of a singular curve
  (``GridResult.curves``); ``sigma_min`` holds ``sigma_r / sigma_1`` of ``J`` per cell (``NaN`` where
  no line reached the cell, e.g. beyond the workspace boundary).  Event ``t`` is the fractional cell
  index ``i * N_b + j`` (``i``, ``j`` real along the line the event lies on).
* **Design sweep** (:func:`scan_design`): a model parameter (``[parameters]``) swept at a fixed
  configuration; the local analysis is run per value (tasks) and every change of its signature
  (type, local DOF, the seed's flags, rank) between neighbours is located by bisection on the
  parameter to ``1e-9`` (relative): the critical designs.  With a joint sweep as well, each parameter
  value is a path scan, the designs are compared by their event structure, and every change is
  located to ``1e-9`` (:mod:`pinlocal.scan.critical`).

Scale out: ``workers=N`` starts a ``dask.distributed.LocalCluster`` (processes, one thread each),
``scheduler=ADDRESS`` connects to a running one; the cluster started here is closed at the end.
The tasks are module-level functions of picklable arguments (mechanism, drive, start, options), so
results do not depend on where they run.
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Callable, Sequence

import numpy as np

from ..analysis import analyze
from ..report import analysis_json
from ..errors import ModelError, NotClosedError, UnsupportedError
from ..linalg import numerical_rank, rank_and_singular_values
from ..mechanism import Mechanism
from ..progress import progress
from .tracking import Drive
from .path import ScanEvent, ScanResult, ScanTrace, scan_path
from .critical import design_path_scan, locate_change, signature

__all__ = ["GridResult", "DesignResult", "scan_grid", "scan_design", "run_tasks"]


# --------------------------------------------------------------------------- Dask

def run_tasks(fn: Callable, tasks: Sequence[tuple], *, workers: int | None = None, scheduler: str | None = None,
              desc: str = "", show_progress: bool = True) -> list:
    """``[fn(*t) for t in tasks]``, serially or on Dask (module docstring); order preserved."""

    if workers is None and scheduler is None:
        it = progress(tasks, desc=desc) if show_progress else tasks
        return [fn(*t) for t in it]
    from dask.distributed import Client, LocalCluster, as_completed
    cluster = None
    if scheduler is not None:
        client = Client(scheduler)
    else:
        cluster = LocalCluster(n_workers=int(workers), threads_per_worker=1, processes=True,
                               dashboard_address=None)
        client = Client(cluster)
    try:
        futures = [client.submit(fn, *t, pure=False) for t in tasks]
        done = as_completed(futures)
        if show_progress:
            for _ in progress(done, total=len(futures), desc=desc):
                pass
        return client.gather(futures)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


# --------------------------------------------------------------------------- grids

@dataclass(frozen=True)
class GridResult:
    """A two-joint grid: axes, per-cell values and the located points of the singular curves.

    Attributes
    ----------
    names : tuple of str
    a, b : ndarray
        Axis values (``N_a``, ``N_b``).
    sigma_min, sigma_min_passive : ndarray (N_a, N_b)
        Relative smallest (generic-rank) singular values per cell; ``NaN`` where not reached.
    configurations : ndarray (N_a, N_b, n)
    curves : tuple of ScanEvent
        Events on the grid lines (``drive`` = the two joint values).
    """

    names: tuple[str, str]
    a: np.ndarray
    b: np.ndarray
    sigma_min: np.ndarray
    sigma_min_passive: np.ndarray
    configurations: np.ndarray
    curves: tuple

    def json(self) -> dict:
        def grid(M):
            return [[None if not np.isfinite(v) else float(v) for v in row] for row in M]
        return {"axes": [{"name": self.names[0], "values": [float(v) for v in self.a]},
                         {"name": self.names[1], "values": [float(v) for v in self.b]}],
                "sigma_min": grid(self.sigma_min), "sigma_min_passive": grid(self.sigma_min_passive),
                "curves": [{"drive": [float(v) for v in e.drive], "kinds": list(e.kinds)} for e in self.curves]}

    def text_lines(self) -> list[str]:
        reached = int(np.sum(np.isfinite(self.sigma_min)))
        return [f"grid {self.names[0]} x {self.names[1]}: {len(self.a)} x {len(self.b)} cells, {reached} reached, "
                f"{len(self.curves)} point(s) on singular curves"]


def _line_task(mech: Mechanism, names: tuple, values: np.ndarray, q_start: np.ndarray, inputs, outputs,
               tol: float, analyse: bool) -> dict:
    """One grid line: a path scan; returns plain arrays (cheap to ship back from a worker)."""
    drive = Drive.from_table(mech, list(names), values, where="grid")
    try:
        r = scan_path(mech, drive, q_start, inputs=inputs, outputs=outputs, tol=tol, analyse=analyse,
                      show_progress=False)
    except (UnsupportedError, NotClosedError) as exc:
        return {"t": np.zeros(0), "q": np.zeros((0, mech.n)), "s": np.zeros(0), "sp": np.zeros(0),
                "events": (), "stopped": {"t": 0.0, "reason": str(exc)}}
    return {"t": r.trace.t, "q": r.trace.q, "s": r.trace.sigma_min, "sp": r.trace.sigma_min_passive,
            "events": r.events, "stopped": r.stopped}


def scan_grid(mech: Mechanism, items: Sequence, *, q=None, inputs=(), outputs=(), tol: float = 1e-9,
              workers: int | None = None, scheduler: str | None = None, show_progress: bool = True,
              analyse: bool = True) -> ScanResult:
    """Grid of two driven joints (module docstring); ``items = [(name, (a, b, N)), (name, (a, b, N))]``."""
    (na, (a0, a1, Na)), (nb, (b0, b1, Nb)) = items
    A = np.linspace(float(a0), float(a1), int(Na))
    B = np.linspace(float(b0), float(b1), int(Nb))
    names = (na, nb)
    for nm in names:
        if nm not in mech.joint_names:
            raise ModelError(f"--sweep: '{nm}' is not a joint or parameter of the model "
                             f"(joints: {', '.join(mech.joint_names)})")
    q_start = mech.configuration(q)
    inputs = tuple(inputs) if inputs else names
    row0 = _line_task(mech, names, np.column_stack([A, np.full_like(A, B[0])]), q_start, inputs, outputs, tol, analyse)
    col0 = _line_task(mech, names, np.column_stack([np.full_like(B, A[0]), B]), q_start, inputs, outputs, tol, analyse)
    n = mech.n
    Q = np.full((len(A), len(B), n), np.nan)
    S = np.full((len(A), len(B)), np.nan)
    SP = np.full((len(A), len(B)), np.nan)
    tasks, where = [], []
    for i in range(len(row0["t"])):
        tasks.append((mech, names, np.column_stack([np.full_like(B, A[i]), B]), row0["q"][i], inputs, outputs,
                      tol, analyse))
        where.append(("col", i))
    for j in range(len(col0["t"])):
        tasks.append((mech, names, np.column_stack([A, np.full_like(A, B[j])]), col0["q"][j], inputs, outputs,
                      tol, analyse))
        where.append(("row", j))
    results = run_tasks(_line_task, tasks, workers=workers, scheduler=scheduler, desc="grid lines",
                        show_progress=show_progress)
    curves: list[ScanEvent] = []
    Nb_ = len(B)
    for (kind, k), res in zip(where, results):
        for t, qq, s, sp in zip(res["t"], res["q"], res["s"], res["sp"]):
            i, j = (k, int(t)) if kind == "col" else (int(t), k)
            if not np.isfinite(S[i, j]) or kind == "col":
                Q[i, j], S[i, j], SP[i, j] = qq, s, sp
        for e in res["events"]:
            flat = k * Nb_ + e.t if kind == "col" else e.t * Nb_ + k
            curves.append(replace(e, t=float(flat)))
    curves.sort(key=lambda e: e.t)
    grid = GridResult(names, A, B, S, SP, Q, tuple(curves))
    flat_t = np.arange(len(A) * len(B), dtype=float)
    trace = ScanTrace(flat_t, Q.reshape(-1, n), S.ravel(), SP.ravel(), np.full(flat_t.size, np.nan))
    drive = Drive(names, tuple(mech.joint_index(nm) for nm in names),
                  np.column_stack([np.repeat(A, len(B)), np.tile(B, len(A))]))
    reached = bool(np.all(np.isfinite(S)))
    stopped = None if reached else {"t": float(np.argmax(~np.isfinite(S.ravel()))),
                                    "reason": "some cells were not reached from a neighbour on this assembly mode "
                                              "(beyond a turning point or an undecided bifurcation)"}
    return ScanResult(model=mech.name, drive=drive, completed=reached, stopped=stopped, events=tuple(curves),
                      trace=trace, inputs=tuple(inputs), outputs=tuple(outputs), tol=tol, grid=grid)


# --------------------------------------------------------------------------- design sweeps

@dataclass(frozen=True)
class DesignResult:
    """A design sweep: per parameter value the analysis signature, and the located critical values.

    Attributes
    ----------
    parameter : str
    values : ndarray (N,)
    types : tuple of str
        Type of the configuration (``analyze``) per value (``"error: ..."`` when it failed).
    changes : tuple of dict
        ``{"value": v, "below": type, "above": type, "bracket": [lo, hi]}`` per change, ``v`` to 1e-9;
        ``lo``, ``hi`` are designs of the ``below`` and ``above`` kinds around ``v``.  Along a path the
        kinds are event structures (:func:`pinlocal.scan.critical.signature`) and ``"method"`` says how
        ``v`` was located (:func:`pinlocal.scan.critical.locate_change`).
    """

    parameter: str
    values: np.ndarray
    types: tuple
    changes: tuple

    def json(self) -> dict:
        return {"parameter": self.parameter, "values": [float(v) for v in self.values], "types": list(self.types),
                "changes": [dict(c) for c in self.changes]}

    def text_lines(self) -> list[str]:
        out = [f"design sweep of {self.parameter} over {len(self.values)} values"]
        for c in self.changes:
            out.append(f"  critical design {self.parameter} = {c['value']:.10g}: {c['below']} below, {c['above']} above")
        if not self.changes:
            out.append("  the type does not change over the sweep")
        return out


def _design_signature(mech: Mechanism, parameter: str, value: float, q, tol: float) -> tuple[tuple, dict | None]:
    """Analysis at ``q`` of the design ``parameter = value``: ``(signature, analyze document)``."""
    m = mech.substituted({parameter: value})
    try:
        a = analyze(m, q=q, tol=tol)
    except NotClosedError as exc:
        raise ModelError(f"design sweep: {exc}") from None
    except UnsupportedError as exc:
        return ("error: " + str(exc),), None
    s = a.singularity
    return (a.type, a.local_dof, a.rank, bool(s.constraint), bool(s.cspace)), analysis_json(a)


def _design_task(mech: Mechanism, parameter: str, value: float, q, tol: float) -> tuple:
    sig, doc = _design_signature(mech, parameter, value, q, tol)
    m = mech.substituted({parameter: value})
    J = m.jacobian(q)
    return sig, doc, rank_and_singular_values(J, tol)[1]


def _bisect_design(mech, parameter, inside: float, outside: float, sig, q, tol) -> float:
    """Boundary of the region of signature ``sig`` between ``inside`` (has it) and ``outside`` (1e-9 relative)."""
    while abs(outside - inside) > 1e-9 * max(1.0, abs(inside), abs(outside)):
        mid = 0.5 * (inside + outside)
        if _design_signature(mech, parameter, mid, q, tol)[0] == sig:
            inside = mid
        else:
            outside = mid
    return 0.5 * (inside + outside)


def _design_changes(mechanism, pname, values, sigs, q, tol) -> list[tuple[float, float, tuple, tuple]]:
    """Critical designs between consecutive determined samples of different signature.

    Each is bracketed from both sides (``[v_lo, v_hi]``): the two regions' boundaries coincide to 1e-9
    unless undetermined designs (the analysis refused) lie between them.
    """
    good = [k for k, sg in enumerate(sigs) if not str(sg[0]).startswith("error")]
    out = []
    for k, k2 in zip(good, good[1:]):
        if sigs[k] == sigs[k2]:
            continue
        v_lo = _bisect_design(mechanism, pname, float(values[k]), float(values[k2]), sigs[k], q, tol)
        v_hi = _bisect_design(mechanism, pname, float(values[k2]), float(values[k]), sigs[k2], q, tol)
        out.append((v_lo, v_hi, sigs[k], sigs[k2]))
    return out


def scan_design(mechanism: Mechanism, items: Sequence, *, q=None, inputs=(), outputs=(), tol: float = 1e-9,
                workers: int | None = None, scheduler: str | None = None, show_progress: bool = True) -> ScanResult:
    """Design sweep over a model parameter (module docstring)."""
    params = [(nm, rng) for nm, rng in items if nm in mechanism.parameters]
    if len(params) != 1:
        raise ModelError("--sweep: one parameter at a time (with at most one joint sweep)")
    joints = [(nm, rng) for nm, rng in items if nm not in mechanism.parameters]
    (pname, (p0, p1, Np)), = params
    values = np.linspace(float(p0), float(p1), int(Np))
    if joints:
        return _design_along_path(mechanism, pname, values, joints[0], q=q, inputs=inputs, outputs=outputs,
                                  tol=tol, workers=workers, scheduler=scheduler, show_progress=show_progress)
    qv = None if q is None else np.asarray(q, dtype=float)
    res = run_tasks(_design_task, [(mechanism, pname, float(v), qv, tol) for v in values], workers=workers,
                    scheduler=scheduler, desc="designs", show_progress=show_progress)
    sigs = [r[0] for r in res]
    rmax = max(numerical_rank(None, tol, s=r[2]) for r in res)
    smin = np.array([float(r[2][rmax - 1] / r[2][0]) if rmax and r[2].size >= rmax and r[2][0] > 0 else np.nan
                     for r in res])
    changes, events = [], []
    m0 = mechanism.substituted({pname: float(values[0])})
    for v_lo, v_hi, below, above in _design_changes(mechanism, pname, values, sigs, qv, tol):
        v = 0.5 * (v_lo + v_hi)
        change = {"value": v, "below": below[0], "above": above[0], "bracket": [v_lo, v_hi]}
        k = int(np.clip(np.searchsorted(values, v) - 1, 0, len(values) - 2))
        t = k + (v - values[k]) / (values[k + 1] - values[k])
        _, doc_c = _design_signature(mechanism, pname, v, qv, tol)
        kinds = ()
        if doc_c is not None:
            kinds = tuple(k2 for k2, flag in (("constraint", doc_c["singularity"]["constraint"]),
                                                ("cspace", doc_c["singularity"]["cspace"])) if flag)
        else:
            change["note"] = "the local analysis is not determined at the critical design itself"
        changes.append(change)
        events.append(ScanEvent(t=float(t), drive=np.array([v]), configuration=m0.configuration(qv), kinds=kinds,
                                monitor="design", sigma=float("nan"), analysis=doc_c))
    designs = DesignResult(pname, values, tuple(s[0] for s in sigs), tuple(changes))
    trace = ScanTrace(np.arange(len(values), dtype=float), np.tile(m0.configuration(qv), (len(values), 1)),
                      smin, np.full(len(values), np.nan), np.zeros(len(values)))
    drive = Drive((pname,), (), values[:, None])
    return ScanResult(model=mechanism.name, drive=drive, completed=True, stopped=None, events=tuple(events),
                      trace=trace, inputs=tuple(inputs), outputs=tuple(outputs), tol=tol, designs=designs)


def _design_along_path(mechanism, pname, values, joint, *, q, inputs, outputs, tol, workers, scheduler,
                       show_progress) -> ScanResult:
    """Each parameter value a path scan; structure changes located by :func:`pinlocal.scan.critical.locate_change`."""
    jname, (j0, j1, Nj) = joint
    jvals = np.linspace(float(j0), float(j1), int(Nj))
    res = run_tasks(design_path_scan, [(mechanism, pname, float(v), jname, jvals, q, inputs, outputs, tol)
                                       for v in values], workers=workers, scheduler=scheduler, desc="designs",
                    show_progress=show_progress)
    types = tuple(signature(r) for r in res)
    changes = tuple(locate_change(mechanism, pname, float(values[k]), float(values[k + 1]), res[k], res[k + 1],
                                  jname, jvals, q, inputs, outputs, tol)
                    for k in range(len(values) - 1) if types[k] != types[k + 1])
    designs = DesignResult(pname, values, types, changes)
    m0 = mechanism.substituted({pname: float(values[0])})
    trace = ScanTrace(np.arange(len(values), dtype=float), np.tile(m0.configuration(q), (len(values), 1)),
                      np.full(len(values), np.nan), np.full(len(values), np.nan), np.zeros(len(values)))
    drive = Drive((pname, jname), (), np.column_stack([values, np.full_like(values, np.nan)]))
    return ScanResult(model=mechanism.name, drive=drive, completed=True, stopped=None, events=(), trace=trace,
                      inputs=tuple(inputs), outputs=tuple(outputs), tol=tol, designs=designs)
