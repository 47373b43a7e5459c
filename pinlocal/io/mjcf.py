"""MJCF models through Pinocchio's MJCF parser (README: Robots).

``pin.buildModelAndLegacyConstraintsFromMJCF`` reads the kinematic tree and
the ``<equality>`` section: ``<connect>`` is a ``3d`` closure (a point of
body1 on a point of body2 or the world), ``<weld>`` a ``6d`` closure.
Hinge, slide and ball joints are lower pairs (a ball joint becomes three
revolute joints); free joints are refused.  The rest is
:func:`pinlocal.io.pinocchio.from_pinocchio`.

Pinocchio 4.1's parser reads only the first ``<body>`` of ``<worldbody>``;
models with several top-level bodies are refused with that advice (wrap them
in one body without a joint, at the origin).
"""
from __future__ import annotations

import os
from dataclasses import dataclass

from ..errors import ModelError
from ..mechanism import Mechanism
from ..validate import nonzero_axis, one_line, xml_numbers
from .pinocchio import _pin, from_pinocchio
from .urdf import _quiet_stderr, _xml_root

__all__ = ["load_mjcf"]


def _precheck(path: str, fix_base: bool = False) -> list[str]:
    """Refuse what Pinocchio would misread; return the names of the equality constraints in file order."""
    root = _xml_root(path, "mujoco", "an MJCF")
    for wb in root.findall("worldbody"):
        bodies = wb.findall("body")
        if len(bodies) > 1:
            names = ", ".join(b.get("name", "?") for b in bodies)
            raise ModelError(f"{path}: <worldbody> has {len(bodies)} top-level bodies ({names}); Pinocchio's MJCF "
                             "parser reads only the first: wrap them in one body without a joint at the origin")
    hint = " (a floating base can be fixed at its placement with --fix-base)"
    for free in root.iter("freejoint"):
        if not fix_base:
            raise ModelError(f"{path}: <freejoint> '{free.get('name', '')}' is floating (not a lower pair){hint}")
    for j in root.iter("joint"):
        if j.get("type") == "free" and not fix_base:
            raise ModelError(f"{path}: joint '{j.get('name', '')}' has unsupported type floating (type=\"free\"){hint}")
    for el in root.iter():
        for attr in ("pos", "quat", "axis", "euler", "axisangle", "anchor", "relpose", "xyaxes", "zaxis"):
            if el.get(attr) is not None:
                xml_numbers(el.get(attr), None, f"{path}: <{el.tag} '{one_line(el.get('name', ''))}'> {attr}")
    for j in root.iter("joint"):
        if j.get("axis") is not None and j.get("type", "hinge") in ("hinge", "slide"):
            nonzero_axis(xml_numbers(j.get("axis"), 3, ""), f"{path}: joint '{one_line(j.get('name', ''))}' axis")
    names = []
    for eq in root.findall("equality"):
        for i, c in enumerate(eq):
            if c.tag in ("connect", "weld"):
                names.append(c.get("name") or f"{c.tag}{len(names) + 1}")
    if not names:
        raise ModelError(f"{path}: no <connect> or <weld> in <equality>: a model needs at least one loop closure")
    return names


def load_mjcf(path: str | os.PathLike, closures: str | None = None, fix_base: bool = False) -> Mechanism:
    """Read an MJCF file as a :class:`Mechanism` (``connect`` = 3d, ``weld`` = 6d closures).

    ``fix_base`` fixes a free-joint root at its placement (else it is refused).

    Returns
    -------
    Mechanism
        As :func:`pinlocal.io.pinocchio.from_pinocchio`; the reference
        ``q = 0`` is the MJCF's zero configuration (closed when the equality
        constraints hold there, as Pinocchio places them so).
    """
    pin = _pin()
    path = os.fspath(path)
    if closures is not None:
        raise ModelError(f"{path}: --closures applies to URDF models; MJCF closures are its <equality> section")
    if not os.path.isfile(path):
        raise ModelError(f"{path}: no such file")
    names = _precheck(path, fix_base)
    try:
        with _quiet_stderr() as captured:
            out = pin.buildModelAndLegacyConstraintsFromMJCF(path)
    except Exception as exc:  # noqa: BLE001 - any parser failure is bad input
        msg = (captured.text.strip().splitlines() or [""])[0].strip() or (
            str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__)
        raise ModelError(f"{path}: cannot parse MJCF ({msg})") from None
    model, constraints = out[0], list(out[1])
    for i, cm in enumerate(constraints):
        if not cm.name:
            kind = "connect" if cm.type == pin.ContactType.CONTACT_3D else "weld"
            # Pinocchio keeps the file order but not the names
            cm.name = names[i] if len(names) == len(constraints) else f"{kind}{i + 1}"

    geometry = MjcfGeometry(path)

    desc = f"MJCF {os.path.basename(path)}: {len(constraints)} equality closure(s)"
    return from_pinocchio(model, constraints, name=model.name or os.path.basename(path), source=path,
                          description=desc, geometry=geometry, fix_base=fix_base)


@dataclass(frozen=True)
class MjcfGeometry:
    """Builds the geometry model of an MJCF file on demand (a plain object, so that robot models pickle)."""

    path: str

    def __call__(self, gtype):
        pin = _pin()
        with _quiet_stderr():
            model = pin.buildModelFromMJCF(self.path)
        return pin.buildGeomFromMJCF(model, self.path, gtype)
