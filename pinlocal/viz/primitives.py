"""Scene primitives shared by every page pinlocal writes (analysis scenes, actuation, scan paths).

A small drawing vocabulary on a ``meshcat.Visualizer`` (a node ``vis[path]``),
in world coordinates (z up, metres or the model's unit):

* :func:`palette` -- ``k`` distinct colours (never a repeat), :data:`HIGHLIGHT`
  for the singular part, :func:`hex_color` / :func:`rgb` conversions;
* :func:`bar`, :func:`joint_marker`, :func:`arrow`, :func:`frame_axes`,
  :func:`polyline`, :func:`sphere` -- geometry under one node;
* :func:`text_label` -- a camera-facing text sprite drawn on top of the scene;
  :func:`place_labels` -- label positions without overlaps in the view plane;
* :class:`View` / :func:`fit_view` / :func:`apply_view` -- the camera fitted to
  a bounding box (the scene is translated so that the box centre is the orbit
  target, the viewer's grid and axes are hidden, a light background is set);
* :func:`track` -- one animation track of rigid placements;
* :func:`static_page` -- meshcat's self-contained page with an HTML overlay
  (legend, motion selector); :func:`selector_script` -- radio buttons that show
  exactly one of several scene folders.

Every function takes plain numbers and numpy arrays: no mechanism, no analysis.
"""
from __future__ import annotations

import colorsys
import html as _html
import json
from dataclasses import dataclass
from typing import Sequence

import numpy as np

__all__ = ["HIGHLIGHT", "palette", "hex_color", "rgb", "segment_transform", "bar", "joint_marker", "arrow",
           "frame_axes", "polyline", "sphere", "text_label", "place_labels", "View", "fit_view",
           "apply_view", "track", "static_page", "selector_script", "legend_html"]

HIGHLIGHT = 0xe6007e                  # the singular part: magenta, in no palette
_BASE = [0x1f77b4, 0x2ca02c, 0xd62728, 0x9467bd, 0x17becf, 0x8c564b, 0xbcbd22, 0xff7f0e, 0x393b79,
         0x637939, 0x7b4173, 0x6baed6, 0xe6550d, 0x31a354, 0x843c39, 0x000000]
TEXT_CANVAS = 256                     # meshcat draws "_text" textures on a 256 x 256 canvas


def palette(k: int) -> list[int]:
    """``k`` pairwise distinct colours (0xRRGGBB): 16 hand-picked ones, then golden-angle hues."""
    out = list(_BASE[:k])
    i = 0
    while len(out) < k:
        h = (0.11 + 0.618034 * i) % 1.0
        c = colorsys.hsv_to_rgb(h, 0.85 if i % 2 else 0.6, 0.75 if i % 3 else 0.95)
        v = int(c[0] * 255) << 16 | int(c[1] * 255) << 8 | int(c[2] * 255)
        if v not in out and v != HIGHLIGHT:
            out.append(v)
        i += 1
    return out


def hex_color(c: int) -> str:
    return f"#{c:06x}"


def rgb(c: int) -> tuple[float, float, float]:
    return ((c >> 16) & 255) / 255, ((c >> 8) & 255) / 255, (c & 255) / 255


def _mg():
    import meshcat.geometry as mg
    return mg


def _material(color: int, opacity: float = 1.0):
    return _mg().MeshPhongMaterial(color=color, opacity=opacity, transparent=opacity < 1)


