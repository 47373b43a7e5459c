"""meshcat scenes: the linkage at q0 and its candidate motions, served or as one offline HTML page.

Scene tree (all under ``/pinlocal``)::

    linkage/<body>/...          the linkage at q0 (bars, joint cylinders/boxes, joint labels)
    motions/<label>/<body>/...  one translucent copy per candidate motion, animated

Each candidate motion (:func:`pinlocal.motions.candidate_motions`: a real
half-branch of V, or at a regular point a direction of a basis of ker J with
either sign) is a copy of the linkage animated along configurations traced on
the TRUE c-space (predictor from the branch, Newton corrector onto
``f_l = I``), out from q0 and back.  All motions play together in one meshcat
animation; each is a folder of the scene tree, so it can be shown or hidden
on its own in meshcat's "Scene" controls.  The legend (model, rank, type,
what each motion moves) is an HTML overlay of the static page, and is
printed on stderr when serving.

Joint labels: the joint name, with ``*`` when the joint's variable is in the
support of ``ker J(q0)`` (its column of J takes part in a linear dependency,
so it can move to first order); joints without ``*`` are locked to first
order.  Their cylinders are orange (``*``) or dark grey.

Robots read from URDF/MJCF (``Mechanism.robot`` holding a Pinocchio model
with visual geometry) are drawn with their own meshes through Pinocchio's
meshcat visualizer when the loader provides them; otherwise generated geometry.

The static page (``--html``) is meshcat's own ``Visualizer.static_html()``:
the viewer's JavaScript inlined and every scene command embedded as a
``data:`` URI.  :func:`network_references` lists any ``http(s)`` reference
other than XML namespace identifiers (which browsers never fetch).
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
from ..motions import MotionSet, candidate_motions
from .geometry import LinkageGeometry, body_placements, joint_lines, linkage_geometry

__all__ = ["build_scene", "scene_html", "network_references", "show_command", "SceneInfo"]

_BODY_COLORS = [0x4c72b0, 0x55a868, 0x8172b2, 0xccb974, 0x64b5cd, 0x8c8c8c, 0xdd8452, 0x937860, 0xda8bc3]
_MOTION_COLORS = [0xd62728, 0x1f77b4, 0x2ca02c, 0x9467bd, 0xff7f0e, 0x17becf, 0xe377c2, 0xbcbd22]
_GROUND_COLOR = 0x7f7f7f
_SHOWN = 4            # motions visible when the page opens (the others are listed and can be ticked)
_MOBILE_JOINT = 0xff8800
_LOCKED_JOINT = 0x333333

# XML namespace identifiers are names, not locations: browsers never fetch them
_NAMESPACES = ("http://www.w3.org/1999/xhtml", "http://www.w3.org/2000/svg", "http://www.w3.org/1998/Math/MathML",
               "http://www.w3.org/1999/xlink", "http://www.w3.org/XML/1998/namespace", "http://www.w3.org/2000/xmlns/")


@dataclass(frozen=True)
class SceneInfo:
    """What a scene shows (returned by :func:`build_scene`)."""

    motions: MotionSet | None
    mobile_joints: list[int]
    paths: list[str]                      # scene-tree folders of the motions
    legend: list[tuple[str, int | None]]  # lines of text, with the colour of the motion they describe


# --------------------------------------------------------------------------
# meshcat elements missing from meshcat-python 0.3.2 (the viewer supports them)
# --------------------------------------------------------------------------

def _meshcat():
    try:
        import meshcat
        import meshcat.animation
        import meshcat.geometry as mg
        import meshcat.transformations as mtf
    except ImportError as exc:  # pragma: no cover - meshcat is a dependency
        raise ModelError(f"meshcat is not installed ({exc})") from None
    return meshcat, mg, mtf


def _text_sprite(text: str, font_size: int = 40):
    """A camera-facing text label: a three.js Sprite with the viewer's ``_text`` canvas texture."""
    _, mg, _ = _meshcat()

    class TextTexture(mg.Texture):
        def __init__(self, text, font_size=40, font_face="sans-serif"):
            super().__init__()
            self.text, self.font_size, self.font_face = text, font_size, font_face

        def lower(self, object_data):
            return {"uuid": self.uuid, "type": "_text", "text": self.text,
                    "font_size": self.font_size, "font_face": self.font_face}

    class SpriteMaterial(mg.GenericMaterial):
        _type = "SpriteMaterial"

    class Sprite(mg.Object):
        _type = "Sprite"

    return Sprite(mg.Box([1, 1, 1]), SpriteMaterial(map=TextTexture(text, font_size), transparent=True))


