"""Loader of the TOML screw model (SPEC 4.1).

Numbers may be integers, floats, rational strings (``"-3/2"``) or arithmetic
of parameters and numbers (``"2*L"``); strings are parsed by
:func:`pinlocal.expr.parse_number`, never evaluated.
"""
from __future__ import annotations

import os
from typing import Any

import sympy as sp

try:  # Python >= 3.11
    import tomllib
except ModuleNotFoundError:  # pragma: no cover
    import tomli as tomllib  # type: ignore[no-redef]

from ..errors import ModelError
from ..expr import is_exact, parse_number
from ..mechanism import JOINT_TYPES, Joint, Loop, Mechanism, fundamental_cycles
from ..screws import helical_screw, prismatic_screw, revolute_screw

__all__ = ["load_toml", "mechanism_from_dict"]

_JOINT_KEYS = {"name", "type", "axis", "point", "screw", "pitch", "bodies", "actuated"}
_LOOP_KEYS = {"name", "joints"}
_TOP_KEYS = {"name", "description", "parameters", "joint", "loop"}


def load_toml(path: str | os.PathLike) -> Mechanism:
    """Read a TOML screw model.

    Raises
    ------
    ModelError
        With one line naming the file and the field at fault.
    """
    path = os.fspath(path)
    try:
        with open(path, "rb") as fh:
            data = tomllib.load(fh)
    except FileNotFoundError:
        raise ModelError(f"{path}: no such file") from None
    except tomllib.TOMLDecodeError as exc:
        raise ModelError(f"{path}: malformed TOML ({exc})") from None
    except UnicodeDecodeError:
        raise ModelError(f"{path}: malformed TOML (not UTF-8 text)") from None
    except OSError as exc:
        raise ModelError(f"{path}: cannot read ({exc.strerror})") from None
    return mechanism_from_dict(data, source=path)


def _vector(raw: Any, symbols: dict, where: str, size: int = 3) -> list[sp.Expr]:
    if not isinstance(raw, list) or len(raw) != size:
        raise ModelError(f"{where}: expected a list of {size} numbers")
    return [parse_number(v, symbols, f"{where}[{i}]") for i, v in enumerate(raw)]


AXIS_UNIT_TOL = 1e-6
"""Floating axes with ``| |e| - 1 | <= AXIS_UNIT_TOL`` are normalised; beyond it they are refused."""


def _unit_scale(axis: list[sp.Expr], where: str) -> sp.Expr:
    """The factor ``1 / |axis|`` that makes ``axis`` a unit vector (1 for exact unit axes).

    Exact (integer / rational) axes must be exactly unit: a square root cannot be
    represented exactly.  Floating axes within :data:`AXIS_UNIT_TOL` of unit
    length are normalised (rounded decimals such as ``0.70710678``); beyond it
    they are refused as a probable mistake.
    """
    norm2 = sp.expand(sum(a * a for a in axis))
    if norm2.free_symbols:
        raise ModelError(f"{where}: axis must be numeric (parameters are allowed in points and screws only)")
    if norm2.is_zero or float(norm2) < 1e-300:
        raise ModelError(f"{where}: zero axis")
    if all(is_exact(a) for a in axis):
        if norm2 != 1:
            raise ModelError(f"{where}: axis is not a unit vector (|axis|^2 = {norm2}); "
                             "exact input cannot be normalised exactly (write it in decimals to have it normalised)")
        return sp.Integer(1)
    norm = float(norm2) ** 0.5
    if abs(norm - 1.0) > AXIS_UNIT_TOL:
        raise ModelError(f"{where}: axis is not a unit vector (|axis| = {norm:.9g}); floating axes are "
                         f"normalised only within {AXIS_UNIT_TOL:g} of unit length")
    return sp.Float(1.0 / norm)


def _normalised(scale: sp.Expr, where: str, notes: list) -> None:
    """Record that a floating axis was rescaled by ``scale`` (a note of every analysis of the model)."""
    if float(scale) != 1.0:       # not a rank decision: did normalising change any digit
        notes.append(f"{where}: floating axis normalised (|axis| was {1.0 / float(scale):.12g}; "
                     f"accepted within {AXIS_UNIT_TOL:g} of unit length)")


