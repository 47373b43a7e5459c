"""Generators of the synthetic models used by the benchmarks and shipped in ``models/``.

Every generator returns the text of a TOML screw model (SPEC 4.1) with exact
rational screws, so that the engine runs in exact mode.  Rational unit axes
come from the inverse stereographic projection
``(s, t) -> (2s, 2t, 1 - s^2 - t^2) / (1 + s^2 + t^2)``, which is a unit
vector with rational entries for rational ``s, t``.

Run ``python benchmarks/model_generators.py`` to (re)write
``models/random_spatial_6r.toml``, ``models/random_spatial_7r.toml``,
``models/random_spatial_mixed.toml``, ``models/bennett.toml`` and
``models/stewart_gough.toml``.
"""
from __future__ import annotations

import os
import random
from fractions import Fraction as F
from typing import Sequence

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def rational_unit(s: F, t: F) -> list[F]:
    """Unit vector with rational entries (inverse stereographic projection of ``(s, t)``)."""
    d = 1 + s * s + t * t
    return [2 * s / d, 2 * t / d, (1 - s * s - t * t) / d]


def random_rational(rng: random.Random, num: int = 6, den: int = 4) -> F:
    return F(rng.randint(-num, num), rng.randint(1, den))


def random_unit(rng: random.Random) -> list[F]:
    return rational_unit(F(rng.randint(-4, 4), rng.randint(1, 3)), F(rng.randint(-4, 4), rng.randint(1, 3)))


def fmt(v: F) -> str:
    v = F(v)
    return str(v.numerator) if v.denominator == 1 else f'"{v.numerator}/{v.denominator}"'


def vec(v: Sequence[F]) -> str:
    return "[" + ", ".join(fmt(x) for x in v) + "]"


def joint_toml(name: str, jtype: str, axis: Sequence[F], point: Sequence[F] | None = None,
               pitch: F | None = None, bodies: tuple[str, str] | None = None) -> str:
    lines = ["[[joint]]", f'name = "{name}"', f'type = "{jtype}"', f"axis = {vec(axis)}"]
    if point is not None:
        lines.append(f"point = {vec(point)}")
    if pitch is not None:
        lines.append(f"pitch = {fmt(pitch)}")
    if bodies is not None:
        lines.append(f'bodies = ["{bodies[0]}", "{bodies[1]}"]')
    return "\n".join(lines) + "\n"


def header(name: str, description: str) -> str:
    return f'name = "{name}"\ndescription = """{description}"""\n\n'


def random_loop_toml(n: int, seed: int, types: Sequence[str] | None = None, name: str | None = None,
                     description: str = "") -> str:
    """A single spatial loop of ``n`` joints with random rational screws (closed at q = 0: f(0) = I)."""
    rng = random.Random(seed)
    types = list(types) if types is not None else ["revolute"] * n
    out = header(name or f"Random spatial {n}-joint loop (seed {seed})", description)
    for i, jt in enumerate(types):
        axis = random_unit(rng)
        point = [random_rational(rng) for _ in range(3)]
        if jt == "prismatic":
            out += joint_toml(str(i + 1), jt, axis) + "\n"
        elif jt == "helical":
            out += joint_toml(str(i + 1), jt, axis, point, pitch=random_rational(rng, 2, 5)) + "\n"
        else:
            out += joint_toml(str(i + 1), jt, axis, point) + "\n"
    out += "[[loop]]\nname = \"L1\"\njoints = [" + ", ".join(f'"{i + 1}"' for i in range(n)) + "]\n"
    return out


# ------------------------------------------------------------------ Bennett

def _cs(t: F) -> tuple[F, F]:
    """cos and sin of the angle whose half-angle tangent is ``t``."""
    return (1 - t * t) / (1 + t * t), 2 * t / (1 + t * t)


def _mul(A, B):
    return [[sum(A[i][k] * B[k][j] for k in range(4)) for j in range(4)] for i in range(4)]


