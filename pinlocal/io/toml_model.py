"""Loader of the TOML screw model (README: TOML screw model).

Numbers may be integers, floats, rational strings (``"-3/2"``) or arithmetic
of parameters and numbers (``"2*L"``); strings are parsed by
:func:`pinlocal.expr.parse_number`, never evaluated.
"""
from __future__ import annotations

import os
from dataclasses import replace
from fractions import Fraction
from typing import Any

try:  # Python >= 3.11
    import tomllib
except ModuleNotFoundError:  # pragma: no cover
    import tomli as tomllib  # type: ignore[no-redef]

from ..errors import ModelError
from ..expr import expand, free_symbols, is_exact, is_zero, parse_number
from ..mechanism import JOINT_TYPES, Joint, Loop, Mechanism, Mimic, fundamental_cycles
from ..screws import helical_screw, prismatic_screw, revolute_screw

__all__ = ["load_toml", "mechanism_from_dict"]

_JOINT_KEYS = {"name", "type", "axis", "point", "screw", "pitch", "bodies", "actuated", "mimic", "limits"}
_MIMIC_KEYS = {"joint", "multiplier", "offset"}
_LOOP_KEYS = {"name", "joints"}
_TOP_KEYS = {"name", "description", "parameters", "joint", "loop"}


def _known_fields(table: dict, allowed: set[str], where: str, what: str = "field") -> None:
    """Refuse the first unknown key of ``table`` in one line naming ``where`` and the allowed keys."""
    extra = set(table) - set(allowed)
    if extra:
        raise ModelError(f"{where}: unknown {what} '{sorted(extra)[0]}' (expected {', '.join(sorted(allowed))})")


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


def _vector(raw: Any, symbols: dict, where: str, size: int = 3) -> list:
    if not isinstance(raw, list) or len(raw) != size:
        raise ModelError(f"{where}: expected a list of {size} numbers")
    return [parse_number(v, symbols, f"{where}[{i}]") for i, v in enumerate(raw)]


AXIS_UNIT_TOL = 1e-6
"""Floating axes with ``| |e| - 1 | <= AXIS_UNIT_TOL`` are normalised; beyond it they are refused."""


def _unit_scale(axis: list, where: str) -> Any:
    """The factor ``1 / |axis|`` that makes ``axis`` a unit vector (1 for exact unit axes).

    Exact (integer / rational) axes must be exactly unit: a square root cannot be
    represented exactly.  Floating axes within :data:`AXIS_UNIT_TOL` of unit
    length are normalised (rounded decimals such as ``0.70710678``); beyond it
    they are refused as a probable mistake.
    """
    norm2 = expand(sum(a * a for a in axis))
    if free_symbols(norm2):
        raise ModelError(f"{where}: axis must be numeric (parameters are allowed in points and screws only)")
    if is_zero(norm2) or float(norm2) < 1e-300:
        raise ModelError(f"{where}: zero axis")
    if all(is_exact(a) for a in axis):
        if norm2 != 1:
            raise ModelError(f"{where}: axis is not a unit vector (|axis|^2 = {norm2}); "
                             "exact input cannot be normalised exactly (write it in decimals to have it normalised)")
        return Fraction(1)
    norm = float(norm2) ** 0.5
    if abs(norm - 1.0) > AXIS_UNIT_TOL:
        raise ModelError(f"{where}: axis is not a unit vector (|axis| = {norm:.9g}); floating axes are "
                         f"normalised only within {AXIS_UNIT_TOL:g} of unit length")
    return 1.0 / norm


def _normalised(scale: Any, where: str, notes: list) -> None:
    """Record that a floating axis was rescaled by ``scale`` (a note of every analysis of the model)."""
    if float(scale) != 1.0:       # not a rank decision: did normalising change any digit
        notes.append(f"{where}: floating axis normalised (|axis| was {1.0 / float(scale):.12g}; "
                     f"accepted within {AXIS_UNIT_TOL:g} of unit length)")


def _joint_screw(jr: dict, jtype: str, symbols: dict, where: str, notes: list) -> list:
    """The reference screw of one ``[[joint]]`` table (``screw`` or ``axis``/``point``/``pitch``), unit-normalised."""
    if "screw" in jr:
        if "axis" in jr or "point" in jr or "pitch" in jr:
            raise ModelError(f"{where}: give either screw or axis/point/pitch, not both")
        screw = _vector(jr["screw"], symbols, f"{where}.screw", 6)
        w = screw[:3]
        if jtype == "prismatic":
            if not all(is_zero(e) for e in w):
                raise ModelError(f"{where}.screw: a prismatic screw has zero angular part")
            scale = _unit_scale(screw[3:], f"{where}.screw")
        else:
            scale = _unit_scale(w, f"{where}.screw")
        if scale != 1:
            _normalised(scale, f"{where}.screw", notes)
            screw = [expand(e * scale) for e in screw]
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