def _joint_screw(jr: dict, jtype: str, symbols: dict, where: str, notes: list) -> list[sp.Expr]:
    """The reference screw of one ``[[joint]]`` table (``screw`` or ``axis``/``point``/``pitch``), unit-normalised."""
    if "screw" in jr:
        if "axis" in jr or "point" in jr or "pitch" in jr:
            raise ModelError(f"{where}: give either screw or axis/point/pitch, not both")
        screw = _vector(jr["screw"], symbols, f"{where}.screw", 6)
        w = screw[:3]
        if jtype == "prismatic":
            # is_zero, not != 0: a floating 0.0 is not equal to 0 in sympy >= 1.13
            if not all(sp.expand(e).is_zero for e in w):
                raise ModelError(f"{where}.screw: a prismatic screw has zero angular part")
            scale = _unit_scale(screw[3:], f"{where}.screw")
        else:
            scale = _unit_scale(w, f"{where}.screw")
        if scale != 1:
            _normalised(scale, f"{where}.screw", notes)
            screw = [sp.expand(e * scale) for e in screw]
    else:
        if "axis" not in jr:
            raise ModelError(f"{where}.axis: missing (or give screw)")
        axis = _vector(jr["axis"], symbols, f"{where}.axis")
        scale = _unit_scale(axis, f"{where}.axis")
        if scale != 1:
            _normalised(scale, f"{where}.axis", notes)
            axis = [e * scale for e in axis]
        if jtype == "prismatic":
            if "pitch" in jr:
                raise ModelError(f"{where}.pitch: only helical joints have a pitch")
            screw = prismatic_screw(axis)
        else:
            if "point" not in jr:
                raise ModelError(f"{where}.point: missing")
            point = _vector(jr["point"], symbols, f"{where}.point")
            if jtype == "helical":
                if "pitch" not in jr:
                    raise ModelError(f"{where}.pitch: missing for a helical joint")
                pitch = parse_number(jr["pitch"], symbols, f"{where}.pitch")
                screw = helical_screw(axis, point, pitch)
            else:
                if "pitch" in jr:
                    raise ModelError(f"{where}.pitch: only helical joints have a pitch")
                screw = revolute_screw(axis, point)
    return screw


def _actuated(jr: dict, where: str) -> bool:
    """The joint's ``actuated`` flag (an input of the actuation analysis); default false."""
    act = jr.get("actuated", False)
    if not isinstance(act, bool):
        raise ModelError(f"{where}.actuated: expected true or false")
    return act