def segment_transform(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Transform taking a y-axis cylinder centred at 0 (three.js convention) onto segment ``a b``."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    d = b - a
    L = float(np.linalg.norm(d))
    y = d / L if L > 0 else np.array([0.0, 1.0, 0.0])
    ref = np.array([1.0, 0.0, 0.0]) if abs(y[0]) < 0.9 else np.array([0.0, 0.0, 1.0])
    x = np.cross(y, ref)
    x /= np.linalg.norm(x)
    z = np.cross(x, y)
    T = np.eye(4)
    T[:3, 0], T[:3, 1], T[:3, 2] = x, y, z
    T[:3, 3] = (a + b) / 2
    return T


def bar(node, a, b, radius: float, color: int, opacity: float = 1.0) -> None:
    """A cylinder of ``radius`` from point ``a`` to point ``b``."""
    node.set_object(_mg().Cylinder(float(np.linalg.norm(np.subtract(b, a))), radius), _material(color, opacity))
    node.set_transform(segment_transform(a, b))


def joint_marker(node, point, axis, kind: str, radius: float, length: float, color: int,
                 opacity: float = 1.0) -> None:
    """A revolute/helical joint as a cylinder along ``axis`` (``length`` long), a prismatic one as a box."""
    p, e = np.asarray(point, dtype=float), np.asarray(axis, dtype=float)
    a, b = p - 0.5 * length * e, p + 0.5 * length * e
    if kind == "prismatic":
        node.set_object(_mg().Box([2.2 * radius, length, 2.2 * radius]), _material(color, opacity))
    else:
        node.set_object(_mg().Cylinder(length, radius), _material(color, opacity))
    node.set_transform(segment_transform(a, b))


def sphere(node, point, radius: float, color: int, opacity: float = 1.0) -> None:
    import meshcat.transformations as mtf
    node.set_object(_mg().Sphere(radius), _material(color, opacity))
    node.set_transform(mtf.translation_matrix(np.asarray(point, dtype=float)))


def arrow(node, origin, vector, radius: float, color: int, head: float = 0.25) -> None:
    """An arrow from ``origin`` along ``vector``: shaft ``node/shaft`` and cone ``node/head``.

    ``head`` is the head's share of the length (at most 4 radii wide).
    """
    o, v = np.asarray(origin, dtype=float), np.asarray(vector, dtype=float)
    L = float(np.linalg.norm(v))
    if L == 0:
        return
    tip = o + v
    neck = o + (1 - head) * v
    bar(node["shaft"], o, neck, radius, color)
    mg = _mg()
    node["head"].set_object(mg.Cylinder(head * L, radiusTop=0.0, radiusBottom=min(2.5 * radius, 0.4 * head * L)),
                            _material(color))
    node["head"].set_transform(segment_transform(neck, tip))


def frame_axes(node, T: np.ndarray, length: float, radius: float | None = None) -> None:
    """The x, y, z axes of placement ``T`` (4x4) as red, green, blue arrows."""
    T = np.asarray(T, dtype=float)
    r = radius if radius is not None else 0.03 * length
    for k, (name, c) in enumerate((("x", 0xd62728), ("y", 0x2ca02c), ("z", 0x1f77b4))):
        arrow(node[name], T[:3, 3], length * T[:3, k], r, c)


def polyline(node, points: np.ndarray, color: int, width: float = 2.0) -> None:
    """A polyline through ``points`` (k, 3) (a path); ``width`` in pixels where the browser honours it."""
    mg = _mg()
    P = np.asarray(points, dtype=np.float32).T
    node.set_object(mg.Line(mg.PointsGeometry(P), mg.LineBasicMaterial(color=color, linewidth=width)))


def text_label(node, text: str, position, height: float, font_size: int = 64, up=(0.0, 0.0, 1.0)) -> None:
    """Camera-facing ``text`` whose glyphs are about ``height`` tall, centred at ``position``.

    meshcat draws the text on a 256 x 256 canvas with its baseline through the
    centre; the sprite is scaled so that ``font_size`` pixels are ``height``
    and shifted along the screen's ``up`` so that the glyphs (not the canvas) are centred.  It is drawn
    over everything else (``depthTest`` off), so it is never hidden by a bar.
    """
    import meshcat.transformations as mtf
    mg = _mg()

    class TextTexture(mg.Texture):
        def lower(self, object_data):
            return {"uuid": self.uuid, "type": "_text", "text": text, "font_size": font_size,
                    "font_face": "sans-serif"}

    class SpriteMaterial(mg.GenericMaterial):
        _type = "SpriteMaterial"

    class Sprite(mg.Object):
        _type = "Sprite"

    # meshcat shrinks the font until the text fits the canvas width: choose that size here, so that
    # every label comes out ``height`` tall whatever its length
    font_size = int(min(font_size, max(8, TEXT_CANVAS / (0.62 * max(len(text), 1)))))
    S = height * TEXT_CANVAS / font_size
    node.set_object(Sprite(mg.Box([1, 1, 1]), SpriteMaterial(map=TextTexture(), transparent=True,
                                                            depthTest=False, depthWrite=False)))
    p = np.asarray(position, dtype=float) - 0.35 * height * np.asarray(up, dtype=float)
    node.set_transform(mtf.translation_matrix(p) @ np.diag([S, S, S, 1.0]))


def place_labels(points: np.ndarray, texts: Sequence[str], right: np.ndarray, up: np.ndarray, height: float,
                 obstacles: np.ndarray | None = None, clearance: float | None = None) -> np.ndarray:
    """Label centres near ``points`` (k, 3) whose boxes do not overlap in the view plane.

    The view plane is spanned by the unit vectors ``right`` and ``up``; a label
    is a box ``0.6 height`` per character wide and ``1.3 height`` tall.  Greedy:
    each label takes the first of 16 directions (up-right first) at growing
    distance whose box meets no placed label and no obstacle point (the
    ``points`` themselves and ``obstacles``, each a disc of radius ``clearance``,
    default ``0.6 height``: e.g. the size of a joint marker).

    Returns
    -------
    ndarray (k, 3)
        Label centres (``points + a right + b up``).
    """
    P = np.asarray(points, dtype=float).reshape(-1, 3)
    R, U = np.asarray(right, dtype=float), np.asarray(up, dtype=float)
    obs = P if obstacles is None else np.vstack([P, np.asarray(obstacles, dtype=float).reshape(-1, 3)])
    O2 = np.stack([obs @ R, obs @ U], axis=1)
    clear = 0.6 * height if clearance is None else float(clearance)
    placed: list[tuple[float, float, float, float]] = []       # centre x, y, half-width, half-height
    out = np.zeros_like(P)
    angles = np.deg2rad([45, 90, 0, 135, 180, -45, -90, -135, 22, 68, 112, 158, -22, -68, -112, -158])
    for i, (p, t) in enumerate(zip(P, texts)):
        hw, hh = 0.3 * height * max(len(t), 1) + 0.1 * height, 0.65 * height
        c0 = np.array([p @ R, p @ U])
        best = None
        for ring in (1.0, 1.6, 2.4, 3.4, 4.6):
            for a in angles:
                d = np.array([np.cos(a), np.sin(a)])
                # distance so that the box edge clears the point by ``ring`` label heights
                c = c0 + d * (clear + (ring - 1.0) * 0.9 * height + abs(d[0]) * hw + abs(d[1]) * hh)
                if any(abs(c[0] - x) < hw + w and abs(c[1] - y) < hh + h for x, y, w, h in placed):
                    continue
                near = np.abs(O2 - c)
                if np.any((near[:, 0] < hw + 0.9 * clear) & (near[:, 1] < hh + 0.9 * clear)):
                    continue
                best = c
                break
            if best is not None:
                break
        if best is None:       # crowded: stack above everything placed so far
            top = max([y + h for _, y, _, h in placed] + [c0[1]])
            best = np.array([c0[0], top + hh + 0.2 * height])
        placed.append((float(best[0]), float(best[1]), hw, hh))
        out[i] = p + (best[0] - c0[0]) * R + (best[1] - c0[1]) * U
    return out


@dataclass(frozen=True)
class View:
    """A camera fitted to a bounding box.

    Attributes
    ----------
    centre : ndarray (3,)
        Centre of the box (the scene is translated by ``-centre``: it is the orbit target).
    radius : float
        The larger half-extent of the box on screen (at least a tiny positive number).
    direction : ndarray (3,)
        Unit vector from the target towards the camera (world frame, z up).
    distance : float
        Camera distance from the target.
    right, up : ndarray (3,)
        Unit vectors of the view plane (screen right and up).
    """

    centre: np.ndarray
    radius: float
    direction: np.ndarray
    distance: float
    right: np.ndarray
    up: np.ndarray


def fit_view(points: np.ndarray, direction: Sequence[float] = (0.6, -1.0, 0.7), fov_deg: float = 75.0,
             aspect: float = 1.25, margin: float = 1.12) -> View:
    """The camera looking at the bounding box of ``points`` (k, 3) from ``direction``.

    The box is taken in view coordinates (screen right, screen up, depth), so
    a flat linkage seen face-on fills the picture: the distance makes the
    box's height fill meshcat's vertical field of view (75 degrees) and its
    width ``aspect`` times that, with ``margin``; ``radius`` is the larger
    half-extent on screen (the size labels and markers are scaled with).
    """
    P = np.asarray(points, dtype=float).reshape(-1, 3)
    d = np.asarray(direction, dtype=float)
    d = d / np.linalg.norm(d)
    z = np.array([0.0, 0.0, 1.0])
    right = np.cross(z, d) if abs(d[2]) < 0.999 else np.array([1.0, 0.0, 0.0])
    right = right / np.linalg.norm(right)
    up = np.cross(d, right)
    up = up / np.linalg.norm(up)
    B = np.stack([right, up, d], axis=1)                  # world -> (right, up, depth) coordinates
    C = P @ B
    lo, hi = C.min(axis=0), C.max(axis=0)
    half = (hi - lo) / 2
    centre = B @ ((lo + hi) / 2)
    tiny = 1e-9 * max(1.0, float(np.max(np.abs(P))) if P.size else 1.0)
    radius = max(float(half[0]), float(half[1]), tiny)
    t = np.tan(np.deg2rad(fov_deg) / 2)
    dist = float(half[2]) + margin * max(float(half[1]) / t, float(half[0]) / (t * aspect), tiny)
    return View(centre, radius, d, dist, right, up)


def apply_view(vis, view: View, root: str = "pinlocal") -> None:
    """Translate ``root`` by ``-view.centre``, place the camera, hide grid and axes, light background.

    The camera lives in meshcat's y-up ``rotated`` frame: ``(x, y, z)_world -> (x, z, -y)``.
    Pinocchio's ``MeshcatVisualizer.setCameraTarget/Position`` need a newer meshcat
    (``set_cam_target``) than the 0.3 series, so the properties are set directly.
    """
    import meshcat.transformations as mtf
    vis[root].set_transform(mtf.translation_matrix(-view.centre))
    c = view.distance * view.direction
    cam = vis["/Cameras/default/rotated/<object>"]
    cam.set_property("position", [float(c[0]), float(c[2]), float(-c[1])])
    cam.set_property("near", float(view.distance * 1e-3))
    cam.set_property("far", float(view.distance * 20))
    vis["/Grid"].set_property("visible", False)
    vis["/Axes"].set_property("visible", False)
    vis["/Background"].set_property("top_color", [1.0, 1.0, 1.0])
    vis["/Background"].set_property("bottom_color", [0.86, 0.88, 0.91])


def track(anim, vis, path: str, placements: Sequence[np.ndarray]) -> None:
    """Animation track: ``vis[path]`` at placement ``placements[f]`` (4x4) in frame ``f``."""
    for f, T in enumerate(placements):
        with anim.at_frame(vis, f) as frame:
            frame[path].set_transform(np.asarray(T, dtype=float))


def legend_html(rows: Sequence[tuple[str, int | None]], title: str = "", footer: str = "",
                selector: Sequence[tuple[str, int]] | None = None) -> str:
    """Legend overlay (collapsible under its ``title``): ``rows`` of text with optional colour swatch,
    optional radio selector rows.

    ``selector`` rows are ``(text, colour)``; the first is checked; choosing one
    calls ``pinlocalShow(k)`` (see :func:`selector_script`).
    """
    def swatch(c):
        return (f'<span style="display:inline-block;width:11px;height:11px;margin-right:5px;'
                f'vertical-align:-1px;background:{hex_color(c)}"></span>')

    out = ['<div id="pinlocal-legend" style="position:absolute;left:8px;top:8px;z-index:10;max-width:420px;'
           'font:12px sans-serif;background:rgba(255,255,255,0.9);padding:6px 8px;border-radius:4px;'
           'border:1px solid #ccc"><details open><summary style="font-weight:bold;cursor:pointer">'
           f'{_html.escape(title or "legend")}</summary>']
    for text, c in rows:
        out.append(f"<div>{swatch(c) if c is not None else ''}{_html.escape(text)}</div>")
    for k, (text, c) in enumerate(selector or []):
        out.append(f'<label style="display:block;cursor:pointer"><input type="radio" name="pinlocal-motion" '
                   f'value="{k}" {"checked" if k == 0 else ""} onchange="pinlocalShow({k})">'
                   f'{swatch(c)}{_html.escape(text)}</label>')
    if footer:
        out.append(f'<div style="color:#555;margin-top:4px">{_html.escape(footer)}</div>')
    out.append("</details></div>")
    return "".join(out)


def selector_script(paths: Sequence[str]) -> str:
    """``pinlocalShow(k)``: make scene folder ``paths[k]`` visible and the others hidden.

    A page opened as ``page.html#curve=k`` shows curve ``k`` (0-based) once the scene is loaded
    (links to one curve, and the render tests).
    """
    full = json.dumps(["/meshcat/" + p.strip("/") for p in paths])
    return ("<script>function pinlocalShow(k){var p=" + full + ";for(var i=0;i<p.length;i++){"
            "viewer.handle_command({type:'set_property',path:p[i],property:'visible',value:i==k});}"
            "var r=document.getElementsByName('pinlocal-motion');if(r[k]){r[k].checked=true;}}"
            "window.addEventListener('load',function(){var m=/curve=(\\d+)/.exec(location.hash);"
            "if(m){setTimeout(function(){pinlocalShow(+m[1]);},400);}});</script>")


def static_page(vis, overlay: str = "") -> str:
    """meshcat's self-contained page of ``vis`` with ``overlay`` (HTML) inserted before ``</body>``."""
    page = vis.static_html()
    k = page.rfind("</body>")
    return page[:k] + overlay + page[k:] if k >= 0 else page + overlay
