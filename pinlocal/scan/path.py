"""Find the singularities along a path (``pinlocal scan``; the entry point is :func:`pinlocal.scan.api.scan`).

The closed configuration is continued along a prescribed motion of some joints
(:mod:`pinlocal.scan.tracking`: predictor from the seed's expansion, corrector on the true loops,
step control that never jumps branch), the monitors of :mod:`pinlocal.scan.events` are watched at
every accepted step, every rank drop and every turning point of the driven joints is located to
``1e-9`` in the path parameter, and each event is classified with the full local analysis
(:func:`pinlocal.analysis.analyze`).

Kinds of events (``ScanEvent.kinds``):

* ``"constraint"`` / ``"cspace"`` -- the seed's flags of the analysis at the event (rank of ``J``
  below ``d_max``; ``V`` not a manifold there);
* ``"type_II"`` -- the passive part (inputs locked) loses rank: the linkage moves with its inputs fixed;
* ``"type_I"`` -- ``[J; O]`` loses rank (outputs given): the inputs move with the outputs fixed;
* ``"turning"`` -- the driven joints reach an extremum on ``V`` (fold): the path cannot be followed
  further on this branch, the scan stops there;
* ``"limit"`` -- a joint reaches one of its limits (:mod:`pinlocal.limits`; URDF/MJCF or TOML
  ``limits``), located on the true path; the scan stops there.

A start configuration that is itself singular is an event at ``t = 0``: its ranks are compared
with those a short step ahead (:func:`_start_state`).

At a bifurcation (the analysis finds more than two half-branches) the scan continues on the one
forward half-branch whose drive components follow the path; when the driven joints do not decide
(two or more such half-branches) it stops and says so, unless ``branch`` picks one (1-based index
into the event's ``analysis.branches``; one entry per undecided bifurcation, in order).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np

from ..actuation import analyze
from ..report import analysis_json
from ..budget import checkpoint
from ..progress import progress
from ..errors import ModelError, UnsupportedError
from ..limits import LimitHit, limit_crossing, limit_margin, violations
from .events import (Located, Monitors, frames, locate_dip, locate_fold, locate_rank_drop, locate_touch,
                     tau, tau_slopes, touch_candidate)
from ..mechanism import Mechanism
from .tracking import Drive, PathTracker

__all__ = ["ScanEvent", "ScanTrace", "ScanResult", "scan_path", "event_kinds"]


@dataclass(frozen=True)
class ScanEvent:
    """One located singular configuration on the path.

    Attributes
    ----------
    t : float
        Path parameter (fractional sample index).
    drive : ndarray (k,)
        Drive values there.
    configuration : ndarray (n,)
        Closed configuration (model joint order).
    kinds : tuple of str
        See the module docstring.
    monitor : str
        The monitor whose test function located it (``"J"``, ``"passive"``, ``"output"``, ``"drive"``).
    sigma : float
        Smallest singular value of the monitored matrix (generic kernel removed), relative.
    analysis : dict or None
        The ``analyze --json`` document at the configuration (``None`` when not computed).
    branches : tuple of int
        At a bifurcation: the 1-based indices of the forward half-branches (drive advancing).
    chosen : int or None
        The half-branch the scan continued on (``None``: it did not continue from here, or the
        path was not at a bifurcation).
    """

    t: float
    drive: np.ndarray
    configuration: np.ndarray
    kinds: tuple[str, ...]
    monitor: str
    sigma: float
    analysis: dict | None = None
    branches: tuple[int, ...] = ()
    chosen: int | None = None


@dataclass(frozen=True)
class ScanTrace:
    """Values at the path samples reached.

    Attributes
    ----------
    t : ndarray (k,)
    q : ndarray (k, n)
        Closed configurations.
    sigma_min : ndarray (k,)
        ``sigma_r / sigma_1`` of the dimensionless ``J`` (``r`` its generic rank on the path).
    sigma_min_passive : ndarray (k,)
        The same for the passive part (inputs locked).
    residual : ndarray (k,)
        Closure residual (largest entry of ``f_l - I``).
    """

    t: np.ndarray
    q: np.ndarray
    sigma_min: np.ndarray
    sigma_min_passive: np.ndarray
    residual: np.ndarray


@dataclass(frozen=True)
class ScanResult:
    """Result of :func:`pinlocal.scan`: the fields of ``scan --json`` and the objects behind them."""

    model: str
    drive: Drive
    completed: bool
    stopped: dict | None
    events: tuple[ScanEvent, ...]
    trace: ScanTrace
    inputs: tuple[str, ...] = ()
    outputs: tuple[str, ...] = ()
    tol: float = 1e-9
    grid: Any = None
    designs: Any = None
    notes: tuple[str, ...] = ()
    stats: dict = field(default_factory=dict, compare=False)

    @property
    def samples(self) -> int:
        return self.drive.samples

    @property
    def configurations(self) -> np.ndarray:
        """Closed configurations at the samples reached, shape ``(k, n)``."""
        return self.trace.q


# --------------------------------------------------------------------------- classification

def event_kinds(located: Located, ranks: dict, generic: dict, analysis: Any) -> tuple[str, ...]:
    """Kinds of an event from the local analysis at the point (seed flags, actuation) and the monitors.

    ``type_I`` / ``type_II`` come from the analysis' actuation object when it was computed (inputs
    known), else from the monitor ranks at the point (``ranks``) against their generic values.
    """
    kinds = []
    if analysis is not None:
        if analysis.singularity.constraint:
            kinds.append("constraint")
        if analysis.singularity.cspace:
            kinds.append("cspace")
    elif ranks["J"][0] < generic["J"]:
        kinds.append("constraint")
    if located.monitor == "drive":
        kinds.append("turning")
    act = getattr(analysis, "actuation", None)
    type_I = act.type_I if act is not None else None
    if type_I is None and "output" in ranks:
        type_I = ranks["output"][0] < generic["output"]
    type_II = act.type_II if act is not None else ranks["passive"][0] < generic["passive"]
    if type_I:
        kinds.append("type_I")
    if type_II:
        kinds.append("type_II")
    order = ("constraint", "cspace", "type_I", "type_II", "turning", "limit")
    return tuple(k for k in order if k in kinds)


def _analyse(mech: Mechanism, q: np.ndarray, tol: float, sigma: float, inputs: Sequence[str],
             outputs: Sequence[str]) -> tuple[Any, dict | None]:
    """Full analysis (with actuation) at an event; the tolerance is raised above the location accuracy (reported)."""
    used = max(tol, 10.0 * sigma)
    try:
        a = analyze(mech, q=q, tol=used, inputs=list(inputs) or None, outputs=list(outputs) or None)
    except UnsupportedError as exc:
        return None, {"configuration": [float(v) for v in q], "certified": False,
                      "notes": [f"local analysis not determined here: {exc}"]}
    doc = analysis_json(a)
    doc.setdefault("configuration", [float(v) for v in q])
    notes = list(doc.get("notes", []))
    if used > tol:
        notes.append(f"analysed with rank tolerance {used:.2g} (event located to relative sigma {sigma:.2g})")
    doc["notes"] = notes
    return a, doc


# --------------------------------------------------------------------------- the path loop

@dataclass
class _State:
    """Frames and generic ranks of the monitors at the last accepted point."""

    t: float
    q: np.ndarray
    generic: dict
    frames: dict
    prev_dir: np.ndarray | None = None
    history: list = field(default_factory=list)     # last accepted points: (t, q, {monitor: sigma_rho})
    slopes: dict = field(default_factory=dict)      # {(t, drive segment): {monitor: (tau, slope)}} at st.t


def _sigma_rel(rank_sv: tuple[int, np.ndarray], rho: int) -> float:
    _, s = rank_sv
    if rho == 0 or s.size == 0 or s[0] == 0:
        return 1.0
    return float(s[rho - 1] / s[0]) if rho <= s.size else 0.0


def scan_path(mechanism: Mechanism, drive: Drive, q_start: np.ndarray, *, inputs: Sequence[str] = (),
              outputs: Sequence[str] = (), branch: Sequence[int] = (), tol: float = 1e-9,
              predictor_tol: float = 1e-3, analyse: bool = True, show_progress: bool = True) -> ScanResult:
    """Continue ``q_start`` along ``drive`` and locate and classify every event (module docstring).

    Parameters
    ----------
    mechanism : Mechanism
        Parameters substituted.
    drive : Drive
    q_start : ndarray (n,)
        A closed configuration; continued to the drive's first sample first.
    inputs : sequence of str
        Input joints (locked in the passive part); default: the driven joints.
    outputs : sequence of str
        Output bodies (type I monitor); default none.
    branch : sequence of int
        Half-branch choices at undecided bifurcations, in order of occurrence.
    tol : float
        Relative rank tolerance (reported).
    analyse : bool
        Run the full analysis at every event (default).

    Returns
    -------
    ScanResult
    """

    mech = mechanism
    where = mech.source or mech.name
    try:
        in_idx = tuple(mech.joint_index(nm) for nm in inputs) if inputs else drive.joints
    except KeyError as exc:
        raise ModelError(f"{where}: --inputs: {exc} is not a joint of the model "
                         f"(joints: {', '.join(mech.joint_names)})") from None
    monitors = Monitors(mech, in_idx, drive.joints, tuple(outputs), tol)
    tracker = PathTracker(mech, drive, predictor_tol=predictor_tol, tol=tol)
    mech.require_closed(q_start)
    q = tracker.approach(np.asarray(q_start, dtype=float))
    system = tracker.system
    st, ranks, at_start, stuck = _start_state(tracker, monitors, q)
    generic = st.generic
    T, Q, sJ, sP, res = [0.0], [q], [_sigma_rel(ranks["J"], generic["J"])], \
        [_sigma_rel(ranks["passive"], generic["passive"])], [tracker.residual(q)]
    events: list[ScanEvent] = []
    choices = list(branch)
    stopped = None
    sample_q: dict[int, np.ndarray] = {}     # samples passed while leaving a bifurcation
    if at_start and stuck:
        events.append(_make_event(tracker, monitors, st, at_start[0], analyse, tol)[0])
        stopped = {"t": 0.0, "reason": "turning point at the start: the driven joints are at an extremum on V "
                                       "there; the path cannot be followed from it"}
    elif at_start:
        # the start itself is singular: an event at t = 0 (a bifurcation there decides the branch)
        decision = _handle_events(tracker, monitors, st, at_start, events, choices, analyse, tol, 1.0)
        if decision is not None and decision.get("stop"):
            stopped = {"t": float(decision["t"]), "reason": decision["reason"]}
        elif decision is not None and decision.get("restart") is not None:
            tn, qn, d, q_sample = decision["restart"]
            if q_sample is not None:
                sample_q[1] = q_sample
            st.prev_dir, st.history, st.t, st.q = d, [], tn, qn
            _refresh(monitors, system, st)
    # "drive" is not watched for sign changes: a fold is met by the step control (no step ahead);
    # "passive" is, also when the inputs are driven: a type II crossed without turning (self-motion)
    watch = [k for k in monitors.names if k != "drive"]
    limited = bool(mech.limits) or any(getattr(mi, "limits", None) for mi in mech.mimics)
    if stopped is None and limited and any(_beyond(h) for h in violations(mech, q, 0.0)):
        hit = next(h for h in violations(mech, q, 0.0) if _beyond(h))
        stopped = _limit_event(tracker, monitors, st, (0.0, q, hit), events, analyse, tol, at_start=True)
    samples = range(1, drive.samples) if stopped is None else range(0)
    for i in (progress(samples, desc="scan") if show_progress else samples):
        checkpoint("t", i)
        h = 1.0
        while st.t < i - 1e-15:
            out = tracker.advance(st.q, st.t, float(i), h, st.prev_dir)
            if out is None:
                stopped = _turning(tracker, monitors, st, i, events, analyse, tol)
                break
            tn, qn, h = out
            limit = _limit_ahead(tracker, st, tn, qn) if limited else None
            if limit is not None:
                tn, qn = limit[0], limit[1]      # the step ends on the limit: events beyond it are not met
            found = [e for e in _check_step(tracker, monitors, st, tn, qn, watch)
                     if all(abs(e.t - ev.t) > 1e-6 for ev in events)]
            if found:
                decision = _handle_events(tracker, monitors, st, found, events, choices, analyse, tol, float(i))
                if decision is not None and decision.get("stop"):
                    stopped = {"t": float(decision["t"]), "reason": decision["reason"]}
                    break
                if decision is not None and decision.get("restart") is not None:
                    tn, qn, d, q_sample = decision["restart"]
                    if q_sample is not None:
                        sample_q[i] = q_sample
                    st.prev_dir = d
                    st.history = []
                    st.t, st.q = tn, qn
                    _refresh(monitors, system, st)
                    h = min(1.0, max(i - tn, 1e-3))
                    continue
            st.prev_dir = qn - st.q
            st.t, st.q = tn, qn
            _refresh(monitors, system, st)
            if limit is not None:
                stopped = _limit_event(tracker, monitors, st, limit, events, analyse, tol)
                break
        if stopped is not None:
            break
        qi = sample_q.pop(i, st.q)
        rk = monitors.ranks(system, qi)
        T.append(float(i))
        Q.append(qi)
        sJ.append(_sigma_rel(rk["J"], st.generic["J"]))
        sP.append(_sigma_rel(rk["passive"], st.generic["passive"]))
        res.append(tracker.residual(qi))
    trace = ScanTrace(np.array(T), np.array(Q), np.array(sJ), np.array(sP), np.array(res))
    names_in = tuple(inputs) if inputs else drive.names
    return ScanResult(model=mech.name, drive=drive, completed=stopped is None, stopped=stopped,
                      events=tuple(events), trace=trace, inputs=names_in, outputs=tuple(outputs), tol=tol,
                      stats={"steps": tracker.steps_taken, "rejected": tracker.steps_rejected})


_PROBE = 1e-3    # path parameter of the point ahead that gives the generic ranks at a singular start


def _start_state(tracker, monitors: Monitors, q: np.ndarray) -> tuple[_State, dict, list[Located], bool]:
    """Generic ranks and frames at the start, and the start itself as an event when it is singular.

    The generic rank of a monitor is the larger of its rank at ``q`` and at a closed point near it:
    a short step ahead on the path (``t = _PROBE``), or, when no step ahead is possible (``stuck``:
    a turning point at the start), a point of ``V`` a short way along the tangent space (series
    ``x(u)`` of the predictor, then corrected).  A start on a singular configuration has a lower
    rank than its neighbours and is returned as a located event at ``t = 0`` (the monitor ``"drive"``
    when stuck, a turning point; else the first monitor that dropped).  Returns
    ``(state, ranks at q, events, stuck)``.
    """
    system = tracker.system
    ranks = monitors.ranks(system, q)
    mats = monitors.matrices(system, q)
    generic = {k: max(r[0], 0) for k, r in ranks.items()}
    fr = {k: frames(mats[k], generic[k]) for k in mats}
    order = tracker.order        # the probe must not change the step control's state
    ahead = tracker.advance(q, 0.0, min(_PROBE, tracker.drive.samples - 1.0), _PROBE, None)
    tracker.order = order
    q1 = ahead[1] if ahead is not None else _near_on_V(tracker, q)
    found: dict[str, Located] = {}
    if q1 is not None:
        ranks1 = monitors.ranks(system, q1)
        mats1 = monitors.matrices(system, q1)
        for k, (r1, _) in ranks1.items():
            if r1 > generic[k]:
                generic[k] = r1
                fr[k] = frames(mats1[k], r1)
                found[k] = Located(0.0, q.copy(), k, _sigma_rel(ranks[k], r1), True)
    st = _State(0.0, q, generic, fr)
    st.history = [(0.0, q, {k: _sigma_rel(ranks[k], generic[k]) for k in ranks})]
    stuck = ahead is None
    if stuck and "drive" in found:
        return st, ranks, [found["drive"]], True
    return st, ranks, [e for k, e in found.items() if k != "drive"][:1], stuck


def _near_on_V(tracker, q: np.ndarray, size: float = 1e-3) -> np.ndarray | None:
    """A closed configuration near ``q`` off the path: ``q + x(u)`` (series of the predictor) corrected.

    ``u`` has length ``size`` in a fixed direction of the tangent parameters (not along a coordinate,
    so that it is generic for the monitors); ``None`` when the correction fails.
    """
    pred = tracker.predictor(q)
    d = pred.kernel.shape[1]
    if d == 0:
        return None
    u = np.cos(np.arange(1, d + 1) * 0.7)
    x = pred.x(size * u / np.linalg.norm(u))
    D = list(tracker.drive.joints)
    q1, ok = tracker.close_at(q + x, (q + x)[D])
    return q1 if ok else None


def _refresh(monitors: Monitors, system, st: _State) -> None:
    """New frames at the accepted point; generic ranks only grow (a start at an event is lower)."""
    ranks = monitors.ranks(system, st.q)
    mats = monitors.matrices(system, st.q)
    for k, (r, _) in ranks.items():
        if r < st.generic[k]:
            continue       # at (or on) a singular point: keep the frames taken before it
        st.generic[k] = r
        st.frames[k] = frames(mats[k], r)


def _check_step(tracker, monitors: Monitors, st: _State, tn: float, qn: np.ndarray, watch) -> list[Located]:
    """Sign changes of the test functions on ``[st.t, tn]``, located (bisection + Newton)."""
    mats = monitors.matrices(tracker.system, qn)
    found = []
    pred = None
    for k in watch:
        L, R = st.frames[k]
        if R.shape[1] == 0 or tau(mats[k], L, R) > 0:
            continue
        pred = pred or tracker.predictor(st.q)
        loc = locate_rank_drop(tracker, monitors, k, pred, st.t, tn, L, R)
        if loc is not None:
            found.append(loc)
    found += _check_touches(tracker, monitors, st, tn, qn, watch, found)
    found += _check_dips(tracker, monitors, st, tn, qn, watch, found)
    # one event per configuration: merge monitors that located the same point
    found.sort(key=lambda e: e.t)
    merged: list[Located] = []
    for e in found:
        if merged and abs(e.t - merged[-1].t) < 1e-6:
            continue
        merged.append(e)
    return merged


def _check_touches(tracker, monitors: Monitors, st: _State, tn: float, qn: np.ndarray, watch, found
                   ) -> list[Located]:
    """Minima of the test functions inside the step ``[st.t, tn]`` that may touch zero: :func:`locate_touch`.

    ``tau`` and its slope at both ends (frames of the step's start, the step's drive segment; the
    start's values cached while the frames and segment are the same); :func:`touch_candidate`
    decides from them whether to search.
    """
    rate = tracker.drive.rate(tn)
    key = (st.t, int(np.ceil(tn) - 1))
    names = [k for k in watch if st.generic[k] > 0 and k not in {e.monitor for e in found}]
    if not names:
        return []
    start = st.slopes.get(key)
    if start is None or set(start) != set(names):
        start = tau_slopes(tracker, monitors, st.q, rate, st.frames, names)
    st.slopes = {key: start}
    end = tau_slopes(tracker, monitors, qn, rate, st.frames, names, extrapolate=False)
    out, pred = [], None
    for k in names:
        (f_a, df_a), (f_b, df_b) = start[k], end[k]
        if any(st.t <= e.t <= tn for e in found) or not touch_candidate(f_a, df_a, f_b, df_b, tn - st.t):
            continue
        pred = pred or tracker.predictor(st.q)
        out += locate_touch(tracker, monitors, k, pred, st.t, tn, st.frames[k], st.generic[k], rate)
    return out


_DIP_RATIO = 0.5     # a sampled minimum below this share of a neighbour is searched for a touching zero ...
_DIP_LEVEL = 0.05    # ... when it is also this small (relative singular value)


def _check_dips(tracker, monitors: Monitors, st: _State, tn: float, qn: np.ndarray, watch, found) -> list[Located]:
    """Local minima of ``sigma_rho`` over the last three accepted points (no sign change): :func:`locate_dip`."""
    ranks = monitors.ranks(tracker.system, qn)
    sig = {k: _sigma_rel(ranks[k], st.generic[k]) for k in watch}
    st.history = (st.history + [(tn, qn, sig)])[-3:]
    if len(st.history) < 3:
        return []
    (tz, qz, sz), (ta, qa, sa), (tb, qb, sb) = st.history
    out = []
    preds = None
    for k in watch:
        # a local minimum, small, and clearly below one neighbour (a sampled V- or U-shaped zero)
        if not (sa[k] < min(sz[k], sb[k]) and sa[k] < _DIP_RATIO * max(sz[k], sb[k]) and sa[k] < _DIP_LEVEL):
            continue
        if any(tz <= e.t <= tb for e in found):
            continue
        preds = preds or [(None, tz, ta), (None, ta, tb)]
        loc = locate_dip(tracker, monitors, k, preds, st.generic[k], at=(ta, qa), base=(tz, qz))
        if loc is not None:
            out.append(loc)
    return out


def _make_event(tracker, monitors: Monitors, st: _State, loc: Located, analyse: bool, tol: float
                ) -> tuple[ScanEvent, Any]:
    ranks = monitors.ranks(tracker.system, loc.q)
    names = tracker.mechanism.joint_names
    inputs = [names[j] for j in monitors.inputs]
    a, doc = (_analyse(tracker.mechanism, loc.q, tol, loc.sigma, inputs, monitors.outputs) if analyse
              else (None, None))
    kinds = event_kinds(loc, ranks, st.generic, a)
    ev = ScanEvent(t=float(loc.t), drive=tracker.drive.at(loc.t), configuration=loc.q.copy(), kinds=kinds,
                   monitor=loc.monitor, sigma=float(loc.sigma), analysis=doc)
    return ev, a


def _handle_events(tracker, monitors, st, found, events, choices, analyse, tol, t_next) -> dict | None:
    """Record located events in order; at a bifurcation decide the branch (module docstring)."""
    from dataclasses import replace
    for loc in found:
        ev, a = _make_event(tracker, monitors, st, loc, analyse, tol)
        if a is None or len(a.branches) <= 2 or a.local_dof != 1:
            events.append(ev)
            continue
        D = list(tracker.drive.joints)
        rate = tracker.drive.rate(min(loc.t + 1e-9, tracker.drive.samples - 1))
        rate_u = rate / max(np.linalg.norm(rate), 1e-300)
        forward = _forward_branches(a.branches, D, rate_u, st.prev_dir)
        if len(forward) == 1:
            pick = forward[0]
        elif choices:
            k = int(choices.pop(0))
            if not 1 <= k <= len(forward):
                events.append(replace(ev, branches=tuple(forward)))
                return {"stop": True, "t": loc.t,
                        "reason": f"bifurcation: --branch {k} but only {len(forward)} half-branch(es) "
                                  "advance along the path"}
            pick = forward[k - 1]
        else:
            events.append(replace(ev, branches=tuple(forward)))
            if not forward:
                return {"stop": True, "t": loc.t, "reason": "bifurcation: no half-branch advances along the path"}
            return {"stop": True, "t": loc.t,
                    "reason": f"bifurcation: the driven joints do not decide between {len(forward)} "
                              "half-branches (analysis branches " + ", ".join(map(str, forward)) +
                              "); choose one with --branch K (1 = straight on)"}
        events.append(replace(ev, branches=tuple(forward), chosen=pick))
        restart = _leave_along(tracker, a.branches[pick - 1], loc, t_next)
        if restart is None:
            return {"stop": True, "t": loc.t, "reason": f"bifurcation: could not leave along half-branch {pick}"}
        return {"restart": restart}
    return None


def _forward_branches(branches, D: list[int], rate_u: np.ndarray, incoming: np.ndarray | None) -> list[int]:
    """1-based indices of the half-branches whose drive components follow the path, ordered by
    closeness to the incoming direction (first: the smooth continuation of the branch arrived on)."""
    fwd = []
    for k, b in enumerate(branches):
        tg = np.asarray(b.tangent, dtype=float)
        bd = tg[D]
        nb = float(np.linalg.norm(bd))
        if nb > 1e-6 and float(bd @ rate_u) / nb > 1 - 1e-4:
            cos = 0.0 if incoming is None else float(tg @ incoming) / max(float(np.linalg.norm(incoming)), 1e-300)
            fwd.append((-cos, k + 1))
    return [k for _, k in sorted(fwd)]


def _leave_along(tracker, branch, loc: Located, t_next: float):
    """Leave a bifurcation on the chosen half-branch (predictor: the analysis' branch germ).

    Returns ``(t1, q1, direction, q_sample)`` with ``t1 = t_event + dt`` (a closed point away from
    the singular point) and ``q_sample`` the closed configuration at the sample ``t_next`` when
    ``t1`` passes it (else ``None``); ``None`` when the branch cannot be entered.
    """
    D = list(tracker.drive.joints)
    tang = np.asarray(branch.tangent, dtype=float)

    def on_branch(t1: float):
        delta = tracker.drive.at(t1) - loc.q[D]
        s = float(np.linalg.norm(delta)) / max(float(np.linalg.norm(tang[D])), 1e-300)
        if s == 0:
            return loc.q.copy()
        q1, ok = tracker.close_at(loc.q + branch.predict(s), tracker.drive.at(t1))
        step = q1 - loc.q
        return q1 if ok and float(step @ tang) > 0.9 * float(np.linalg.norm(step)) else None

    for dt in (1e-3, 3e-4, 1e-4, 1e-5):
        t1 = min(loc.t + dt, tracker.drive.samples - 1)
        q1 = on_branch(t1)
        if q1 is None:
            continue
        q_sample = None
        if t1 >= t_next:
            q_sample = on_branch(t_next) if t_next - loc.t > 1e-9 else loc.q.copy()
            if q_sample is None:
                continue
        return t1, q1, tang, q_sample
    return None


def _beyond(hit: LimitHit) -> bool:
    return hit.value < hit.lower if hit.side == "lower" else hit.value > hit.upper


def _limit_ahead(tracker, st: _State, tn: float, qn: np.ndarray) -> tuple[float, np.ndarray, LimitHit] | None:
    """The first joint limit reached on the accepted step ``[st.t, tn]``, located on the true path.

    :func:`pinlocal.limits.limit_crossing` brackets it (joint values interpolated), then the zero of
    :func:`pinlocal.limits.limit_margin` along ``q(t)`` (series predictor at ``st.q`` and corrector)
    is found by Brent's method to ``1e-12`` in ``t``.  A joint that sat on its limit at ``st.q`` and
    is beyond it at ``qn`` gives ``t = st.t``.  Returns ``(t, q, hit)`` or ``None``.
    """
    from scipy.optimize import brentq
    mech = tracker.mechanism
    crossing = limit_crossing(mech, st.q, qn)
    if crossing is None:
        beyond = [h for h in violations(mech, qn, 0.0) if _beyond(h)]
        return (st.t, st.q.copy(), beyond[0]) if beyond else None
    hit = crossing[1]
    pred = tracker.predictor(st.q)
    memo: dict[float, np.ndarray] = {st.t: st.q, tn: qn}

    def g(t: float) -> float:
        if t not in memo:
            memo[t] = tracker.point_at(pred, t)[0]
        return limit_margin(mech, memo[t], hit)

    if g(st.t) <= 0:
        return st.t, st.q.copy(), hit
    if g(tn) > 0:       # the interpolated joint values crossed, the path did not (curved): none on this step
        return None
    t = float(brentq(g, st.t, tn, xtol=1e-12, rtol=4 * np.finfo(float).eps))
    q, ok = tracker.point_at(pred, t)
    return (t, q, hit) if ok else (t, memo.get(t, q), hit)


def _limit_event(tracker, monitors, st, limit, events, analyse, tol, at_start: bool = False) -> dict:
    """Record the joint limit reached at ``limit = (t, q, hit)`` as an event of kind ``limit``; stop there."""
    t, q, hit = limit
    mech = tracker.mechanism
    rk = monitors.ranks(tracker.system, q)
    sigma = _sigma_rel(rk["J"], st.generic["J"])
    loc = Located(float(t), np.asarray(q, dtype=float), "limit", sigma, True)
    names = mech.joint_names
    a, doc = (_analyse(mech, loc.q, tol, 0.0, [names[j] for j in monitors.inputs], monitors.outputs)
              if analyse else (None, None))
    kinds = tuple(k for k in event_kinds(loc, rk, st.generic, a) if k in ("constraint", "cspace", "type_I",
                                                                              "type_II")) + ("limit",)
    events.append(ScanEvent(t=float(t), drive=tracker.drive.at(t), configuration=loc.q.copy(), kinds=kinds,
                            monitor="limit", sigma=float(sigma), analysis=doc))
    where = "the start configuration is beyond" if at_start else "reaches"
    return {"t": float(t), "reason": f"joint limit: joint '{hit.joint}' {where} its {hit.side} limit "
                                     f"{hit.lower if hit.side == 'lower' else hit.upper:.10g}; the scan stops there"}


def _turning(tracker, monitors, st, i, events, analyse, tol) -> dict:
    """No acceptable step ahead: locate the fold of the drive, record it, and stop."""
    loc = locate_fold(tracker, monitors, st.q, st.t, float(i), st.frames["drive"][1])
    if loc is None:
        return {"t": float(st.t), "reason": "continuation failed: no acceptable step (corrector does not "
                                            "converge on the branch followed)"}
    ev, _ = _make_event(tracker, monitors, st, loc, analyse, tol)
    events.append(ev)
    return {"t": float(loc.t), "reason": "turning point: the driven joints reach an extremum on this branch; "
                                         "the path cannot be followed further"}