def _mimic_spec(jr: dict, jname: str, symbols: dict, where: str) -> tuple[str, Any, Any] | None:
    """``(leader name, multiplier, offset)`` of a joint table's ``mimic = {joint, multiplier, offset}``, or None.

    The joint's value is ``multiplier * x_leader + offset`` (URDF ``<mimic>``); the multiplier stays
    exact when written as an integer or a rational string.  The screw of the table is the mimic
    joint's at the reference configuration, where its value is the offset.
    """
    raw = jr.get("mimic")
    if raw is None:
        return None
    if not isinstance(raw, dict):
        raise ModelError(f'{where}.mimic: expected a table {{ joint = "...", multiplier = ..., offset = ... }}')
    _known_fields(raw, _MIMIC_KEYS, f"{where}.mimic")
    leader = raw.get("joint")
    if not isinstance(leader, (str, int)) or isinstance(leader, bool):
        raise ModelError(f"{where}.mimic.joint: expected the name of the joint it follows")
    if str(leader) == jname:
        raise ModelError(f"{where}.mimic.joint: a joint cannot mimic itself")
    if jr.get("actuated", False) is True:
        raise ModelError(f"{where}.actuated: a mimic joint is driven by its leader '{leader}' (mark that one actuated)")
    a, b = (parse_number(raw.get(k, d), symbols, f"{where}.mimic.{k}") for k, d in (("multiplier", 1), ("offset", 0)))
    for k, v in (("multiplier", a), ("offset", b)):
        if free_symbols(v):
            raise ModelError(f"{where}.mimic.{k}: must be a number (parameters are allowed in points and screws only)")
    if is_zero(a):
        raise ModelError(f"{where}.mimic.multiplier: 0 makes the joint fixed (leave the joint out instead)")
    return str(leader), a, b


def _split_mimics(parsed: list, source: str) -> tuple[list[Joint], list[Mimic], list[tuple[int, int]]]:
    """Variables, mimic joints, and per ``[[joint]]`` table its loop entry ``(variable, mimic index or -1)``.

    ``parsed`` holds ``(Joint, mimic spec or None)`` in file order.  A mimic must follow a joint of
    the file that is not itself a mimic (which also excludes cycles of mimics).
    """
    names = [j.name for j, _ in parsed]
    mimicking = {j.name for j, spec in parsed if spec is not None}
    joints = [j for j, spec in parsed if spec is None]
    var = {j.name: i for i, j in enumerate(joints)}
    mimics: list[Mimic] = []
    refs: list[tuple[int, int]] = []
    for j, spec in parsed:
        if spec is None:
            refs.append((var[j.name], -1))
            continue
        leader, a, b = spec
        where = f"{source}: joint '{j.name}'.mimic.joint"
        if leader not in names:
            raise ModelError(f"{where}: unknown joint '{leader}'")
        if leader in mimicking:
            raise ModelError(f"{where}: '{leader}' is itself a mimic joint (a mimic follows an independent joint)")
        refs.append((var[leader], len(mimics)))
        mimics.append(Mimic(j.name, j.type, j.screw, var[leader], a, float(b), j.bodies))
    return joints, mimics, refs


def _loop(name: str, entries: list[tuple[int, int]], signs: list[int], with_mimics: bool) -> Loop:
    """A :class:`Loop` from ``(variable, mimic index or -1)`` entries."""
    return Loop(name, tuple(v for v, _ in entries), tuple(signs), None,
                tuple(m for _, m in entries) if with_mimics else ())


def _explicit_loops(loops_raw: object, names: list[str], refs: list[tuple[int, int]], source: str,
                    with_mimics: bool) -> list[Loop]:
    """The ``[[loop]]`` tables: joint names (``-name`` against the joint's sense) resolved to loop entries."""
    if not isinstance(loops_raw, list) or not loops_raw:
        raise ModelError(f"{source}: loop: expected [[loop]] tables")
    loops = []
    for k, lr in enumerate(loops_raw):
        where = f"{source}: loop[{k + 1}]"
        if not isinstance(lr, dict):
            raise ModelError(f"{where}: expected a table")
        lname = str(lr.get("name", f"L{k + 1}"))
        where = f"{source}: loop '{lname}'"
        _known_fields(lr, _LOOP_KEYS, where)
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
        loops.append(_loop(lname, [refs[j] for j in idx], signs, with_mimics))
    return loops