def _segment_transform(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Transform taking a y-axis cylinder centred at 0 (three.js convention) onto segment ``a b``."""
    d = b - a
    L = float(np.linalg.norm(d))
    y = d / L
    ref = np.array([1.0, 0.0, 0.0]) if abs(y[0]) < 0.9 else np.array([0.0, 0.0, 1.0])
    x = np.cross(y, ref)
    x /= np.linalg.norm(x)
    z = np.cross(x, y)
    T = np.eye(4)
    T[:3, 0], T[:3, 1], T[:3, 2] = x, y, z
    T[:3, 3] = (a + b) / 2
    return T


# --------------------------------------------------------------------------
# drawing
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


def _sizes(geom: LinkageGeometry) -> tuple[float, float]:
    """Bar radius and label size: a fraction of the linkage size, capped by the typical link length."""
    lengths = [float(np.linalg.norm(geom.anchors[a] - geom.anchors[b])) for _, a, b in joint_lines(geom)]
    typical = float(np.median(lengths)) if lengths else geom.scale
    return min(0.025 * geom.scale, 0.08 * typical), min(0.32 * geom.scale, 1.2 * typical)


def _draw_linkage(vis, geom: LinkageGeometry, mech: Mechanism, root: str, mobile: set[int],
                  color: int | None = None, opacity: float = 1.0, labels: bool = True) -> None:
    """Bars, joints and labels of every body under ``root/<body>`` (reference geometry)."""
    _, mg, mtf = _meshcat()
    r, S = _sizes(geom)
    off = _layers(geom, r)

    def mat(c):
        return mg.MeshPhongMaterial(color=c if color is None else color, opacity=opacity,
                                    transparent=opacity < 1)

    for k, (i, a, b) in enumerate(joint_lines(geom)):
        body = geom.bodies[i]
        pa, pb = geom.anchors[a] + off[i], geom.anchors[b] + off[i]
        c = _GROUND_COLOR if body.ground else _BODY_COLORS[i % len(_BODY_COLORS)]
        node = vis[f"{root}/{body.name}/bar_{k}"]
        node.set_object(mg.Cylinder(float(np.linalg.norm(pb - pa)), r * (0.6 if body.ground else 1.0)), mat(c))
        node.set_transform(_segment_transform(pa, pb))
    for j, joint in enumerate(mech.joints):
        A, B = geom.joint_bodies[j]
        c = _MOBILE_JOINT if j in mobile else _LOCKED_JOINT
        p, e = geom.anchors[j], geom.axes[j]
        node = vis[f"{root}/{geom.bodies[A].name}/joint_{joint.name}"]
        if joint.type == "prismatic":
            T = _segment_transform(p - 0.12 * geom.scale * e, p + 0.12 * geom.scale * e)
            node.set_object(mg.Box([2.2 * r, 0.24 * geom.scale, 2.2 * r]), mat(c))
        else:
            lo = min(float(off[A] @ e), float(off[B] @ e)) - 2 * r
            hi = max(float(off[A] @ e), float(off[B] @ e)) + 2 * r
            T = _segment_transform(p + lo * e, p + hi * e)
            node.set_object(mg.Cylinder(hi - lo, 1.7 * r), mat(c))
        node.set_transform(T)
        if labels:
            lab = vis[f"{root}/{geom.bodies[A].name}/label_{joint.name}"]
            lab.set_object(_text_sprite(joint.name + ("*" if j in mobile else "")))
            side = np.cross(e, [0.0, 0.0, 1.0]) if abs(e[2]) < 0.9 else np.array([0.0, 1.0, 0.0])
            side = side / np.linalg.norm(side)
            pos = p + off[B] + 0.09 * geom.scale * side + 3 * r * e
            lab.set_transform(mtf.translation_matrix(pos) @ np.diag([S, S, S, 1.0]))


def _set_camera(vis, geom: LinkageGeometry) -> None:
    """Centre the linkage at the origin (the orbit target) and look at it from its normal."""
    _, _, mtf = _meshcat()
    centre = geom.anchors.mean(axis=0) if len(geom.anchors) else np.zeros(3)
    vis["pinlocal"].set_transform(mtf.translation_matrix(-centre))
    d = 0.95 * geom.scale
    if geom.normal is not None and abs(geom.normal[2]) > 0.9:
        view = np.array([0.0, -0.3, 1.0])            # planar in xy: from above, slightly tilted
    elif geom.normal is not None:
        view = geom.normal + np.array([0.0, 0.0, 0.3])
    else:
        view = np.array([0.6, -1.0, 0.7])
    view = d * view / np.linalg.norm(view)
    # the camera lives in meshcat's y-up "rotated" frame: (x, y, z)_world -> (x, z, -y)
    vis["/Cameras/default/rotated/<object>"].set_property("position", [float(view[0]), float(view[2]), float(-view[1])])
    vis["/Grid"].set_property("visible", False)
    vis["/Axes"].set_property("visible", False)


def _robot_visuals(mech: Mechanism):
    """``(robot, visual_model)`` when the mechanism is a robot with mesh geometry, else None."""
    robot = getattr(mech, "robot", None)
    if robot is None or not hasattr(robot, "visual_model") or not hasattr(robot, "pin_configuration"):
        return None
    try:
        vm = robot.visual_model()
    except Exception as exc:   # noqa: BLE001 - meshes missing: fall back to generated geometry
        print(f"pinlocal: robot meshes unavailable ({exc}); drawing generated geometry", file=sys.stderr)
        return None
    if vm is None or len(vm.geometryObjects) == 0:
        return None
    return robot, vm


def _robot_scene(vis, robot, vm, q0: np.ndarray, motions: MotionSet, anim) -> None:
    """The robot's own meshes through Pinocchio's meshcat visualizer; motions as coloured copies."""
    import warnings

    import pinocchio as pin
    from pinocchio.visualize import MeshcatVisualizer

    def loaded(root: str, color=None):
        viz = MeshcatVisualizer(robot.model, None, vm)
        viz.initViewer(viewer=vis)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            viz.loadViewerModel(rootNodeName=root, visual_color=color)
        return viz

    viz = loaded("pinlocal/linkage")
    viz.display(robot.pin_configuration(q0))
    for k, mo in enumerate(motions.motions):
        c = _MOTION_COLORS[k % len(_MOTION_COLORS)]
        rgba = [((c >> 16) & 255) / 255, ((c >> 8) & 255) / 255, (c & 255) / 255, 0.55]
        folder = f"pinlocal/motions/{mo.label.replace(' ', '_')}"
        ghost = loaded(folder, rgba)
        ghost.display(robot.pin_configuration(q0))
        frames = list(range(len(mo.q))) + list(range(len(mo.q) - 2, 0, -1))
        for f, row in enumerate(frames):
            pin.forwardKinematics(ghost.model, ghost.data, robot.pin_configuration(mo.q[row]))
            pin.updateGeometryPlacements(ghost.model, ghost.data, ghost.visual_model, ghost.visual_data)
            with anim.at_frame(vis, f) as frame:
                for gid, obj in enumerate(ghost.visual_model.geometryObjects):
                    T = ghost.visual_data.oMg[gid].homogeneous.copy()
                    T[:3, :3] = T[:3, :3] @ np.diag(obj.meshScale)
                    frame[ghost.getViewerNodeName(obj, pin.GeometryType.VISUAL)].set_transform(T)


def _robot_labels(vis, m: Mechanism, q0: np.ndarray, mobile: set[int]) -> None:
    """Joint names (``*``: in supp ker J) at the joints' places at q0, from the screws."""
    _, _, mtf = _meshcat()
    geom = linkage_geometry(m)
    G = body_placements(geom, m, q0)
    _, S = _sizes(geom)
    for j, joint in enumerate(m.joints):
        a = geom.joint_bodies[j][0]
        p = G[a][:3, :3] @ geom.anchors[j] + G[a][:3, 3]
        node = vis[f"pinlocal/labels/{joint.name}"]
        node.set_object(_text_sprite(joint.name + ("*" if j in mobile else ""), 28))
        node.set_transform(mtf.translation_matrix(p) @ np.diag([S, S, S, 1.0]))


def _robot_camera(vis, robot, vm, q0: np.ndarray) -> None:
    import pinocchio as pin
    data = robot.model.createData()
    gdata = pin.GeometryData(vm)
    pin.forwardKinematics(robot.model, data, robot.pin_configuration(q0))
    pin.updateGeometryPlacements(robot.model, data, vm, gdata)
    P = np.array([gdata.oMg[i].translation for i in range(len(vm.geometryObjects))])
    d = 2.5 * max(float(np.max(np.ptp(P, axis=0))) if len(P) > 1 else 0.0, 0.1)
    _, _, mtf = _meshcat()
    vis["pinlocal"].set_transform(mtf.translation_matrix(-P.mean(axis=0)))
    view = d * np.array([0.6, -1.0, 0.5]) / np.linalg.norm([0.6, -1.0, 0.5])
    vis["/Cameras/default/rotated/<object>"].set_property("position", [float(view[0]), float(view[2]), float(-view[1])])
    vis["/Grid"].set_property("visible", False)


def build_scene(vis, mech: Mechanism, q: Sequence[float] | None = None, motions: MotionSet | None = None,
                fps: int = 24) -> SceneInfo:
    """Draw the linkage at ``q`` and animate its candidate motions in a meshcat ``Visualizer``.

    Parameters
    ----------
    vis : meshcat.Visualizer
    mech : Mechanism
    q : array_like (n,), optional
        Configuration shown (default ``mech.q0``); it must close the loops.
    motions : MotionSet, optional
        From :func:`pinlocal.motions.candidate_motions` (computed if None).
    fps : int
        Animation frame rate; each motion plays out along its traced configurations and back.

    Returns
    -------
    SceneInfo
    """
    meshcat, mg, mtf = _meshcat()
    m = mech.substituted() if mech.parameters else mech
    q0 = m.configuration(q)
    m.require_closed(q0)
    if motions is None:
        motions = candidate_motions(m, q0)
    N = motions.kernel
    mobile = {j for j in range(m.n) if N.shape[1] and float(np.max(np.abs(N[j]))) > 1e-8}
    vis["pinlocal"].delete()
    anim = meshcat.animation.Animation(default_framerate=fps)
    robot = _robot_visuals(mech)
    if robot is not None:
        _robot_camera(vis, robot[0], robot[1], q0)
        _robot_scene(vis, robot[0], robot[1], q0, motions, anim)
        _robot_labels(vis, m, q0, mobile)
        return _finish(vis, m, motions, anim, mobile,
                       [f"pinlocal/motions/{mo.label.replace(' ', '_')}" for mo in motions.motions])
    geom = linkage_geometry(m)
    _set_camera(vis, geom)
    _draw_linkage(vis, geom, m, "pinlocal/linkage", mobile)
    G0 = body_placements(geom, m, q0)
    for i, b in enumerate(geom.bodies):
        vis[f"pinlocal/linkage/{b.name}"].set_transform(G0[i])

    paths = []
    for k, mo in enumerate(motions.motions):
        color = _MOTION_COLORS[k % len(_MOTION_COLORS)]
        folder = f"pinlocal/motions/{mo.label.replace(' ', '_')}"
        paths.append(folder)
        _draw_linkage(vis, geom, m, folder, mobile, color=color, opacity=0.55, labels=False)
        frames = list(range(len(mo.q))) + list(range(len(mo.q) - 2, 0, -1))   # out and back
        for f, row in enumerate(frames):
            G = body_placements(geom, m, mo.q[row])
            with anim.at_frame(vis, f) as frame:
                for i, b in enumerate(geom.bodies):
                    frame[f"{folder}/{b.name}"].set_transform(G[i])
        for i, b in enumerate(geom.bodies):
            vis[f"{folder}/{b.name}"].set_transform(G0[i])
    return _finish(vis, m, motions, anim, mobile, paths)


def _finish(vis, m: Mechanism, motions: MotionSet, anim, mobile: set[int], paths: list[str]) -> SceneInfo:
    """Legend lines and the animation of all motions."""
    legend_lines = [f"{m.name}", f"rank J = {motions.rank} of n = {m.n};  * : joint in supp ker J"]
    legend_colors: list[int | None] = [None, None]
    if motions.type:
        legend_lines.append(f"type: {motions.type}, local DOF {motions.local_dof}")
        legend_colors.append(None)
    if motions.note:
        legend_lines.append(motions.note)
        legend_colors.append(None)
    for k, mo in enumerate(motions.motions):
        color = _MOTION_COLORS[k % len(_MOTION_COLORS)]
        mj = mo.moving_joints()
        moving = (",".join(m.joints[j].name for j in mj) if len(mj) <= 12
                  else f"{len(mj)} of {m.n} joints")
        legend_lines.append(f"{mo.label}{'' if mo.smooth is None else (' smooth' if mo.smooth else ' non-smooth')}"
                            f": moves {moving}")
        legend_colors.append(color)
    if not motions.motions:
        legend_lines.append("no candidate motion (isolated or not traceable)")
        legend_colors.append(None)
    for path in paths[_SHOWN:]:
        vis[path].set_property("visible", False)
    if len(paths) > _SHOWN:
        legend_lines.append(f"motions after the first {_SHOWN} are hidden: tick them under Scene")
        legend_colors.append(None)
    if motions.motions:
        vis.set_animation(anim, play=True, repetitions=100000)
    return SceneInfo(motions, sorted(mobile), paths, list(zip(legend_lines, legend_colors)))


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


def _legend_html(legend: list[tuple[str, int | None]]) -> str:
    """A small fixed overlay with the legend (plain HTML, inline style)."""
    rows = []
    for text, c in legend:
        sw = (f'<span style="display:inline-block;width:10px;height:10px;margin-right:6px;'
              f'background:#{c:06x}"></span>' if c is not None else "")
        rows.append(f"<div>{sw}{_html.escape(text)}</div>")
    return ('<div id="pinlocal-legend" style="position:absolute;left:8px;top:8px;z-index:10;'
            'font:13px sans-serif;background:rgba(255,255,255,0.85);padding:6px 8px;border-radius:4px;'
            'pointer-events:none">' + "".join(rows) +
            '<div style="color:#555;margin-top:4px">Open Controls &rarr; Scene &rarr; pinlocal &rarr; motions: '
            'show/hide each motion; Animations: play, pause, time</div></div>')


def scene_html(mech: Mechanism, q: Sequence[float] | None = None, motions: MotionSet | None = None,
               **options) -> str:
    """The self-contained static meshcat page of :func:`build_scene` (no network references).

    The legend of :class:`SceneInfo` is added as an HTML overlay.

    Raises
    ------
    RuntimeError
        If the page refers to a network resource (it would not work offline).
    """
    with _visualizer(quiet=True) as vis:
        info = build_scene(vis, mech, q, motions, **options)
        html = vis.static_html()
    k = html.rfind("</body>")
    if k >= 0:
        html = html[:k] + _legend_html(info.legend) + html[k:]
    refs = network_references(html)
    if refs:
        raise RuntimeError(f"static page refers to network resources: {refs[:3]}")
    return html


def show_command(mech: Mechanism, args, q: Sequence[float] | None) -> int:
    """``pinlocal show MODEL [--html OUT.html] [--order N] [--steps K] [--step H] [--at Q] [--assemble]``."""
    steps = getattr(args, "steps", None) or 30
    step = getattr(args, "step", None) or 0.025
    if steps < 1 or not step > 0:
        raise ModelError(f"{args.model}: --steps must be >= 1 and --step > 0")
    out = None
    if getattr(args, "html", None):
        try:   # refuse an unwritable page before the tracing, not after it
            out = open(args.html, "w", encoding="utf-8")
        except OSError as exc:
            raise ModelError(f"--html {args.html}: {exc.strerror}") from None
    motions = candidate_motions(mech, q, order=getattr(args, "order", None), tol=getattr(args, "tol", None),
                                steps=steps, step_size=step)
    for mo in motions.motions:
        worst = float(np.max(mo.residuals))
        print(f"{mo.label}: {len(mo.q) - 1} steps, closure residual <= {worst:.1e}"
              f"{'' if mo.complete else ' (stopped early)'}", file=sys.stderr)
    if out is not None:
        with out:
            out.write(scene_html(mech, q, motions))
        print(args.html)
        return 0
    with _visualizer() as vis:
        info = build_scene(vis, mech, q, motions)
        for text, _ in info.legend:
            print(text, file=sys.stderr)
        print(vis.url(), flush=True)
        print("serving the scene; press Ctrl-C to stop", file=sys.stderr, flush=True)
        # meshcat's server runs in its own session: on SIGTERM as on Ctrl-C, leave through
        # the context manager so that the server is stopped too
        previous = signal.signal(signal.SIGTERM, _interrupt)
        try:
            while True:
                time.sleep(3600)
        except KeyboardInterrupt:
            pass
        finally:
            signal.signal(signal.SIGTERM, previous)
    return 0


def _interrupt(signum, frame):  # pragma: no cover - runs in the serving process
    raise KeyboardInterrupt
