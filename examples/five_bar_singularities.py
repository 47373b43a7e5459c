"""Planar 5-bar robot: a regular configuration, a type I, a type II, and both at once (plus a self-motion).

Usage::

    python examples/five_bar_singularities.py [OUT_DIR]     # default: a new temporary folder

For each case the script writes the TOML model (``OUT_DIR/<case>.toml``), prints the actuation
paragraph of ``pinlocal analyze <case>.toml --outputs distal1`` and writes the meshcat page of
``pinlocal show <case>.toml --outputs distal1 --html OUT_DIR/<case>.html``.

The robot: base joints O1 = (0,0), O2 = (4,0) (the motors ``base1``, ``base2``, marked
``actuated = true``), cranks to the elbows A1, A2, distal links to the tip P; the output is the
distal link ``distal1`` (a whole body: its twist has three planar components).  The configurations
are chosen by hand, with integer coordinates:

* generic -- A1 = (0,2), P = (2,4), A2 = (5,2): no three of the relevant points collinear;
* type_I -- leg 2 stretched (O2, A2, P on the line x = 4): with distal1 fixed, crank 2 can still
  turn to first order (serial singularity; blocked at second order);
* type_II -- distal links aligned (A1, P, A2 on y = 2): with both motors locked the tip can move
  vertically to first order, blocked at second order: shaky, not a self-motion;
* both -- A1, P, A2, O2 all on x = 4;
* self_motion -- A1 = A2 and equal distal links: with both motors locked the two distal links
  swing together about A1 = A2, a finite motion (the page animates it).
"""
from __future__ import annotations

import os
import sys
import tempfile

import pinlocal
from pinlocal.cli import main as pinlocal_cli

CASES = {
    "generic": ((0, 0), (0, 2), (2, 4), (5, 2), (4, 0)),
    "type_I": ((0, 0), (0, 2), (4, 4), (4, 2), (4, 0)),
    "type_II": ((0, 0), (0, 2), (2, 2), (4, 2), (4, 0)),
    "both": ((0, 0), (4, 6), (4, 4), (4, 2), (4, 0)),
    "self_motion": ((0, 0), (2, 2), (2, 5), (2, 2), (4, 0)),
}
JOINTS = [("base1", ("ground", "crank1")), ("elbow1", ("crank1", "distal1")), ("tip", ("distal1", "distal2")),
          ("elbow2", ("distal2", "crank2")), ("base2", ("ground", "crank2"))]


def five_bar_toml(case: str, points) -> str:
    """The TOML screw model of the 5-bar with its joints at ``points`` (O1, A1, P, A2, O2)."""
    lines = [f'name = "planar 5-bar, {case}"',
             'description = "examples/five_bar_singularities.py: joints at ' +
             ", ".join(f"({x}, {y})" for x, y in points) + '"']
    for (name, bodies), (x, y) in zip(JOINTS, points):
        lines += ["", "[[joint]]", f'name = "{name}"', "axis = [0, 0, 1]", f"point = [{x}, {y}, 0]",
                  f'bodies = ["{bodies[0]}", "{bodies[1]}"]']
        if name.startswith("base"):
            lines.append("actuated = true")
    return "\n".join(lines) + "\n"


def run(out: str) -> dict:
    os.makedirs(out, exist_ok=True)
    results = {}
    for case, points in CASES.items():
        path = os.path.join(out, f"{case}.toml")
        with open(path, "w") as fh:
            fh.write(five_bar_toml(case, points))
        a = pinlocal.analyze(pinlocal.load(path), outputs=["distal1"])
        act = a.actuation
        results[case] = act
        print(f"=== {case}: type I {act.type_I}, type II {act.type_II}, locked {act.locked.json()}")
        print(act.text())
        page = os.path.join(out, f"{case}.html")
        pinlocal_cli(["show", path, "--outputs", "distal1", "--html", page, "--steps", "20"])
    return results


if __name__ == "__main__":
    folder = sys.argv[1] if len(sys.argv) > 1 else tempfile.mkdtemp(prefix="five_bar_singularities_")
    run(folder)
    print(f"models and pages in {folder}")
