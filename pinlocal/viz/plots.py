"""2D projections of V and V^nu near q0 (the seed's figures of the double-Watt), by curve tracing.

No elimination: every curve is traced numerically from ``x = 0`` along one
real half-branch and then projected onto the plane of two joint variables.

* V (solid, one colour per half-branch): the TRUE constraints ``f_l = I``
  (:class:`pinlocal.motions.LoopClosure`), predictor from the branch
  parametrisation of the local analysis when available, else from the
  half-branch points found on a small sphere around q0.
* V^nu (dashed): the truncated Taylor system ``T_1 + ... + T_nu = 0`` of the
  engine (:class:`pinlocal.motions.TruncatedSystem`, seed eq. Vk), half-branches
  found on a small sphere, traced with the same corrector.
* dotted: the tangent rays of the half-branches of V, in the colour of their
  curve, each drawn to the first-order prediction ``s t`` at the curve's own
  arclength ``s`` (:func:`tangent_ray`); half-branches forming one curve
  through q0 share a colour and a legend entry, colours never repeat.

The seed's fig. (double-Watt) shows the x1-x5 projection, where q0 is a cusp
(both half-branches leave along one ray), and the x1-x2 projection (the
seed's dashed part there comes from the elimination and is not connected to
q0; tracing from q0 does not produce it).
"""
from __future__ import annotations

import os
import re
import textwrap
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from ..errors import ModelError
from ..mechanism import Mechanism
from ..continuation import LoopClosure, TruncatedSystem, half_branch_starts, trace
from ..motions import MotionSet

__all__ = ["Curve", "Section", "section_curves", "draw_section", "section_figure", "curve_pairs", "tangent_ray",
           "draw_configurations", "parse_vars"]

_COLORS = ["#d62728", "#1f77b4", "#2ca02c", "#9467bd", "#ff7f0e", "#17becf", "#e377c2", "#bcbd22"]


@dataclass(frozen=True)
class Curve:
    """One traced half-branch, in displacements ``x = q - q0`` (row 0 is 0).

    ``kind`` is ``"V"`` or ``"V^nu"``; ``residuals`` are ``max |F|`` of the traced system.
    """

    kind: str
    label: str
    x: np.ndarray
    residuals: np.ndarray
    complete: bool
    tangent: np.ndarray | None = None


@dataclass(frozen=True)
class Section:
    """Curves of V and V^nu near q0 and the plane they are projected on."""

    mechanism_name: str
    variables: tuple[int, int]
    labels: tuple[str, str]
    order: int
    window: float
    curves: list[Curve] = field(default_factory=list)
    note: str = ""

    def of_kind(self, kind: str) -> list[Curve]:
        return [c for c in self.curves if c.kind == kind]


def parse_vars(text: str, mech: Mechanism) -> tuple[int, int]:
    """``"x1,x5"`` (or two joint names) -> 0-based joint indices."""
    parts = [p.strip() for p in text.split(",") if p.strip()]
    if len(parts) != 2:
        raise ModelError(f"--vars {text}: expected two variables, e.g. x1,x5")
    out = []
    for p in parts:
        m = re.fullmatch(r"[xX](\d+)", p)
        if m and 1 <= int(m.group(1)) <= mech.n:
            out.append(int(m.group(1)) - 1)
        elif p in mech.joint_names:
            out.append(mech.joint_names.index(p))
        else:
            raise ModelError(f"--vars {text}: '{p}' is neither x1..x{mech.n} nor a joint name "
                             f"({', '.join(mech.joint_names)})")
    if out[0] == out[1]:
        raise ModelError(f"--vars {text}: the two variables must differ")
    return out[0], out[1]