def _dh(theta_t: F, a: F, alpha_t: F):
    """Denavit-Hartenberg link transform Rz(theta) Tx(a) Rx(alpha), angles by half-angle tangents."""
    c, s = _cs(theta_t)
    ca, sa = _cs(alpha_t)
    return [[c, -s * ca, s * sa, a * c],
            [s, c * ca, -c * sa, a * s],
            [F(0), sa, ca, F(0)],
            [F(0), F(0), F(0), F(1)]]


def bennett_axes(tan_alpha2: F = F(1, 3), tan_beta2: F = F(1, 2), tan_theta2: F = F(1, 2)):
    """Joint axes (unit e_i, point p_i) of a Bennett linkage at a regular configuration, exactly.

    Bennett's conditions (Bennett 1903; e.g. McCarthy, *Geometric Design of
    Linkages*, ch. 9): DH twists ``alpha, beta, alpha, beta``, lengths
    ``a, b, a, b`` with ``a / sin(alpha) = b / sin(beta)``, offsets 0, and joint
    angles ``theta_3 = -theta_1``, ``theta_4 = -theta_2`` with
    ``tan(theta_1/2) tan(theta_2/2) = sin((beta+alpha)/2) / sin((beta-alpha)/2)
    = (tan(beta/2) + tan(alpha/2)) / (tan(beta/2) - tan(alpha/2))``.
    With rational half-angle tangents every entry is rational, and the
    product of the four link transforms is exactly the identity.
    """
    ta, tb, t1 = tan_alpha2, tan_beta2, tan_theta2
    a, b = _cs(ta)[1], _cs(tb)[1]          # a = sin(alpha), b = sin(beta)
    t2 = (tb + ta) / ((tb - ta) * t1)
    links = [(t1, a, ta), (t2, b, tb), (-t1, a, ta), (-t2, b, tb)]
    T = [[F(int(i == j)) for j in range(4)] for i in range(4)]
    axes = []
    for th, ln, al in links:
        axes.append(([T[0][2], T[1][2], T[2][2]], [T[0][3], T[1][3], T[2][3]]))
        T = _mul(T, _dh(th, ln, al))
    assert all(T[i][j] == (i == j) for i in range(4) for j in range(4)), "Bennett loop does not close"
    return axes


def bennett_toml() -> str:
    desc = ("Bennett's overconstrained spatial 4R linkage (G. T. Bennett, 'A new mechanism', Engineering 76, "
            "1903; conditions as in J. M. McCarthy, Geometric Design of Linkages, ch. 9) at a regular "
            "configuration.  DH parameters: twists alpha, beta, alpha, beta with tan(alpha/2) = 1/3, "
            "tan(beta/2) = 1/2, lengths a = sin(alpha) = 3/5, b = sin(beta) = 4/5, offsets 0, joint angles "
            "theta1 = -theta3 with tan(theta1/2) = 1/2 and tan(theta2/2) = (tb+ta)/((tb-ta) tan(theta1/2)) = 10; "
            "all entries rational, the DH loop closes exactly (benchmarks/model_generators.py).  "
            "Known: the four screws span a 3-system (rank 3, exact), 1 DOF, regular: the Bennett motion "
            "is a smooth curve (overconstrained: a generic spatial 4R loop is rigid).")
    out = header("Bennett linkage at a regular configuration", desc)
    for i, (e, p) in enumerate(bennett_axes()):
        out += joint_toml(str(i + 1), "revolute", e, p) + "\n"
    out += '[[loop]]\nname = "L1"\njoints = ["1", "2", "3", "4"]\n'
    return out


# ------------------------------------------------------------- Stewart-Gough

