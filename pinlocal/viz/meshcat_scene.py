"""meshcat scenes: the linkage at q0 and its candidate motions, served or as one offline HTML page.

Scene tree (all under ``/pinlocal``)::

    linkage/<body>/...          the linkage at q0 (bars, joint cylinders/boxes)
    labels/<joints>             joint labels (joints at one place share one label)
    motions/<A|B|...>/<body>/   one translucent copy per curve of V through q0, animated

The candidate motions (:func:`pinlocal.motions.candidate_motions`) are shown
as curves (:func:`pinlocal.viz.groups.motion_groups`): a smooth branch
through q0 (two opposite half-branches), a cusp curve, a single half-branch,
or at a regular point a kernel direction in both senses.  Each copy moves
along configurations traced on the TRUE c-space (Newton corrector onto
``f_l = I``): from q0 out along one half-branch, back through q0 and out
along the other.  ONE curve is shown at a time (distinct colours, never a
repeat); the legend of the static page has a radio button per curve, and
meshcat's "Scene" controls show/hide any folder.

Joint colours: magenta = the singular part (:func:`pinlocal.singular_part.singular_part`,
joints taking part in the rank drop ``rank J < d_max``), orange = in the
support of ``ker J(q0)`` (label with ``*``: can move to first order), dark
grey = locked to first order.  The legend says what kind of point q0 is.

The camera is fitted to the bounding box of the linkage over all traced
motions (:func:`pinlocal.viz.primitives.fit_view`), labels are placed without
overlaps in the view plane (:func:`pinlocal.viz.primitives.place_labels`).

Robots read from URDF/MJCF (``Mechanism.robot`` holding a Pinocchio model
with visual geometry) are drawn with their own meshes through Pinocchio's
meshcat visualizer; otherwise generated geometry.

The static page (``--html``) is meshcat's own ``Visualizer.static_html()``:
the viewer's JavaScript inlined and every scene command embedded as a
``data:`` URI.  :func:`network_references` lists any ``http(s)`` reference
other than XML namespace identifiers (which browsers never fetch).

In a notebook: ``IPython.display.HTML(scene_iframe(mech))`` (or
``build_scene(vis, ...)`` on your own ``meshcat.Visualizer`` /
``pinocchio.visualize.MeshcatVisualizer().viewer``).
"""
from __future__ import annotations

import contextlib
import os
import html as _html
import re
import signal
import sys
import time
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ..errors import ModelError
from ..mechanism import Mechanism
from ..motions import MotionSet
from ..singular_part import SingularPart
from . import primitives as pr
from .geometry import (LinkageGeometry, bar_radius, body_placements, drawn_points, joint_lines, joint_points,
                       linkage_geometry, robot_visuals, view_direction)
from .groups import MotionGroup, joint_labels, label_key, point_kind, scene_plan

__all__ = ["build_scene", "scene_html", "scene_iframe", "network_references", "serve_scene", "SceneInfo"]

# the linkage at q0 in quiet tones, so that the coloured copy of the shown curve stands out
_BODY_COLORS = [0xb8c4d0, 0xc8bca8, 0xb4c8b8, 0xc4b8c8, 0xd0c8b0]
_GROUND_COLOR = 0x6a6a6a
_MOBILE_JOINT = 0xff8800
_LOCKED_JOINT = 0x333333
_GHOST_OPACITY = 0.6

# XML namespace identifiers are names, not locations: browsers never fetch them
_NAMESPACES = ("http://www.w3.org/1999/xhtml", "http://www.w3.org/2000/svg", "http://www.w3.org/1998/Math/MathML",
               "http://www.w3.org/1999/xlink", "http://www.w3.org/XML/1998/namespace", "http://www.w3.org/2000/xmlns/")


@dataclass(frozen=True)
class SceneInfo:
    """What a scene shows (returned by :func:`build_scene`).

    Attributes
    ----------
    motions : MotionSet
    mobile_joints : list of int
        Joints in the support of ``ker J(q0)``.
    singular_joints : list of int
        The singular part (drawn in :data:`pinlocal.viz.primitives.HIGHLIGHT`).
    groups : list of MotionGroup
        The curves shown, in legend order; ``paths[k]`` is the scene folder of ``groups[k]``.
    paths : list of str
        Scene-tree folders of the curves; only ``paths[0]`` is visible initially.
    colors : list of int
        Colour of each curve (pairwise distinct).
    legend : list of (str, int or None)
        Lines of text, with the colour of the curve they describe.
    overlay : str
        The HTML legend with the curve selector (inserted by :func:`scene_html`).
    view : View
        The fitted camera.
    """

    motions: MotionSet | None
    mobile_joints: list[int]
    singular_joints: list[int]
    groups: list[MotionGroup]
    paths: list[str]
    colors: list[int]
    legend: list[tuple[str, int | None]]
    overlay: str
    view: pr.View


