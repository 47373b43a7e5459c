"""Actuation in the meshcat scene: inputs marked, output frames, the type-II (and type-I) motion.

Drawn under ``/pinlocal/actuation`` on top of :func:`pinlocal.viz.meshcat_scene.build_scene`:

* ``inputs/<joint>`` -- a translucent green sleeve around every actuated joint;
* ``outputs/<name>`` -- the output frames (x, y, z axes) at q0: Pinocchio's frame placement for
  robots, the output body's placement at the centroid of its joints for screw models;
* ``type_II/...`` -- when the extra motion with the inputs locked is only infinitesimal: arrows on
  the moving bodies, the first-order velocity of their joints' points (scaled so that the longest
  arrow is a quarter of the linkage, labelled), never a fake finite motion.  A FINITE type-II motion
  is animated instead: it is one of the curves of the scene (``pinlocal.actuation.self_motions``,
  traced on the true loops of the locked linkage);
* ``type_I/...`` -- the same arrows for the first-order motion with the outputs fixed.

Idle motions are listed in the legend by the joints they move, not animated.
"""
from __future__ import annotations

import html as _html
from typing import Sequence

import numpy as np

from ..actuation import resolve_outputs
from ..bodies import body_motion, body_twist_jacobian, has_bodies, rebased
from ..mechanism import Mechanism
from . import primitives as pr
from .geometry import bar_radius, drawn_points, linkage_geometry

__all__ = ["draw_actuation", "actuation_legend"]

INPUT_COLOR = 0x2ca02c
TYPE2_COLOR = 0xd62728
TYPE1_COLOR = 0x9467bd


def _output_placement(mech: Mechanism, name: str, body: str, q0: np.ndarray, anchor: np.ndarray) -> np.ndarray:
    """World placement (4x4) of an output at q0."""
    robot = mech.robot
    if robot is not None and hasattr(robot, "closures"):
        import pinocchio as pin
        model = robot.model
        data = model.createData()
        pin.framesForwardKinematics(model, data, robot.pin_configuration(q0))
        return np.array(data.oMf[model.getFrameId(name)].homogeneous)
    g = body_motion(mech, body, q0)
    T = np.eye(4)
    T[:3, :3] = g[:3, :3]
    T[:3, 3] = anchor
    return T


def _arrows(vis, root: str, mech: Mechanism, q0: np.ndarray, x: np.ndarray, P: np.ndarray, size: float,
            radius: float, color: int, label: str, view) -> int:
    """First-order velocities of the joint points of every moving body along joint rates ``x``; returns the count."""
    if not has_bodies(mech):
        return 0
    items = []
    for j, jt in enumerate((*mech.joints, *mech.mimics)):      # P: drawn points, mimic joints after the joints
        V = body_twist_jacobian(mech, jt.bodies[1], q0) @ x
        items.append((jt.bodies[1], P[j], V[3:] + np.cross(V[:3], P[j])))
    top = max((float(np.linalg.norm(v)) for _, _, v in items), default=0.0)
    if top == 0.0:
        return 0
    count = 0
    best = None
    for k, (b, p, v) in enumerate(items):
        nv = float(np.linalg.norm(v))
        if nv < 1e-6 * top:
            continue
        pr.arrow(vis[f"{root}/{b}_{k}"], p, v * (0.25 * size / top), radius, color)
        count += 1
        if best is None or nv > best[0]:
            best = (nv, p + v * (0.25 * size / top))
    if best is not None:
        pr.text_label(vis[f"{root}/label"], label, best[1], 0.05 * size, up=view.up)
    return count