def mechanism_from_dict(data: dict, source: str = "<dict>") -> Mechanism:
    """Build a :class:`Mechanism` from the parsed TOML document (see SPEC 4.1)."""
    if not isinstance(data, dict):
        raise ModelError(f"{source}: not a TOML table")
    extra = set(data) - _TOP_KEYS
    if extra:
        raise ModelError(f"{source}: unknown top-level field '{sorted(extra)[0]}' "
                         f"(expected {', '.join(sorted(_TOP_KEYS))})")
    name = data.get("name", os.path.splitext(os.path.basename(source))[0])
    if not isinstance(name, str):
        raise ModelError(f"{source}: name: expected a string")
    description = data.get("description", "")
    params_raw = data.get("parameters", {})
    if not isinstance(params_raw, dict):
        raise ModelError(f"{source}: parameters: expected a table")
    symbols: dict[str, sp.Symbol] = {}
    values: dict[str, sp.Expr] = {}
    for pname, pval in params_raw.items():
        if not pname.isidentifier() or pname.startswith("_"):
            raise ModelError(f"{source}: parameters.{pname}: not a valid parameter name")
        if pname in [f"x{i}" for i in range(1, 1000)]:
            raise ModelError(f"{source}: parameters.{pname}: name clashes with a joint variable")
        symbols[pname] = sp.Symbol(pname)
        if isinstance(pval, str) and any(c.isalpha() or c == "_" for c in pval.replace("e", "").replace("E", "")):
            raise ModelError(f"{source}: parameters.{pname}: the default value must be a number, got '{pval}'")
        values[pname] = parse_number(pval, {}, f"{source}: parameters.{pname}")

    joints_raw = data.get("joint")
    if not isinstance(joints_raw, list) or not joints_raw:
        raise ModelError(f"{source}: joint: at least one [[joint]] table is required")
    joints: list[Joint] = []
    notes: list[str] = []
    names: list[str] = []
    actuated: list[str] = []
    for k, jr in enumerate(joints_raw):
        where = f"{source}: joint[{k + 1}]"
        if not isinstance(jr, dict):
            raise ModelError(f"{where}: expected a table")
        extra = set(jr) - _JOINT_KEYS
        if extra:
            raise ModelError(f"{where}: unknown field '{sorted(extra)[0]}'")
        jname = jr.get("name", str(k + 1))
        if not isinstance(jname, (str, int)) or isinstance(jname, bool):
            raise ModelError(f"{where}.name: expected a string")
        jname = str(jname)
        if jname in names:
            raise ModelError(f"{where}.name: duplicate joint name '{jname}'")
        if jname.startswith("-"):
            raise ModelError(f"{where}.name: a joint name may not start with '-'")
        where = f"{source}: joint '{jname}'"
        jtype = jr.get("type", "revolute")
        if jtype not in JOINT_TYPES:
            raise ModelError(f"{where}.type: '{jtype}' is not one of {', '.join(JOINT_TYPES)}")
        screw = _joint_screw(jr, jtype, symbols, where, notes)
        bodies = jr.get("bodies")
        if bodies is not None:
            if (not isinstance(bodies, list) or len(bodies) != 2
                    or not all(isinstance(b, str) for b in bodies)):
                raise ModelError(f"{where}.bodies: expected two body names")
            if bodies[0] == bodies[1]:
                raise ModelError(f"{where}.bodies: a joint must connect two different bodies")
            bodies = (bodies[0], bodies[1])
        if _actuated(jr, where):
            actuated.append(jname)
        joints.append(Joint(jname, jtype, tuple(sp.expand(e) for e in screw), bodies))
        names.append(jname)

    loops_raw = data.get("loop")
    loops: list[Loop] = []
    if loops_raw is not None:
        if not isinstance(loops_raw, list) or not loops_raw:
            raise ModelError(f"{source}: loop: expected [[loop]] tables")
        for k, lr in enumerate(loops_raw):
            where = f"{source}: loop[{k + 1}]"
            if not isinstance(lr, dict):
                raise ModelError(f"{where}: expected a table")
            lname = str(lr.get("name", f"L{k + 1}"))
            where = f"{source}: loop '{lname}'"
            extra = set(lr) - _LOOP_KEYS
            if extra:
                raise ModelError(f"{where}: unknown field '{sorted(extra)[0]}'")
            seq = lr.get("joints")
            if not isinstance(seq, list) or len(seq) < 2:
                raise ModelError(f"{where}.joints: expected a list of at least two joint names")
            idx, signs = [], []
            for entry in seq:
                token = str(entry).strip()
                sgn = 1
                if token.startswith("-"):
                    sgn, token = -1, token[1:].strip()
                elif token.startswith("+"):
                    token = token[1:].strip()
                if token not in names:
                    raise ModelError(f"{where}.joints: unknown joint '{token}'")
                j = names.index(token)
                if j in idx:
                    raise ModelError(f"{where}.joints: joint '{token}' occurs twice")
                idx.append(j)
                signs.append(sgn)
            loops.append(Loop(lname, tuple(idx), tuple(signs)))
    else:
        if any(j.bodies is None for j in joints):
            missing = next(j.name for j in joints if j.bodies is None)
            raise ModelError(f"{source}: joint '{missing}'.bodies: needed when no [[loop]] is given")
        cycles = fundamental_cycles([j.bodies for j in joints], where=source)
        if not cycles:
            raise ModelError(f"{source}: the joints form no closed loop")
        for k, (idx, signs) in enumerate(cycles):
            loops.append(Loop(f"L{k + 1}", idx, signs))

    # joints in no loop are serial joints, kept as free variables in every format (robots have them:
    # hip joints above a knee four-bar); analyze names them in a note (pinlocal.validate.free_joints)

    return Mechanism(name=name, joints=tuple(joints), loops=tuple(loops),
                     parameters=tuple(symbols), parameter_values=values,
                     description=str(description), source=source, actuated=tuple(actuated),
                     notes=tuple(notes))