def _meshcat():
    try:
        import meshcat
        import meshcat.animation
        import meshcat.geometry as mg
        import meshcat.transformations as mtf
    except ImportError as exc:  # pragma: no cover - meshcat is a dependency
        raise ModelError(f"meshcat is not installed ({exc})") from None
    return meshcat, mg, mtf


# --------------------------------------------------------------------------
# generated geometry of screw models
# --------------------------------------------------------------------------

def _overlap(a, b, c, d, eps: float) -> bool:
    """Do segments ``ab`` and ``cd`` lie on one line and share more than a point?"""
    u = b - a
    L = float(np.linalg.norm(u))
    if L < eps:
        return False
    u = u / L
    for p in (c, d):
        if np.linalg.norm(np.cross(u, p - a)) > eps:
            return False
    tc, td = float(u @ (c - a)), float(u @ (d - a))
    return min(L, max(tc, td)) - max(0.0, min(tc, td)) > eps


def _layers(geom: LinkageGeometry, radius: float) -> np.ndarray:
    """Offsets of the bodies along the common axis of a planar linkage.

    Bodies whose bars overlap at the reference configuration (a folded
    linkage) get different layers (greedy colouring); the others share one.
    """
    off = np.zeros((len(geom.bodies), 3))
    if geom.normal is None:
        return off
    bars: dict[int, list[tuple[np.ndarray, np.ndarray]]] = {}
    for i, a, b in joint_lines(geom):
        bars.setdefault(i, []).append((geom.anchors[a], geom.anchors[b]))
    eps = 1e-6 * geom.scale
    layer: dict[int, int] = {}
    order = [geom.ground] + [i for i in range(len(geom.bodies)) if i != geom.ground]
    for i in order:
        taken = {layer[k] for k in layer
                 if any(_overlap(a, b, c, d, eps) for a, b in bars.get(i, []) for c, d in bars.get(k, []))}
        layer[i] = next(x for x in range(len(geom.bodies) + 1) if x not in taken)
        off[i] = geom.normal * (2.2 * radius * layer[i])
    return off


def _joint_color(j: int, mobile: set[int], singular: set[int]) -> int:
    return pr.HIGHLIGHT if j in singular else (_MOBILE_JOINT if j in mobile else _LOCKED_JOINT)


def _draw_linkage(vis, geom: LinkageGeometry, mech: Mechanism, root: str, mobile: set[int], singular: set[int],
                  color: int | None = None, opacity: float = 1.0) -> None:
    """Bars and joints of every body under ``root/<body>`` (reference geometry)."""
    r = bar_radius(geom)
    off = _layers(geom, r)
    for k, (i, a, b) in enumerate(joint_lines(geom)):
        body = geom.bodies[i]
        c = _GROUND_COLOR if body.ground else _BODY_COLORS[i % len(_BODY_COLORS)]
        pr.bar(vis[f"{root}/{body.name}/bar_{k}"], geom.anchors[a] + off[i], geom.anchors[b] + off[i],
               r * (0.6 if body.ground else 1.0), c if color is None else color, opacity)
    for j, joint in enumerate((*mech.joints, *mech.mimics)):      # mimic joints: coloured as their leader
        A, B = geom.joint_bodies[j]
        p, e = geom.anchors[j], geom.axes[j]
        v = j if j < mech.n else mech.mimics[j - mech.n].leader
        c = _joint_color(v, mobile, singular) if color is None else color
        node = vis[f"{root}/{geom.bodies[A].name}/joint_{joint.name}"]
        if joint.type == "prismatic":
            pr.joint_marker(node, p, e, "prismatic", r, 0.24 * geom.scale, c, opacity)
        else:
            lo = min(float(off[A] @ e), float(off[B] @ e)) - 2 * r
            hi = max(float(off[A] @ e), float(off[B] @ e)) + 2 * r
            pr.joint_marker(node, p + 0.5 * (lo + hi) * e, e, "revolute", 1.7 * r, hi - lo, c, opacity)


# --------------------------------------------------------------------------
# labels
# --------------------------------------------------------------------------