def stewart_gough_toml() -> str:
    """6-UPS Stewart-Gough-like platform, 36 joints, loops computed from ``bodies`` (5 FCs)."""
    desc = ("Stewart-Gough-like 6-UPS parallel platform (synthetic, benchmarks/model_generators.py): "
            "six legs, each a universal joint (two revolute joints, rational axes) on the base, a prismatic "
            "joint along the leg, a spherical joint (three revolute joints with concurrent rational axes) at "
            "the platform.  Base points on an irregular hexagon, rational unit leg directions, leg length 2.  "
            "36 joints, 32 bodies; the 5 fundamental cycles are computed from the bodies.  "
            "Known: generic configuration, rank 30 (exact), 6 DOF, regular.")
    out = header("Stewart-Gough-like 6-UPS platform (generic)", desc)
    base = [(F(3), F(0)), (F(2), F(3)), (F(-1), F(3)), (F(-3), F(1)), (F(-2), F(-2)), (F(1), F(-3))]
    dirs = [(F(1, 4), F(0)), (F(0), F(1, 3)), (F(-1, 3), F(1, 4)), (F(-1, 2), F(0)), (F(0), F(-1, 3)),
            (F(1, 3), F(-1, 5))]
    s_axes = [(F(2), F(1)), (F(-1), F(3)), (F(1, 2), F(-2))]
    for leg in range(6):
        bx, by = base[leg]
        b = [bx, by, F(0)]
        s, t = dirs[leg]
        d = rational_unit(s, t)                   # leg direction, upwards (z > 0)
        p = [b[i] + 2 * d[i] for i in range(3)]
        L = f"leg{leg + 1}"
        bodies = ["ground", f"{L}_cross", f"{L}_cyl", f"{L}_rod", f"{L}_s1", f"{L}_s2", "platform"]
        # U: two axes through the base point, rotated per leg so that the legs differ
        u1 = rational_unit(F(leg + 1, 3), F(1, 2))
        u2 = rational_unit(F(-1, leg + 2), F(2))
        joints = [("U1", "revolute", u1, b), ("U2", "revolute", u2, b), ("P", "prismatic", d, None)]
        for k, (ss, tt) in enumerate(s_axes):
            joints.append((f"S{k + 1}", "revolute", rational_unit(ss + F(leg, 7), tt), p))
        for k, (jn, jt, ax, pt) in enumerate(joints):
            out += joint_toml(f"{L}_{jn}", jt, ax, pt, bodies=(bodies[k], bodies[k + 1])) + "\n"
    return out


def write_models() -> None:
    models = os.path.join(ROOT, "models")
    files = {
        "bennett.toml": bennett_toml(),
        "random_spatial_6r.toml": random_loop_toml(
            6, 6, name="Random spatial 6R loop",
            description=("Synthetic: six revolute joints with random rational unit axes and rational points "
                         "(benchmarks/model_generators.py, seed 6).  Any screws close at q = 0 (f(0) = I).  "
                         "Known: generic, rank 6 = n (exact), so q0 is an isolated point of the c-space "
                         "(a generic 6R loop is rigid, finitely many assembly modes).")),
        "random_spatial_7r.toml": random_loop_toml(
            7, 7, name="Random spatial 7R loop",
            description=("Synthetic: seven revolute joints with random rational unit axes and rational points "
                         "(benchmarks/model_generators.py, seed 7).  Closed at q = 0 (f(0) = I).  "
                         "Known: generic, rank 6 (exact), 1 DOF, regular (a smooth curve through q0).")),
        "random_spatial_mixed.toml": random_loop_toml(
            7, 11, types=["revolute", "helical", "revolute", "prismatic", "revolute", "helical", "revolute"],
            name="Random spatial RHRPRHR loop",
            description=("Synthetic: a 7-joint spatial loop with revolute, helical (rational pitch) and "
                         "prismatic joints, random rational screws (benchmarks/model_generators.py, seed 11).  "
                         "Closed at q = 0.  Known: generic, rank 6 (exact), 1 DOF, regular.")),
        "stewart_gough.toml": stewart_gough_toml(),
    }
    for fn, text in files.items():
        with open(os.path.join(models, fn), "w") as fh:
            fh.write(text)
        print("wrote", os.path.join("models", fn))


if __name__ == "__main__":
    write_models()
