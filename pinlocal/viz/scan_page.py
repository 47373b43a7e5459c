"""``scan --html``: a self-contained meshcat page animating the scanned path, singular configurations marked.

Scene tree (under ``/pinlocal``)::

    linkage/...          the linkage, animated along the path (samples and located events, in order)
    events/e<k>/...      a translucent red copy at each located event (toggle in the list)

The overlay lists the events (t, drive values, kinds, type); clicking one toggles its copy.
The animation's time slider (meshcat's Controls -> Animations) scrubs along the path.  Robots read
from URDF/MJCF are drawn with their own meshes, screw models with generated bars and joints.
"""
from __future__ import annotations

import html as _html
import json
from typing import Sequence

import numpy as np

from ..mechanism import Mechanism
from . import primitives as pr
from .geometry import body_placements, drawn_points, linkage_geometry, robot_visuals, view_direction
from .meshcat_scene import _draw_linkage, _meshcat, _robot_copy, _robot_tracks, _visualizer, network_references

__all__ = ["scan_frames", "scan_page_html", "write_scan_page"]

_EVENT_COLOR = 0xd62728
_EVENT_OPACITY = 0.45


def scan_frames(result) -> tuple[np.ndarray, list[int]]:
    """Configurations of the animation (samples and events merged by ``t``) and each event's frame index."""
    items = [(float(t), 0, q) for t, q in zip(result.trace.t, result.trace.q) if np.all(np.isfinite(q))]
    items += [(float(e.t), 1, e.configuration) for e in result.events]
    items.sort(key=lambda it: (it[0], it[1]))
    frames = np.array([q for _, _, q in items]) if items else np.zeros((0, len(result.trace.q[0])))
    where = [k for k, it in enumerate(items) if it[1] == 1]
    return frames, where


def _event_rows(result) -> list[str]:
    rows = []
    for k, e in enumerate(result.events):
        d = ", ".join(f"{nm}={v:+.6g}" for nm, v in zip(result.drive.names, np.atleast_1d(e.drive)))
        typ = (e.analysis or {}).get("type", "?")
        rows.append(f'<div><label><input type="checkbox" checked onchange="pinlocalToggle({k}, this.checked)"> '
                    f'{k + 1}: t = {e.t:.9f} ({_html.escape(d)}) <b>{_html.escape(", ".join(e.kinds) or "rank drop")}'
                    f'</b> [{_html.escape(str(typ))}]</label></div>')
    return rows


def _overlay(result, paths: Sequence[str]) -> str:
    head = (f"{_html.escape(result.model)}: path of {_html.escape(', '.join(result.drive.names))}, "
            f"{len(result.events)} singular configuration(s)")
    status = "path completed" if result.completed else f"stopped at t = {result.stopped['t']:.9f}: " \
                                                        f"{_html.escape(result.stopped['reason'])}"
    full = json.dumps(["/meshcat/" + p.strip("/") for p in paths])
    script = ("<script>function pinlocalToggle(k,v){var p=" + full + ";viewer.handle_command({type:'set_property',"
              "path:p[k],property:'visible',value:v});}</script>")
    body = "".join(_event_rows(result)) or "<div>no singular configuration on the path</div>"
    return ('<div id="pinlocal-legend" style="position:absolute;left:8px;top:8px;z-index:10;max-width:520px;'
            'font:12px sans-serif;background:rgba(255,255,255,0.9);padding:6px 8px;border-radius:4px;'
            f'border:1px solid #ccc"><div style="font-weight:bold">{head}</div>{body}'
            f'<div style="color:#555">{status}; red copies: the singular configurations; time slider: '
            f'Controls &rarr; Animations</div></div>' + script)


def _build(vis, mech: Mechanism, result, fps: int) -> list[str]:
    meshcat, _, _ = _meshcat()
    frames, where = scan_frames(result)
    paths = [f"pinlocal/events/e{k}" for k in range(len(result.events))]
    vis["pinlocal"].delete()
    anim = meshcat.animation.Animation(default_framerate=fps)
    geom = linkage_geometry(mech)
    robot = robot_visuals(mech)
    if robot is not None:
        rb, vm = robot
        from .meshcat_scene import _robot_points
        view = pr.fit_view(_robot_points(rb, vm, frames[:: max(1, len(frames) // 40)]), view_direction(geom))
        pr.apply_view(vis, view)
        main = _robot_copy(vis, rb, vm, "pinlocal/linkage")
        main.display(rb.pin_configuration(frames[0]))
        _robot_tracks(vis, main, rb, frames, anim)
        for e, path in zip(result.events, paths):
            _robot_copy(vis, rb, vm, path, [*pr.rgb(_EVENT_COLOR), _EVENT_OPACITY]).display(
                rb.pin_configuration(e.configuration))
    else:
        view = pr.fit_view(np.vstack([drawn_points(mech, geom, x) for x in frames]), view_direction(geom))
        pr.apply_view(vis, view)
        _draw_linkage(vis, geom, mech, "pinlocal/linkage", set(), set())
        for i, b in enumerate(geom.bodies):
            pr.track(anim, vis, f"pinlocal/linkage/{b.name}", [body_placements(geom, mech, x)[i] for x in frames])
        for e, path in zip(result.events, paths):
            _draw_linkage(vis, geom, mech, path, set(), set(), color=_EVENT_COLOR, opacity=_EVENT_OPACITY)
            G = body_placements(geom, mech, e.configuration)
            for i, b in enumerate(geom.bodies):
                vis[f"{path}/{b.name}"].set_transform(G[i])
    if len(frames) > 1:
        vis.set_animation(anim, play=True, repetitions=100000)
    return paths


def scan_page_html(result, mechanism: Mechanism, fps: int = 12) -> str:
    """The self-contained page (no network references) for a path :class:`~pinlocal.scan.path.ScanResult`."""
    with _visualizer(quiet=True) as vis:
        paths = _build(vis, mechanism, result, fps)
        page = pr.static_page(vis, _overlay(result, paths))
    refs = network_references(page)
    if refs:
        raise RuntimeError(f"static page refers to network resources: {refs[:3]}")
    return page


def write_scan_page(result, mechanism: Mechanism, out: str) -> str:
    """Write :func:`scan_page_html` to ``out``; grids and design sweeps show their first line / q0."""
    page = scan_page_html(result, mechanism)
    with open(out, "w", encoding="utf-8") as fh:
        fh.write(page)
    return out