def _draw_labels(vis, points: np.ndarray, names: Sequence[str], mobile: set[int], view: pr.View,
                 height: float, clearance: float, n: int | None = None) -> list[tuple[list[int], str, np.ndarray]]:
    groups = joint_labels(points, names, mobile, 1e-6 * max(view.radius, 1e-12), n)
    anchors = np.array([points[js[0]] for js, _ in groups]).reshape(-1, 3)
    where = pr.place_labels(anchors, [t for _, t in groups], view.right, view.up, height, obstacles=points,
                            clearance=clearance)
    out = []
    for (js, text), pos in zip(groups, where):
        key = "_".join(names[j] for j in js)
        pr.text_label(vis[f"pinlocal/labels/{key}"], text, pos, height, up=view.up)
        out.append((js, text, pos))
    return out


# --------------------------------------------------------------------------
# robots with their own meshes
# --------------------------------------------------------------------------

def _robot_points(robot, vm, configurations: Sequence[np.ndarray]) -> np.ndarray:
    """Corners of every visual's local bounding box at the configurations (for the camera)."""
    import pinocchio as pin
    data = robot.model.createData()
    gdata = pin.GeometryData(vm)
    boxes = []
    for obj in vm.geometryObjects:
        try:
            obj.geometry.computeLocalAABB()
            lo, hi = np.array(obj.geometry.aabb_local.min_), np.array(obj.geometry.aabb_local.max_)
        except Exception:   # noqa: BLE001 - a primitive without a local box: its origin only
            lo = hi = np.zeros(3)
        boxes.append(np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])]))
    pts = []
    for q in configurations:
        pin.forwardKinematics(robot.model, data, robot.pin_configuration(q))
        pin.updateGeometryPlacements(robot.model, data, vm, gdata)
        for g, B in enumerate(boxes):
            M = gdata.oMg[g]
            pts.append(B @ M.rotation.T + M.translation)
    return np.vstack(pts)


def _robot_copy(vis, robot, vm, root: str, color=None):
    import warnings

    from pinocchio.visualize import MeshcatVisualizer
    viz = MeshcatVisualizer(robot.model, None, vm)
    viz.initViewer(viewer=vis)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        viz.loadViewerModel(rootNodeName=root, visual_color=color)
    return viz


def _robot_tracks(vis, ghost, robot, frames: np.ndarray, anim) -> None:
    import pinocchio as pin
    for f, q in enumerate(frames):
        pin.forwardKinematics(ghost.model, ghost.data, robot.pin_configuration(q))
        pin.updateGeometryPlacements(ghost.model, ghost.data, ghost.visual_model, ghost.visual_data)
        with anim.at_frame(vis, f) as frame:
            for gid, obj in enumerate(ghost.visual_model.geometryObjects):
                T = ghost.visual_data.oMg[gid].homogeneous.copy()
                T[:3, :3] = T[:3, :3] @ np.diag(obj.meshScale)
                frame[ghost.getViewerNodeName(obj, pin.GeometryType.VISUAL)].set_transform(T)


# --------------------------------------------------------------------------
# the scene
# --------------------------------------------------------------------------

