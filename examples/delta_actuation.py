"""A planar "delta" robot (2 motors, effector kept parallel by two parallelograms): idle motion, and the
configuration where the two connecting rods overlap (with the motors locked the effector still swings).

Usage::

    python examples/delta_actuation.py [OUT_DIR] [--corpus DIR]

The robot is the architecture of Gepetto's ``robot_delta`` (example-parallel-robots) with integer /
rational coordinates: motors at O1 = (-1, 0), O2 = (1, 0), cranks 5/4 long, connecting rods 3 long to
the effector point P; a transmission rod parallel to crank 2 keeps the transmission body translating,
and a second rod parallel to connecting rod 2 keeps the effector translating.  The effector is pinned
at P through a small pin body with two coaxial joints (as the closure bodies of the URDF), which gives
one idle motion: the pin spins, nothing else moves.

* ``overlap``: the cranks meet, A1 = A2 = (0, -3/4), both rods point down to P = (0, -15/4): a type-II
  configuration whose extra motion is FINITE (with the motors locked, P swings about A1 = A2);
* ``generic``: the motors turned by 0.2 and 0.1 rad from there (``pinlocal.assemble`` with the motors
  held), a regular configuration.

With ``--corpus DIR`` (the folder ``example-parallel-robots``; default ``../shared/...`` when present)
the corpus ``robot_delta`` is analysed too at its assembled configuration: 3 idle motions (the spins
of its three closure bodies).  Text to stdout, meshcat pages to OUT_DIR (default: a temporary folder).
"""
from __future__ import annotations

import argparse
import os
import tempfile

import numpy as np

import pinlocal
from pinlocal.cli import main as pinlocal_cli

# (name, bodies, point); motors first
POINTS = {"O1": ("-1", "0"), "O2": ("1", "0"), "A": ("0", "-3/4"), "P": ("0", "-15/4"), "T1": ("1", "1/2"),
          "T2": ("0", "-1/4"), "T3": ("1/2", "-3/4"), "E3": ("1/2", "-15/4")}
JOINTS = [("mot1", ("ground", "crank1"), "O1"), ("mot2", ("ground", "crank2"), "O2"),
          ("elbow1", ("crank1", "rod1"), "A"), ("elbow2", ("crank2", "rod2"), "A"),
          ("tip1", ("rod1", "effector"), "P"), ("tip2", ("rod2", "pin"), "P"), ("pin", ("pin", "effector"), "P"),
          ("trans_base", ("ground", "transmission_rod"), "T1"), ("trans_top", ("transmission_rod", "transmission"), "T2"),
          ("trans_crank", ("crank2", "transmission"), "A"), ("copy_top", ("transmission", "copy_rod"), "T3"),
          ("copy_tip", ("copy_rod", "effector"), "E3")]


def delta_toml() -> str:
    lines = ['name = "planar delta, connecting rods overlapping"',
             'description = "examples/delta_actuation.py: robot_delta architecture with rational coordinates"']
    for name, (a, b), pt in JOINTS:
        x, y = POINTS[pt]
        lines += ["", "[[joint]]", f'name = "{name}"', "axis = [0, 0, 1]", f'point = ["{x}", "{y}", 0]',
                  f'bodies = ["{a}", "{b}"]'] + (["actuated = true"] if name.startswith("mot") else [])
    return "\n".join(lines) + "\n"


def report(title: str, a) -> None:
    act = a.actuation
    print(f"=== {title}: local DOF {a.local_dof}, {a.type}; passive DOF {act.at.passive} "
          f"(generic {act.generic.passive}), idle {act.generic.idle}, type II {act.type_II}, "
          f"locked {act.locked.json()}")
    print(act.text())


def run(out: str, corpus: str | None) -> dict:
    os.makedirs(out, exist_ok=True)
    path = os.path.join(out, "delta_overlap.toml")
    with open(path, "w") as fh:
        fh.write(delta_toml())
    m = pinlocal.load(path)
    results = {"overlap": pinlocal.analyze(m, outputs=["effector"])}
    report("rods overlapping", results["overlap"])
    pinlocal_cli(["show", path, "--outputs", "effector", "--html", os.path.join(out, "delta_overlap.html"),
                  "--steps", "20"])
    q = np.zeros(m.n)
    q[m.joint_index("mot1")], q[m.joint_index("mot2")] = 0.2, 0.1
    generic = pinlocal.assemble(m, q, hold=["mot1", "mot2"])
    results["generic"] = pinlocal.analyze(generic, outputs=["effector"])
    report("motors turned by 0.2, 0.1 rad", results["generic"])
    if corpus:
        robot = pinlocal.assemble(pinlocal.load(os.path.join(corpus, "robot_delta", "robot.urdf")))
        results["corpus"] = pinlocal.analyze(robot, outputs=["effector"])
        report("corpus robot_delta, assembled", results["corpus"])
    return results


if __name__ == "__main__":
    here = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    default = os.path.join(os.path.dirname(here), "shared", "corpus", "example-parallel-robots")
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", nargs="?", default=None)
    ap.add_argument("--corpus", default=default if os.path.isdir(default) else None)
    args = ap.parse_args()
    folder = args.out or tempfile.mkdtemp(prefix="delta_actuation_")
    run(folder, args.corpus)
    print(f"model and page in {folder}")