def section_curves(mech: Mechanism, variables: tuple[int, int], q: Sequence[float] | None = None, *,
                   motions: MotionSet, order: int | None = None, window: float = 0.6,
                   step_size: float | None = None, max_steps: int = 400, tol: float | None = None) -> Section:
    """Trace the half-branches of V and of V^order from q0 until they leave the plotted window.

    Parameters
    ----------
    variables : (int, int)
        0-based joint indices of the projection plane.
    motions : MotionSet
        The candidate motions at ``q`` (:func:`pinlocal.motions.candidate_motions`, e.g. with
        ``steps=0``): their first points start the curves of V.  The plot does not run the analysis.
    order : int, optional
        ``nu`` of the plotted ``V^nu`` (default: the approximation order of the analysis the
        motions rest on, else 2).
    window : float
        Half-width of the square window in the two variables; tracing stops when a
        curve leaves it (or after ``max_steps`` points, or at ``|x| > 6 window``).
    step_size : float, optional
        Continuation step (default ``window / 60``).

    Returns
    -------
    Section
    """
    m = mech.substituted() if mech.parameters else mech
    a, b = variables
    h = step_size if step_size is not None else window / 60
    if order is None:
        order = int(motions.analysis.approximation_order) if motions.analysis is not None else 2

    def inside(x: np.ndarray) -> bool:
        return max(abs(x[a]), abs(x[b])) <= window and float(np.linalg.norm(x)) <= 6 * window

    curves: list[Curve] = []
    # V's half-branches come from the analysis at the order it needs (the plotted
    # V^order may be too low to separate them, e.g. the double-Watt at order 2)
    ms = motions
    true = LoopClosure.at(m, q)
    note = ms.note
    for mo in ms.motions:
        # the motion's own first point (on V, from its predictor) starts the long trace
        pred = _predictor_from(mo)
        tr = trace(true, pred, steps=max_steps, step_size=h, inside=inside)
        curves.append(Curve("V", mo.label, tr.x, tr.residuals, tr.complete, mo.tangent))
    trunc = TruncatedSystem.from_mechanism(m, order, q)
    starts = half_branch_starts(trunc, h, max_points=16)
    if len(starts) > 16:
        # a germ of dimension > 1 meets the sphere in a continuum, not in half-branches
        starts = starts[:0]
        note = (note + "; " if note else "") + f"V^{order} is not a curve here: not drawn"
    for k, p in enumerate(starts):
        tr = trace(trunc, (lambda s, p=p: p * (s / h)), steps=max_steps, step_size=h, inside=inside)
        curves.append(Curve("V^nu", f"V^{order} half-branch {k + 1}", tr.x, tr.residuals, tr.complete,
                            p / np.linalg.norm(p)))
    labels = (f"x{a + 1}", f"x{b + 1}")
    return Section(m.name, (a, b), labels, order, window, curves, note)


def _predictor_from(motion):
    """A predictor ``s -> x`` reproducing a motion's start: its first traced point when it has one."""
    if len(motion.q) > 1:
        p = motion.q[1] - motion.q[0]
        r = float(np.linalg.norm(p))
        return lambda s: p * (s / r)
    return motion.tangent


def save_figure(fig, out: str, flag: str = "", rect=None) -> str:
    """Write and close a matplotlib figure (tight layout within ``rect``); an unwritable path is one ModelError line."""
    import matplotlib.pyplot as plt
    fig.tight_layout(rect=rect)
    try:
        fig.savefig(out)
    except OSError as exc:
        raise ModelError(f"{flag}{out}: {exc.strerror or exc}") from None
    finally:
        plt.close(fig)
    return out


def curve_pairs(curves: Sequence[Curve]) -> list[list[int]]:
    """Half-branches of V that form one curve through q0 (one colour, one legend entry).

    ``+ker k`` with ``-ker k``; otherwise two half-branches with opposite tangent rays
    (a smooth branch) or with the same ray (a cusp); every other half-branch alone.
    """
    used: set[int] = set()
    out: list[list[int]] = []
    for i, c in enumerate(curves):
        if i in used:
            continue
        mate = None
        for j in range(i + 1, len(curves)):
            d = curves[j]
            if j in used or c.tangent is None or d.tangent is None:
                continue
            if c.label[:1] in "+-" and d.label[:1] in "+-" and c.label[1:] == d.label[1:]:
                mate = j
            elif not c.label[:1] in "+-" and abs(float(c.tangent @ d.tangent)) > 0.999:
                mate = j
            if mate is not None:
                break
        group = [i] if mate is None else [i, mate]
        used.update(group)
        out.append(group)
    return out


def tangent_ray(curve: Curve, variables: tuple[int, int], window: float) -> np.ndarray | None:
    """End point (2,) of the dotted tangent ray of a traced half-branch in the plotted plane.

    The first-order prediction ``x(s) = s t`` of the same half-branch, drawn up to
    the curve's own arclength ``s`` in joint space (clipped to the window): the ray
    and the curve agree near q0 and part where the curve bends out of its tangent.
    None when the tangent is unknown or its projection vanishes.
    """
    if curve.tangent is None or len(curve.x) < 2:
        return None
    t = np.asarray(curve.tangent, dtype=float)[list(variables)]
    s = float(np.sum(np.linalg.norm(np.diff(curve.x, axis=0), axis=1)))
    end = s * t
    top = float(np.max(np.abs(end)))
    if top <= 1e-9 * window:
        return None
    return end * min(1.0, window / top)


def draw_section(section: Section, mech: Mechanism, out: str, title: str | None = None) -> str:
    """Draw a :class:`Section` with matplotlib (Agg) to ``out`` (.png or .svg); returns ``out``.

    One colour per curve of V through q0 (:func:`curve_pairs`; colours never repeat,
    :func:`pinlocal.viz.primitives.palette`), each half-branch with its dotted tangent
    ray (:func:`tangent_ray`) in the same colour; V^nu dashed black.
    """
    ext = os.path.splitext(out)[1].lower()
    if ext not in (".png", ".svg"):
        raise ModelError(f"--out {out}: expected a .png or .svg file name")
    fig = section_figure(section, mech, title)
    return save_figure(fig, out, "--out ")