def _limits(jr: dict, where: str) -> tuple[float, float] | None:
    """The joint's optional ``limits = [lower, upper]`` (radians / model length units); ``None`` if absent."""
    if "limits" not in jr:
        return None
    raw = jr["limits"]
    if not isinstance(raw, list) or len(raw) != 2:
        raise ModelError(f"{where}.limits: expected [lower, upper]")
    lo, hi = (float(parse_number(v, {}, f"{where}.limits[{i}]")) for i, v in enumerate(raw))
    if not lo < hi:
        raise ModelError(f"{where}.limits: lower {lo:g} must be below upper {hi:g}")
    return lo, hi


def mechanism_from_dict(data: dict, source: str = "<dict>") -> Mechanism:
    """Build a :class:`Mechanism` from the parsed TOML document (see README: TOML screw model)."""
    if not isinstance(data, dict):
        raise ModelError(f"{source}: not a TOML table")
    _known_fields(data, _TOP_KEYS, source, "top-level field")
    name = data.get("name", os.path.splitext(os.path.basename(source))[0])
    if not isinstance(name, str):
        raise ModelError(f"{source}: name: expected a string")
    description = data.get("description", "")
    params_raw = data.get("parameters", {})
    if not isinstance(params_raw, dict):
        raise ModelError(f"{source}: parameters: expected a table")
    symbols: dict = {}
    values: dict = {}
    for pname, pval in params_raw.items():
        if not pname.isidentifier() or pname.startswith("_"):
            raise ModelError(f"{source}: parameters.{pname}: not a valid parameter name")
        if pname in [f"x{i}" for i in range(1, 1000)]:
            raise ModelError(f"{source}: parameters.{pname}: name clashes with a joint variable")
        import sympy as sp           # a model with symbolic parameters: the only TOML that needs sympy
        symbols[pname] = sp.Symbol(pname)
        if isinstance(pval, str) and any(c.isalpha() or c == "_" for c in pval.replace("e", "").replace("E", "")):
            raise ModelError(f"{source}: parameters.{pname}: the default value must be a number, got '{pval}'")
        values[pname] = parse_number(pval, {}, f"{source}: parameters.{pname}")

    joints_raw = data.get("joint")
    if not isinstance(joints_raw, list) or not joints_raw:
        raise ModelError(f"{source}: joint: at least one [[joint]] table is required")
    parsed: list[tuple[Joint, tuple | None]] = []
    notes: list[str] = []
    names: list[str] = []
    actuated: list[str] = []
    limits: dict[str, tuple[float, float]] = {}
    for k, jr in enumerate(joints_raw):
        where = f"{source}: joint[{k + 1}]"
        if not isinstance(jr, dict):
            raise ModelError(f"{where}: expected a table")
        _known_fields(jr, _JOINT_KEYS, where)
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
        mimic = _mimic_spec(jr, jname, symbols, where)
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
        lim = _limits(jr, where)
        if lim is not None:
            limits[jname] = lim
        parsed.append((Joint(jname, jtype, tuple(expand(e) for e in screw), bodies), mimic))
        names.append(jname)
    joints, mimics, refs = _split_mimics(parsed, source)
    mimics = [replace(m, limits=limits[m.name]) if m.name in limits else m for m in mimics]

    loops_raw = data.get("loop")
    if loops_raw is not None:
        loops = _explicit_loops(loops_raw, names, refs, source, bool(mimics))
    else:
        if any(j.bodies is None for j, _ in parsed):
            missing = next(j.name for j, _ in parsed if j.bodies is None)
            raise ModelError(f"{source}: joint '{missing}'.bodies: needed when no [[loop]] is given")
        cycles = fundamental_cycles([j.bodies for j, _ in parsed], where=source)     # mimic joints are edges too
        if not cycles:
            raise ModelError(f"{source}: the joints form no closed loop")
        loops = [_loop(f"L{k + 1}", [refs[j] for j in idx], list(signs), bool(mimics))
                 for k, (idx, signs) in enumerate(cycles)]

    # joints in no loop are serial joints, kept as free variables in every format (robots have them:
    # hip joints above a knee four-bar); analyze names them in a note (pinlocal.validate.free_joints)

    return Mechanism(name=name, joints=tuple(joints), loops=tuple(loops),
                     parameters=tuple(symbols), parameter_values=values,
                     description=str(description), source=source, actuated=tuple(actuated),
                     notes=tuple(notes), mimics=tuple(mimics),
                     limits=tuple(limits.get(j.name) for j in joints) if limits else ())