def draw_actuation(vis, mech: Mechanism, q: Sequence[float] | None, act, view) -> tuple[list, str]:
    """Draw the actuation layer (module docstring); returns ``(legend rows, HTML overlay)``.

    ``act`` is a :class:`pinlocal.actuation.Actuation` of ``mech`` at ``q``; ``view`` the scene's
    :class:`pinlocal.viz.primitives.View`.
    """
    m = mech.substituted() if mech.parameters else mech
    q0 = m.configuration(q)
    geom = linkage_geometry(m)
    P = drawn_points(m, geom, q0)                        # the joints, then the mimic joints
    robot = getattr(m.robot, "closures", None) is not None
    r = 0.03 * view.radius if robot else bar_radius(geom)
    size = 2.0 * view.radius if robot else geom.scale
    S = rebased(m, q0).screw_array()                     # world screws at q0
    root = "pinlocal/actuation"
    vis[root].delete()
    for nm in act.inputs:
        j = m.joint_index(nm)
        w, v = S[j, :3], S[j, 3:]
        e = w if np.linalg.norm(w) > 0.5 else v
        kind = "prismatic" if np.linalg.norm(w) < 0.5 else "revolute"
        pr.joint_marker(vis[f"{root}/inputs/{nm}"], P[j], e / np.linalg.norm(e), kind, 2.6 * r, 6 * r,
                        INPUT_COLOR, 0.45)
    for o in resolve_outputs(m, list(act.outputs)):
        js = [j for j, jt in enumerate((*m.joints, *m.mimics)) if o.body in (jt.bodies or ())]
        anchor = P[js].mean(axis=0) if js else np.zeros(3)
        pr.frame_axes(vis[f"{root}/outputs/{o.name}"], _output_placement(m, o.name, o.body, q0, anchor), 0.15 * size)
    drawn = {}
    if act.type_II and not act.locked.finite and act.type2_motion.shape[1]:
        drawn["II"] = _arrows(vis, f"{root}/type_II", m, q0, act.type2_motion[:, 0], P, size, 0.6 * r,
                              TYPE2_COLOR, "type II (first order only)", view)
    if act.type_I and act.type1_motion.shape[1]:
        drawn["I"] = _arrows(vis, f"{root}/type_I", m, q0, act.type1_motion[:, 0], P, size, 0.6 * r,
                             TYPE1_COLOR, "type I (outputs fixed, first order)", view)
    rows = actuation_legend(act, drawn)
    return rows, _overlay(rows)


def actuation_legend(act, drawn: dict | None = None) -> list:
    """Legend rows ``(text, colour or None)`` of the actuation layer."""
    drawn = drawn or {}
    rows: list = [(f"inputs (green sleeves): {', '.join(act.inputs)}", INPUT_COLOR)]
    if act.outputs:
        rows.append((f"outputs (frame axes): {', '.join(act.outputs)}", None))
    if act.type_II:
        if act.locked.finite:
            rows.append(("TYPE II: with the inputs locked the linkage really moves (self-motion): "
                         "animated as the curves 'type II ...'", TYPE2_COLOR))
        else:
            order = act.locked.rigidity_order
            rows.append(("TYPE II: with the inputs locked the linkage moves to first order only"
                         + (f" (blocked at order {order}{', shaky' if order == 2 else ''})" if order else "")
                         + (f": red arrows on {drawn['II']} joint point(s)" if drawn.get("II") else ""), TYPE2_COLOR))
    else:
        rows.append(("no type II singularity", None))
    if act.type_I:
        rows.append(("TYPE I: with the outputs fixed the inputs can still move"
                     + (": purple arrows" if drawn.get("I") else ""), TYPE1_COLOR))
    elif act.type_I is False:
        rows.append(("no type I singularity", None))
    for k, js in enumerate(act.idle_joints):
        rows.append((f"idle motion {k + 1} (not animated): {', '.join(js)}", None))
    return rows


def _overlay(rows: list) -> str:
    out = ['<div id="pinlocal-actuation" style="position:absolute;right:8px;top:36px;z-index:10;max-width:380px;'
           'font:12px sans-serif;background:rgba(255,255,255,0.9);padding:6px 8px;border-radius:4px;'
           'border:1px solid #ccc"><div style="font-weight:bold">actuation</div>']
    for text, c in rows:
        sw = (f'<span style="display:inline-block;width:11px;height:11px;margin-right:5px;vertical-align:-1px;'
              f'background:{pr.hex_color(c)}"></span>') if c is not None else ""
        out.append(f"<div>{sw}{_html.escape(text)}</div>")
    out.append("</div>")
    return "".join(out)