def section_figure(section: Section, mech: Mechanism, title: str | None = None):
    """The matplotlib figure of :func:`draw_section` (Agg backend)."""
    import matplotlib
    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt
    from .primitives import hex_color, palette

    a, b = section.variables
    names = mech.joint_names
    fig, ax = plt.subplots(figsize=(5.6, 5.0), dpi=120)
    R = section.window
    V = section.of_kind("V")
    pairs = curve_pairs(V)
    for group, col in zip(pairs, map(hex_color, palette(len(pairs)))):
        label = "V: " + " and ".join(V[i].label for i in group)
        if len(group) == 2 and V[group[0]].label[:1] in "+-":
            label = f"V: ±{V[group[0]].label[1:]}"
        for k, i in enumerate(group):
            c = V[i]
            ax.plot(c.x[:, a], c.x[:, b], "-", color=col, lw=2.0, label=label if k == 0 else None)
            end = tangent_ray(c, (a, b), R)
            if end is not None:
                ax.plot([0, end[0]], [0, end[1]], ":", color=col, lw=1.2)
    for k, c in enumerate(section.of_kind("V^nu")):
        ax.plot(c.x[:, a], c.x[:, b], "--", color="k", lw=1.0,
                label=f"$V^{{{section.order}}}$ (truncated series)" if k == 0 else None)
    ax.plot([0], [0], "o", color="k", ms=4)
    ax.set_xlim(-R, R)
    ax.set_ylim(-R, R)
    ax.set_xlabel(f"$x_{{{a + 1}}}$ (joint {names[a]})")
    ax.set_ylabel(f"$x_{{{b + 1}}}$ (joint {names[b]})")
    ax.set_aspect("equal", adjustable="box")
    ax.grid(True, lw=0.3)
    ax.set_title(title or f"{section.mechanism_name}\nprojection near $q_0$ (dotted: tangent rays, to first order)"
                 + ("\n" + textwrap.fill(section.note, 80) if section.note else ""), fontsize=9)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=7, loc="best")
    return fig


def draw_configurations(mech: Mechanism, configurations: Sequence[np.ndarray], labels: Sequence[str],
                        out: str, colors: Sequence[str] | None = None, title: str | None = None) -> str:
    """Draw a planar linkage at several configurations side by side (like the seed's fig. DoubleWattConfigs).

    Each panel shows the linkage at the reference ``q0`` in light grey and at
    one configuration in colour (bars between the joints of each body, placed
    by :func:`pinlocal.viz.geometry.body_placements`), in the plane orthogonal
    to the common joint axis.

    Raises
    ------
    UnsupportedError
        For a linkage whose joint axes are not all parallel (not planar).
    """
    from ..errors import UnsupportedError
    from .geometry import body_placements, joint_lines, linkage_geometry
    ext = os.path.splitext(out)[1].lower()
    if ext not in (".png", ".svg"):
        raise ModelError(f"{out}: expected a .png or .svg file name")
    m = mech.substituted() if mech.parameters else mech
    geom = linkage_geometry(m)
    if geom.normal is None:
        raise UnsupportedError("draw_configurations: only planar linkages (all joint axes parallel)")
    nrm = geom.normal
    e1 = np.cross(nrm, [0.0, 1.0, 0.0]) if abs(nrm[1]) < 0.9 else np.cross(nrm, [1.0, 0.0, 0.0])
    e1 /= np.linalg.norm(e1)
    if abs(nrm[2]) > 0.9:
        e1 = np.array([1.0, 0.0, 0.0])
    e2 = np.cross(nrm, e1)
    import matplotlib
    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt
    colors = list(colors) if colors is not None else _COLORS
    k = len(configurations)
    fig, axes = plt.subplots(1, k, figsize=(4.2 * k, 3.6), dpi=120, squeeze=False)
    bars = joint_lines(geom)

    def draw(ax, q, color, lw, z, names):
        G = body_placements(geom, m, q)
        pts = {}
        for i, a, b in bars:
            P = [G[i][:3, :3] @ geom.anchors[j] + G[i][:3, 3] for j in (a, b)]
            ground = geom.bodies[i].ground      # the frame: thin, so the moving links stand out
            ax.plot([P[0] @ e1, P[1] @ e1], [P[0] @ e2, P[1] @ e2], ":" if ground else "-",
                    color="#777777" if ground else color, lw=0.8 if ground else lw, zorder=z,
                    solid_capstyle="round")
            pts[a], pts[b] = P[0], P[1]
        for j, p in pts.items():
            ax.plot([p @ e1], [p @ e2], "o", color=color, ms=3.5, zorder=z + 1)
            if names:
                ax.annotate(m.joints[j].name, (p @ e1, p @ e2), xytext=(3, 3), textcoords="offset points",
                            fontsize=7)

    q0 = m.configuration()
    for ax, q, lab, col in zip(axes[0], configurations, labels, colors):
        draw(ax, q0, "#bbbbbb", 3.0, 1, False)
        draw(ax, np.asarray(q, dtype=float), col, 2.0, 3, True)
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_title(lab, fontsize=8)
        ax.axis("off")
    if title:
        fig.suptitle(title, fontsize=9)
    return save_figure(fig, out)
