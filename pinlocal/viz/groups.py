"""What a picture shows of a :class:`pinlocal.motions.MotionSet`: curves through q0, and the kind of point.

Candidate motions are half-branches leaving ``q0``.  A picture shows the
*curves* they form, one at a time:

* two smooth half-branches with opposite tangent rays are one smooth branch
  through ``q0`` (at a regular point: ``+ker k`` and ``-ker k``);
* two non-smooth half-branches leaving along the same ray form a cusp: one
  curve through ``q0`` that no smooth path follows;
* any other half-branch is shown on its own;
* kernel directions traced at a point whose germ the analysis did not
  resolve (``smooth is None``) are labelled as such, never as smooth
  motions; a direction along which no point of ``V`` was found is not drawn.

Each group's ``frames`` run from ``q0`` out along its first half-branch, back
through ``q0`` and out along its second (if any), and back to ``q0``: every
frame lies on the traced true configuration space.
"""
from __future__ import annotations

from dataclasses import dataclass

from typing import Sequence

import numpy as np

from ..singular_part import singular_part
from .primitives import palette

__all__ = ["ScenePlan", "scene_plan", "components_note", "MotionGroup", "motion_groups", "point_kind", "joint_labels", "label_key", "SHORT_NAMES"]

SHORT_NAMES = 6      # joint names up to this length label the joints; longer ones: x1, x2, ... and a key

_PARALLEL = 0.999


@dataclass(frozen=True)
class MotionGroup:
    """One curve (or half-branch) to show.

    Attributes
    ----------
    label : str
        Short name (``"A"``, ``"B"``, ...).
    kind : str
        What it is (``"smooth branch through q0"``, ``"cusp"``, ...).
    members : tuple of int
        Indices of the motions (half-branches) in the MotionSet.
    frames : ndarray (k, n)
        Configurations of one animation cycle, starting at ``q0``.
    moving : tuple of int
        Joints whose variable changes along the group.
    """

    label: str
    kind: str
    members: tuple[int, ...]
    frames: np.ndarray
    moving: tuple[int, ...]


def _cycle(qs: list[np.ndarray]) -> np.ndarray:
    """Frames q0 -> end of the first -> q0 -> end of the second -> back (q0 once per cycle)."""
    rows = [qs[0][0]]
    for Q in qs:
        rows.extend(Q[1:])
        rows.extend(Q[-2:0:-1])
        rows.append(Q[0])
    return np.array(rows[:-1])


def _moving(frames: np.ndarray, rtol: float = 1e-3) -> tuple[int, ...]:
    dq = np.max(np.abs(frames - frames[0]), axis=0)
    top = float(np.max(dq)) if dq.size else 0.0
    return tuple(j for j in range(dq.size) if top > 0 and dq[j] > rtol * top)


def motion_groups(motions) -> tuple[list[MotionGroup], list[str]]:
    """Group the half-branches of ``motions`` into curves (module docstring).

    Returns
    -------
    groups : list of MotionGroup
    skipped : list of str
        Legend lines for candidate directions not drawn (no motion traced).
    """
    ms = list(motions.motions)
    skipped = [f"{mo.label}: no point of V found along it (not a motion)" for mo in ms if len(mo.q) < 2]
    live = [i for i, mo in enumerate(ms) if len(mo.q) >= 2]
    used: set[int] = set()
    raw: list[tuple[str, tuple[int, ...]]] = []
    for i in live:
        if i in used:
            continue
        a = ms[i]
        partner = None
        for j in live:
            if j == i or j in used:
                continue
            c = float(a.tangent @ ms[j].tangent)
            if a.source == "kernel" and ms[j].source == "kernel":
                if a.label[1:] == ms[j].label[1:]:
                    partner = j
            elif a.smooth and ms[j].smooth and c < -_PARALLEL:
                partner = j
            elif a.smooth is False and ms[j].smooth is False and c > _PARALLEL:
                partner = j
            if partner is not None:
                break
        members = (i,) if partner is None else (i, partner)
        used.update(members)
        raw.append((_kind(ms, members), members))
    groups = []
    for k, (kind, members) in enumerate(raw):
        frames = _cycle([ms[i].q for i in members])
        stopped = [ms[i].label for i in members if not ms[i].complete]
        if stopped:
            kind += f" (tracing stopped early on {', '.join(stopped)})"
        groups.append(MotionGroup(_letter(k), kind, members, frames, _moving(frames)))
    return groups, skipped


def _letter(k: int) -> str:
    s = ""
    k += 1
    while k:
        k, r = divmod(k - 1, 26)
        s = chr(65 + r) + s
    return s


def _kind(ms: list, members: tuple[int, ...]) -> str:
    a = ms[members[0]]
    names = " and ".join(ms[i].label for i in members)
    if a.source == "kernel":
        direction = a.label[1:]
        if a.smooth:
            return f"smooth motion along {direction}, both senses"
        return f"traced from {direction} (germ not resolved: not a classified branch)"
    if len(members) == 2 and a.smooth:
        return f"smooth branch through q0 ({names})"
    if len(members) == 2 and a.smooth is False:
        return f"cusp curve: {names} leave along one ray; no smooth path through q0"
    if a.smooth is None:
        return f"{names} (smoothness unknown)"
    return f"{names} ({'half of a smooth branch' if a.smooth else 'non-smooth half-branch'})"