def build_scene(vis, mech: Mechanism, q: Sequence[float] | None = None, motions: MotionSet | None = None,
                fps: int = 24, singular: SingularPart | None = None, analysis=None) -> SceneInfo:
    """Draw the linkage at ``q`` and animate the curves of its candidate motions in a meshcat ``Visualizer``.

    Parameters
    ----------
    vis : meshcat.Visualizer or pinocchio.visualize.MeshcatVisualizer
        Any visualizer: one of :func:`scene_html`, your own, or a Pinocchio
        ``MeshcatVisualizer`` after ``initViewer`` (its ``.viewer`` is used).
        Everything is drawn under ``/pinlocal``.
    mech : Mechanism
    q : array_like (n,), optional
        Configuration shown (default ``mech.q0``); it must close the loops.
    motions : MotionSet, optional
        From :func:`pinlocal.motions.candidate_motions` (computed if None).
    fps : int
        Animation frame rate.
    singular : SingularPart, optional
        The singular joints to highlight (computed by :func:`pinlocal.singular_part.singular_part` if None).
    analysis : Analysis, optional
        The analysis the motions rest on: the curves are checked against its components.

    Returns
    -------
    SceneInfo
    """
    meshcat, _, _ = _meshcat()
    if not hasattr(vis, "set_object") and hasattr(vis, "viewer"):
        vis = vis.viewer                 # a Pinocchio MeshcatVisualizer: draw on its meshcat viewer
    plan = scene_plan(mech, q, motions, singular, analysis)
    m, q0, motions, singular = plan.mechanism, plan.q0, plan.motions, plan.singular
    mobile, sing, groups, skipped, colors = set(plan.mobile), set(singular.joints), plan.groups, plan.skipped, plan.colors
    paths = [f"pinlocal/motions/{g.label}" for g in groups]
    vis["pinlocal"].delete()
    anim = meshcat.animation.Animation(default_framerate=fps)
    geom = linkage_geometry(m)
    every = np.vstack([q0[None, :]] + [g.frames for g in groups])
    robot = robot_visuals(mech)
    if robot is not None:
        rb, vm = robot
        view = pr.fit_view(_robot_points(rb, vm, every[:: max(1, len(every) // 40)]), view_direction(geom))
        pr.apply_view(vis, view)
        _robot_copy(vis, rb, vm, "pinlocal/linkage").display(rb.pin_configuration(q0))
        for g, c, path in zip(groups, colors, paths):
            ghost = _robot_copy(vis, rb, vm, path, [*pr.rgb(c), _GHOST_OPACITY])
            ghost.display(rb.pin_configuration(q0))
            _robot_tracks(vis, ghost, rb, g.frames, anim)
        _robot_joint_marks(vis, m, geom, q0, mobile, sing, view)
    else:
        # joint points only: margin for the joint cylinders and the perspective of the tilted view
        view = pr.fit_view(np.vstack([drawn_points(m, geom, x) for x in every]), view_direction(geom), margin=1.25)
        pr.apply_view(vis, view)
        _draw_linkage(vis, geom, m, "pinlocal/linkage", mobile, sing)
        G0 = body_placements(geom, m, q0)
        for i, b in enumerate(geom.bodies):
            vis[f"pinlocal/linkage/{b.name}"].set_transform(G0[i])
        for g, c, path in zip(groups, colors, paths):
            _draw_linkage(vis, geom, m, path, mobile, sing, color=c, opacity=_GHOST_OPACITY)
            for i, b in enumerate(geom.bodies):
                vis[f"{path}/{b.name}"].set_transform(G0[i])
                pr.track(anim, vis, f"{path}/{b.name}", [body_placements(geom, m, x)[i] for x in g.frames])
    marker = 1.7 * bar_radius(geom) if robot is None else 0.03 * view.radius
    _draw_labels(vis, drawn_points(m, geom, q0), m.joint_names + [mi.name for mi in m.mimics], mobile, view,
                 0.07 * view.radius, marker, m.n)
    for path in paths[1:]:
        vis[path].set_property("visible", False)
    if groups:
        vis.set_animation(anim, play=True, repetitions=100000)
    legend, overlay = _legend(m, motions, groups, colors, skipped, mobile, sing, singular)
    return SceneInfo(motions, sorted(mobile), sorted(sing), groups, paths, colors, legend,
                     overlay + pr.selector_script(paths), view)


def _robot_joint_marks(vis, m: Mechanism, geom: LinkageGeometry, q0: np.ndarray, mobile: set[int],
                       sing: set[int], view: pr.View) -> None:
    """Small spheres at the joints of a robot drawn with its meshes (colour: singular / mobile / locked)."""
    P = joint_points(m, geom, q0)
    for j, p in enumerate(P):
        pr.sphere(vis[f"pinlocal/joints/{m.joint_names[j]}"], p, 0.03 * view.radius, _joint_color(j, mobile, sing))


def _legend(m: Mechanism, motions: MotionSet, groups: list[MotionGroup], colors: list[int], skipped: list[str],
            mobile: set[int], sing: set[int], singular: SingularPart) -> tuple[list, str]:
    """Legend lines (text, colour) and the HTML overlay with one radio button per curve."""
    names = m.joint_names

    def joints(js) -> str:
        js = sorted(js)
        return ",".join(names[j] for j in js) if len(js) <= 12 else f"{len(js)} of {m.n} joints"

    rows: list[tuple[str, int | None]] = [(point_kind(motions), None),
                                          (f"rank J = {motions.rank} of n = {m.n}; * = joint in supp ker J "
                                           f"(orange)", None)]
    if sing:
        rows.append((f"magenta: singular part, rank drop {singular.defect} "
                     f"(joints {joints(sing)})", pr.HIGHLIGHT))
    key = label_key(names)
    if key:
        rows.append((key, None))
    if motions.note:
        rows.append((motions.note, None))
    rows.extend((t, None) for t in skipped)
    if not groups:
        rows.append(("no motion to show (isolated point, or nothing could be traced)", None))
    selector = [(f"{g.label}: {g.kind}; moves {joints(g.moving)}", c) for g, c in zip(groups, colors)]
    footer = ("one curve at a time: pick it here (or Open Controls -> Scene -> pinlocal -> motions); "
              "Animations: play, pause, time") if groups else ""
    overlay = pr.legend_html(rows, title=m.name, footer=footer, selector=selector)
    return [(m.name, None)] + rows + selector, overlay


# --------------------------------------------------------------------------
# static page and command
# --------------------------------------------------------------------------

def network_references(html: str) -> list[str]:
    """``http(s)://`` references in a page other than XML namespace identifiers (never fetched)."""
    refs = re.findall(r"""https?://[^\s"'<>)\\]*""", html)
    return sorted({r for r in refs if not any(r.startswith(ns) for ns in _NAMESPACES)})


@contextlib.contextmanager
def _visualizer(quiet: bool = False):
    """A meshcat Visualizer with its own zmq/web server on loopback, shut down afterwards.

    meshcat prints its URL on stdout: it goes to stderr, or nowhere when ``quiet``
    (the static page never needs the server's URL).
    """
    meshcat, _, _ = _meshcat()
    with contextlib.redirect_stdout(open(os.devnull, "w") if quiet else sys.stderr) as sink:
        vis = meshcat.Visualizer()
    if quiet:
        sink.close()
    try:
        yield vis
    finally:
        proc = getattr(vis.window, "server_proc", None)
        if proc is not None:
            proc.kill()
            proc.wait()


def scene_html(mech: Mechanism, q: Sequence[float] | None = None, motions: MotionSet | None = None,
               **options) -> str:
    """The self-contained static meshcat page of :func:`build_scene` (no network references).

    The legend of :class:`SceneInfo` (kind of point, singular part, one radio
    button per curve) is added as an HTML overlay.

    Raises
    ------
    RuntimeError
        If the page refers to a network resource (it would not work offline).
    """
    decorate = options.pop("decorate", None)
    with _visualizer(quiet=True) as vis:
        info = build_scene(vis, mech, q, motions, **options)
        extra = decorate(vis, info)[1] if decorate is not None else ""
        html = pr.static_page(vis, info.overlay + extra)
    refs = network_references(html)
    if refs:
        raise RuntimeError(f"static page refers to network resources: {refs[:3]}")
    return html


def scene_iframe(mech: Mechanism, q: Sequence[float] | None = None, motions: MotionSet | None = None,
                 height: int = 520, **options) -> str:
    """:func:`scene_html` as one ``<iframe srcdoc=...>`` for a notebook cell (``IPython.display.HTML``).

    The page runs in its own frame, so several scenes in one notebook do not interfere.
    """
    page = scene_html(mech, q, motions, **options)
    # inside a <div>: IPython warns ("Consider using IPython.display.IFrame") about HTML that starts with <iframe
    return (f'<div class="pinlocal-scene"><iframe srcdoc="{_html.escape(page, quote=True)}" '
            f'style="width:100%;height:{int(height)}px;border:1px solid #ddd" sandbox="allow-scripts"></iframe></div>')


def serve_scene(mech: Mechanism, q: Sequence[float] | None, motions: MotionSet, decorate=None) -> None:
    """Serve :func:`build_scene` in a local meshcat server until Ctrl-C / SIGTERM (prints the URL on stdout).

    ``decorate(vis, info)``, optional, draws more layers (e.g. the actuation) and returns legend rows.
    """
    with _visualizer() as vis:
        info = build_scene(vis, mech, q, motions)
        rows = decorate(vis, info)[0] if decorate is not None else []
        for text, _ in info.legend + rows:
            print(text, file=sys.stderr)
        # meshcat's server runs in its own session: on SIGTERM as on Ctrl-C, leave through
        # the context manager so that the server is stopped too (installed before the URL is
        # printed: a client may terminate us as soon as it has read it)
        previous = signal.signal(signal.SIGTERM, _interrupt)
        print(vis.url(), flush=True)
        print("serving the scene; press Ctrl-C to stop", file=sys.stderr, flush=True)
        try:
            while True:
                time.sleep(3600)
        except KeyboardInterrupt:
            pass
        finally:
            signal.signal(signal.SIGTERM, previous)


def _interrupt(signum, frame):  # pragma: no cover - runs in the serving process
    raise KeyboardInterrupt
