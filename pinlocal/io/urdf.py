"""URDF kinematic tree + loop-closure YAML (README: Robots).

The URDF is parsed by Pinocchio (``pin.buildModelFromUrdf``): revolute,
continuous and prismatic joints are lower pairs, fixed joints are merged
into their parent body (their frames stay available), floating and planar
joints are refused.  The sidecar YAML follows the convention of the
Gepetto example-parallel-robots models::

    closed_loop: [['closedloop1_A', 'closedloop1_B'], ...]   # frame pairs
    type: ['6d', ...]          # 6d: placements coincide; 3d: origins coincide (default 6d)
    name_mot: ['mot1', ...]    # actuated joints (the inputs of the actuation analysis)
    outputs: ['effector']      # optional: output links/frames of the actuation analysis
    joint_name: ['ball', ...]  # optional substitutions ...
    joint_type: ['SPHERICAL']  # ... SPHERICAL, UJOINT_XY (or any axis pair, CARDAN = XY), FIXED

Joint order: Pinocchio's (depth first through the URDF tree); joint limits
are ignored (the analysis is local); ``<mimic>`` joints are refused (coupled,
not independent lower pairs).  A file ``<folder>/robot.urdf`` is named after
its folder.  Frame names are Pinocchio frame names: links, joints, fixed joints.  The
sidecar is ``closures=FILE`` or, by default, ``<stem>.yaml`` beside the URDF,
else ``robot.yaml`` in the same folder.  Everything after parsing is
:func:`pinlocal.io.pinocchio.from_pinocchio` (loops, screws, spherical
joints as revolute triples, the Pinocchio model kept on ``mechanism.robot``).
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import contextlib
import os
import sys
import tempfile
import xml.etree.ElementTree as ET
from typing import Any

import numpy as np

from ..errors import ModelError
from ..mechanism import Mechanism
from ..validate import nonzero_axis, one_line, xml_numbers
from .pinocchio import _pin, from_pinocchio

__all__ = ["load_urdf", "read_closure_yaml", "sidecar_path"]

_UJOINT = {"CARDAN": "XY"}


def sidecar_path(path: str, closures: str | None = None) -> str:
    """The closure YAML of URDF ``path``: ``closures`` if given, else ``<stem>.yaml``, else ``robot.yaml`` beside it."""
    if closures is not None:
        if not os.path.isfile(closures):
            raise ModelError(f"{closures}: no such closure file")
        return closures
    folder = os.path.dirname(os.path.abspath(path))
    stem = os.path.splitext(os.path.basename(path))[0]
    for cand in (os.path.join(folder, stem + ".yaml"), os.path.join(folder, stem + ".yml"),
                 os.path.join(folder, "robot.yaml")):
        if os.path.isfile(cand):
            return cand
    raise ModelError(f"{path}: no closure YAML found ({stem}.yaml or robot.yaml beside it); use --closures FILE")


def _string_list(doc: dict, key: str, where: str, required: bool = False) -> list[str]:
    if key not in doc or doc[key] is None:
        if required:
            raise ModelError(f"{where}: missing field '{key}'")
        return []
    v = doc[key]
    if not isinstance(v, list) or not all(isinstance(x, str) for x in v):
        raise ModelError(f"{where}: field '{key}' must be a list of names")
    return list(v)


def read_closure_yaml(path: str) -> dict[str, Any]:
    """Parse and validate a closure YAML; returns ``closed_loop`` (pairs), ``type``, ``name_mot``, ``joint_name``, ``joint_type``."""
    import yaml
    try:
        with open(path, "r", encoding="utf-8") as fh:
            doc = yaml.safe_load(fh)
    except OSError as exc:
        raise ModelError(f"{path}: cannot read ({exc.strerror})") from None
    except yaml.YAMLError as exc:
        line = getattr(getattr(exc, "problem_mark", None), "line", None)
        raise ModelError(f"{path}: invalid YAML" + (f" near line {line + 1}" if line is not None else "")) from None
    if doc is None:
        doc = {}
    if not isinstance(doc, dict):
        raise ModelError(f"{path}: expected a mapping with 'closed_loop', 'type', 'name_mot'")
    pairs = doc.get("closed_loop")
    if pairs is None:
        raise ModelError(f"{path}: missing field 'closed_loop'")
    if not isinstance(pairs, list) or not all(
            isinstance(p, (list, tuple)) and len(p) == 2 and all(isinstance(x, str) for x in p) for p in pairs):
        raise ModelError(f"{path}: field 'closed_loop' must be a list of [frame_A, frame_B] name pairs")
    types = doc.get("type")
    if types is None:
        types = ["6d"] * len(pairs)
    if not isinstance(types, list) or len(types) != len(pairs):
        raise ModelError(f"{path}: field 'type' must list one of 6d/3d per closed_loop pair ({len(pairs)})")
    kinds = []
    for i, t in enumerate(types):
        t = str(t).lower()
        if t not in ("6d", "3d"):
            raise ModelError(f"{path}: type[{i}] '{types[i]}': expected 6d or 3d")
        kinds.append(t)
    names = _string_list(doc, "joint_name", path)
    jtypes = _string_list(doc, "joint_type", path)
    if len(names) != len(jtypes):
        raise ModelError(f"{path}: 'joint_name' and 'joint_type' differ in length")
    return {"closed_loop": [tuple(p) for p in pairs], "type": kinds, "name_mot": _string_list(doc, "name_mot", path),
            "outputs": _string_list(doc, "outputs", path),
            "joint_name": names, "joint_type": [t.upper() for t in jtypes]}


def _joint_model(kind: str, where: str, jname: str):
    """Pinocchio joint model of a YAML substitution (None for FIXED)."""
    pin = _pin()
    if kind == "SPHERICAL":
        # ZYX Euler joint: three revolutes about local z, y, x, q = the three angles
        return pin.JointModelSphericalZYX()
    pair = _UJOINT.get(kind) or (kind[len("UJOINT_"):] if kind.startswith("UJOINT_") else None)
    if pair is not None and len(pair) == 2 and set(pair) <= set("XYZ") and pair[0] != pair[1]:
        ax = {c: np.eye(3)[i] for i, c in enumerate("XYZ")}
        return pin.JointModelUniversal(ax[pair[0]], ax[pair[1]])
    raise ModelError(f"{where}: joint_type '{kind}' of joint '{jname}': expected SPHERICAL, UJOINT_XY "
                     "(or another axis pair), CARDAN or FIXED")


def _substituted(model, subs: dict[int, Any]):
    """Copy of ``model`` with the joint models of ``subs`` replaced (same ids, placements, frames)."""
    pin = _pin()
    new = pin.Model()
    new.name = model.name
    for jid in range(1, model.njoints):
        jm = subs.get(jid, model.joints[jid])
        nid = new.addJoint(model.parents[jid], jm, model.jointPlacements[jid], model.names[jid])
        new.appendBodyToJoint(nid, model.inertias[jid], pin.SE3.Identity())
    for f in list(model.frames)[1:]:
        new.addFrame(pin.Frame(f.name, f.parentJoint, f.parentFrame, f.placement, f.type, f.inertia), False)
    return new


class _Captured:
    text = ""


@contextlib.contextmanager
def _quiet_stderr():
    """Collect what C++ parsers (urdfdom) print on file descriptor 2 instead of showing it."""
    cap = _Captured()
    fd = 2                      # the C++ libraries write to the process's fd 2, whatever sys.stderr is
    try:
        sys.stderr.flush()
        saved = os.dup(fd)
    except (OSError, ValueError):
        yield cap
        return
    with tempfile.TemporaryFile(mode="w+b") as tmp:
        os.dup2(tmp.fileno(), fd)
        try:
            yield cap
        finally:
            os.dup2(saved, fd)
            os.close(saved)
            tmp.seek(0)
            cap.text = tmp.read().decode("utf-8", "replace")


def _xml_root(path: str, tag: str, kind: str) -> ET.Element:
    """The root element of an XML model file, which must be ``<tag>`` (one-line errors otherwise)."""
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise ModelError(f"{path}: invalid XML ({exc})") from None
    if root.tag != tag:
        raise ModelError(f"{path}: not {kind} file (root element <{root.tag}>, expected <{tag}>)")
    return root


def _precheck(path: str, fix_base: bool = False) -> dict[str, tuple[str, float, float]]:
    """Refuse, with one line naming the joint, what Pinocchio's URDF parser would accept silently or noisily.

    Returns the ``<mimic>`` couplings: ``{joint: (leader, multiplier, offset)}``.
    """
    root = _xml_root(path, "robot", "a URDF")
    links = {l.get("name") for l in root.findall("link")}
    joints = {j.get("name", "?"): j.get("type", "?") for j in root.findall("joint")}
    mimic: dict[str, tuple[str, float, float]] = {}
    for j in root.findall("joint"):
        name, jtype = j.get("name", "?"), j.get("type", "?")
        if jtype == "floating" and fix_base:
            continue            # a floating root, fixed at its placement by from_pinocchio(fix_base=True)
        if jtype in ("floating", "planar"):
            hint = " (a floating base can be fixed at its placement with --fix-base)" if jtype == "floating" else ""
            raise ModelError(f"{path}: joint '{name}' has unsupported type {jtype} (not a lower pair){hint}")
        if jtype not in ("revolute", "continuous", "prismatic", "fixed"):
            raise ModelError(f"{path}: joint '{name}' has unknown type '{jtype}'")
        for tag in ("parent", "child"):
            el = j.find(tag)
            if el is None or el.get("link") not in links:
                raise ModelError(f"{path}: joint '{name}': {tag} link "
                                 f"'{None if el is None else el.get('link')}' is not a link of the file")
        for tag, attr in (("origin", "xyz"), ("origin", "rpy"), ("axis", "xyz")):
            el = j.find(tag)
            if el is not None and el.get(attr) is not None:
                xml_numbers(el.get(attr), 3, f"{path}: joint '{one_line(name)}' <{tag} {attr}>")
        if jtype != "fixed":
            el = j.find("axis")
            if el is not None and el.get("xyz") is not None:
                nonzero_axis(xml_numbers(el.get("xyz"), 3, ""), f"{path}: joint '{one_line(name)}' <axis xyz>")
        mi = j.find("mimic")
        if mi is not None:
            leader = mi.get("joint")
            if leader not in joints:
                raise ModelError(f"{path}: joint '{one_line(name)}': <mimic joint='{one_line(str(leader))}'> "
                                 "is not a joint of the file")
            try:
                a, b = float(mi.get("multiplier", "1")), float(mi.get("offset", "0"))
            except ValueError:
                raise ModelError(f"{path}: joint '{name}': <mimic> multiplier/offset must be numbers") from None
            if jtype == "fixed" or joints[leader] == "fixed":
                raise ModelError(f"{path}: joint '{name}': <mimic> of or by a fixed joint")
            mimic[name] = (leader, a, b)
    return mimic


def load_urdf(path: str | os.PathLike, closures: str | os.PathLike | None = None,
              fix_base: bool = False) -> Mechanism:
    """Read a URDF and its closure YAML as a :class:`Mechanism` (README: Robots).

    Parameters
    ----------
    path : str
        The URDF file.
    closures : str, optional
        The closure YAML (default: :func:`sidecar_path`).
    fix_base : bool
        Fix a floating root joint at its placement (else it is refused).

    Returns
    -------
    Mechanism
        Joints in Pinocchio's (URDF depth-first) order, SPHERICAL/UJOINT
        substitutions and ``3d`` closures expanded into revolute joints (see
        :func:`pinlocal.io.pinocchio.from_pinocchio`); ``actuated`` = ``name_mot``;
        ``robot`` holds the ``pin.Model``.  The model is generally not closed
        at ``q = 0``: use :func:`pinlocal.assembly.assemble`.
    """
    pin = _pin()
    path = os.fspath(path)
    if not os.path.isfile(path):
        raise ModelError(f"{path}: no such file")
    ypath = sidecar_path(path, os.fspath(closures) if closures is not None else None)
    spec = read_closure_yaml(ypath)
    if not spec["closed_loop"]:
        raise ModelError(f"{ypath}: closed_loop is empty: a model needs at least one loop closure")
    mimic = _precheck(path, fix_base)
    try:
        with _quiet_stderr() as captured:
            model0 = pin.buildModelFromUrdf(path)
    except Exception as exc:  # noqa: BLE001 - any parser failure is bad input
        detail = (captured.text.strip().splitlines() or [""])[0].strip() or str(exc).strip().splitlines()[0]
        detail = detail[len("Error:"):].strip() if detail.startswith("Error:") else detail
        raise ModelError(f"{path}: cannot parse URDF ({detail or type(exc).__name__})") from None

    # substitutions named in the YAML
    locked, subs = [], {}
    for jname, kind in zip(spec["joint_name"], spec["joint_type"]):
        if not model0.existJointName(jname):
            raise ModelError(f"{ypath}: joint_name '{jname}' is not a joint of {path}")
        jid = model0.getJointId(jname)
        if kind == "FIXED":
            locked.append(jid)
        else:
            subs[jname] = _joint_model(kind, ypath, jname)
    model = model0
    if locked:
        try:
            model = pin.buildReducedModel(model0, locked, pin.neutral(model0))
        except (RuntimeError, ValueError) as exc:
            raise ModelError(f"{ypath}: cannot fix joints {[model0.names[j] for j in locked]} "
                             f"(Pinocchio: {str(exc).splitlines()[0]})") from None
    if subs:
        model = _substituted(model, {model.getJointId(n): jm for n, jm in subs.items()})

    constraints = []
    for i, ((a, b), kind) in enumerate(zip(spec["closed_loop"], spec["type"])):
        ids = []
        for fname in (a, b):
            if not model.existFrame(fname):
                raise ModelError(f"{ypath}: closed_loop[{i}]: frame '{fname}' is not a frame of {path}")
            ids.append(model.getFrameId(fname))
        fa, fb = model.frames[ids[0]], model.frames[ids[1]]
        if fa.parentJoint == fb.parentJoint:
            raise ModelError(f"{ypath}: closed_loop[{i}]: frames '{a}' and '{b}' are on the same body "
                             "(no joint between them)")
        ctype = pin.ContactType.CONTACT_3D if kind == "3d" else pin.ContactType.CONTACT_6D
        cm = pin.RigidConstraintModel(ctype, model, fa.parentJoint, fa.placement, fb.parentJoint, fb.placement,
                                      pin.ReferenceFrame.LOCAL)
        cm.name = f"{a}-{b}"
        constraints.append(cm)
    for mot in spec["name_mot"]:
        if not model.existJointName(mot):
            raise ModelError(f"{ypath}: name_mot '{mot}' is not a joint of {path}")

    folder = os.path.dirname(os.path.abspath(path))
    geometry = UrdfGeometry(path, folder, tuple(model0.names[j] for j in locked))

    desc = (f"URDF {os.path.basename(path)} with closures {os.path.basename(ypath)}: "
            f"{len(constraints)} closure(s) ({', '.join(spec['type']) or 'none'}), "
            f"actuated: {', '.join(spec['name_mot']) or 'none'}")
    # corpus convention <robot>/robot.urdf: the folder names the robot (CAD exports all say "onshape")
    stem = os.path.splitext(os.path.basename(path))[0]
    name = os.path.basename(folder) if stem == "robot" else (model0.name or stem)
    for out in spec["outputs"]:
        if not model.existFrame(out):
            raise ModelError(f"{ypath}: outputs '{out}' is not a link or frame of {path}")
    if mimic:
        desc += f", {len(mimic)} mimic joint(s)"
    mech = from_pinocchio(model, constraints, name=name, actuated=spec["name_mot"], source=path, description=desc,
                          closure_names=spec["closed_loop"], geometry=geometry, mimic=mimic, fix_base=fix_base)
    return replace(mech, outputs=tuple(spec["outputs"])) if spec["outputs"] else mech


@dataclass(frozen=True)
class UrdfGeometry:
    """Builds the geometry model of a URDF on demand (a plain object, so that robot models pickle).

    ``UrdfGeometry(path, folder, locked)(pin.GeometryType.VISUAL)``: meshes
    resolved beside the URDF, the joints ``locked`` (YAML ``FIXED``) merged.
    """

    path: str
    folder: str
    locked: tuple[str, ...] = ()

    def __call__(self, gtype):
        pin = _pin()
        with _quiet_stderr():
            model0 = pin.buildModelFromUrdf(self.path)
        geom = pin.buildGeomFromUrdf(model0, self.path, gtype, package_dirs=[self.folder])
        if self.locked:
            ids = [model0.getJointId(n) for n in self.locked]
            _, geom = pin.buildReducedModel(model0, geom, ids, pin.neutral(model0))
        return geom