def point_kind(motions) -> str:
    """One line saying what kind of point ``q0`` is (from the analysis the motions rest on)."""
    t, dof = motions.type, motions.local_dof
    text = {
        "regular": f"regular point: V is a smooth {dof}-dimensional manifold here",
        "bifurcation": "bifurcation: smooth motion branches cross at q0",
        "cusp": "cusp: the linkage moves, but along no smooth path through q0",
        "singular": "singular point: V is not a manifold at q0",
        "isolated": "isolated point: the linkage cannot move (rigid)",
    }.get(t or "", "kind of point not determined (no local analysis)")
    if t and t != "regular" and dof is not None:
        text += f"; local DOF {dof}"
    return text


def _short(names) -> bool:
    return max((len(x) for x in names), default=0) <= SHORT_NAMES


def label_key(names) -> str:
    """``"x1 = mot1_rod1, x2 = ..."`` when the labels are variables (long joint names), else ``""``."""
    return "" if _short(names) else "labels: " + ", ".join(f"x{i + 1} = {nm}" for i, nm in enumerate(names))


def joint_labels(points: np.ndarray, names, mobile: set, tol: float,
                 n: int | None = None) -> list[tuple[list[int], str]]:
    """One label per place: joints closer than ``tol`` share it (``"1*, 3*"``; ``*``: in supp ker J).

    Short joint names label the joints; long ones (robots) are replaced by the
    joint variables ``x_i`` (see :func:`label_key`), so that labels stay small.
    ``points`` and ``names`` may go on past the ``n`` joint variables with the
    mimic joints (drawn joints, :func:`pinlocal.viz.geometry.drawn_points`):
    they are labelled by their names when names are short, else not at all.
    """
    short = _short(names)
    n = len(points) if n is None else n
    out: list[list[int]] = []
    for j, p in enumerate(points):
        if j >= n and not short:
            continue
        for js in out:
            if np.linalg.norm(points[js[0]] - p) <= tol:
                js.append(j)
                break
        else:
            out.append([j])
    star = lambda j: "*" if j in mobile else ""
    if short:
        return [(js, ", ".join(names[j] + star(j) for j in js)) for js in out]
    return [(js, ",".join(f"x{j + 1}{star(j)}" for j in js)) for js in out]


@dataclass(frozen=True)
class ScenePlan:
    """Everything a picture of a configuration needs, decided once for the page and the PNG.

    Attributes
    ----------
    mechanism : Mechanism
        Parameters substituted.
    q0 : ndarray (n,)
    motions : MotionSet
    singular : SingularPart
    mobile : frozenset of int
        Joints in the support of ``ker J(q0)``.
    groups : list of MotionGroup
    skipped : list of str
    colors : list of int
        One distinct colour per group.
    """

    mechanism: object
    q0: np.ndarray
    motions: object
    singular: object
    mobile: frozenset
    groups: list
    skipped: list
    colors: list


def scene_plan(mech, q: Sequence[float] | None = None, motions=None, singular=None, analysis=None) -> ScenePlan:
    """Check that ``q`` closes the loops; the curves to show, their colours, mobile and singular joints.

    ``motions`` (:func:`pinlocal.motions.candidate_motions`) are required (the visualisers draw
    results, they do not compute them); ``singular`` (:func:`pinlocal.singular_part.singular_part`,
    a rank test, not an analysis) is computed when not given.  With the ``analysis`` the motions
    rest on, the curves are checked against its ``components`` (:func:`components_note`).
    """
    m = mech.substituted() if mech.parameters else mech
    q0 = m.configuration(q)
    m.require_closed(q0)
    if motions is None:
        raise TypeError("pass motions=pinlocal.motions.candidate_motions(mech, q): the picture draws results")
    if singular is None:
        singular = singular_part(m, q0)
    N = motions.kernel
    mobile = frozenset(j for j in range(m.n) if N.shape[1] and float(np.max(np.abs(N[j]))) > 1e-8)
    groups, skipped = motion_groups(motions)
    note = components_note(groups, analysis)
    if note:
        skipped = skipped + [note]
    return ScenePlan(m, q0, motions, singular, mobile, groups, skipped, palette(len(groups)))


def components_note(groups: list[MotionGroup], analysis) -> str:
    """``""`` when the curves shown agree with the analysis' curve components, else a legend line saying how not.

    A curve component of ``V`` at ``q0`` is made of two half-branches: smooth ones are the
    "smooth branch" groups, non-smooth ones the "cusp" groups.
    """
    comps = [c for c in getattr(analysis, "components", None) or [] if c.get("dimension") == 1]
    if not comps or not groups:
        return ""
    want = (sum(1 for c in comps if c["smooth"]), sum(1 for c in comps if not c["smooth"]))
    got = (sum(1 for g in groups if g.kind.startswith("smooth branch")),
           sum(1 for g in groups if g.kind.startswith("cusp")))
    if want == got:
        return ""
    return (f"note: the analysis has {want[0]} smooth and {want[1]} non-smooth curve component(s); "
            f"the traced half-branches pair into {got[0]} and {got[1]}")
