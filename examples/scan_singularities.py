"""Finding singularities along paths, over a grid of inputs and over a design parameter (pinlocal scan).

1. slider-crank driven by its crank through a full half-turn and more: the two dead centres
   (type I with the slider as output) at crank displacements -pi/4 and 3pi/4;
2. change-point 4-bar driven by its crank: the flat configurations at pi/2 and 3pi/2 are
   bifurcations the crank angle cannot decide; --branch 1 goes straight on;
3. symmetric 5-bar on an 11 x 11 grid of its inputs: the type I curve and the workspace boundary
   (type II); a colour map with the singular curves (scan_grid.png);
4. the 5-bar on a straight input path tangent to its type I curve: the singular value touches zero
   between two samples (t = 4.37) without changing sign;
5. the slider-crank with a limit on its slider: the scan stops where the path reaches it;
6. flat 4-bar family: the critical designs p = 1 and p = 3 where the type of q0 changes;
7. a four-bar family along a crank path: Grashof's change point c* = (6 + 4 sqrt 21) / 15, where the
   crank stops turning round.

Usage: ``python examples/scan_singularities.py [OUT_DIR]`` (default: no files, only text).
"""
from __future__ import annotations

import math
import os
import sys
from dataclasses import replace

import numpy as np

import numpy as np

import pinlocal
from pinlocal.scan.report import scan_text


def run(out_dir: str | None = None) -> dict:
    res = {}
    sc = pinlocal.load(pinlocal.model_path("slider_crank"))
    r = pinlocal.scan(sc, sweep={"A": (-math.pi / 2, math.pi, 31)}, outputs=["slider"], show_progress=False)
    print(scan_text(r), "\n")
    res["dead_centres"] = [float(e.drive[0]) for e in r.events]

    cp = pinlocal.load(pinlocal.model_path("change_point_four_bar"))
    r = pinlocal.scan(cp, sweep={"A": (0.0, 2 * math.pi, 41)}, branch=[1, 1], show_progress=False)
    print(scan_text(r), "\n")
    res["bifurcations"] = [float(e.drive[0]) for e in r.events]

    fb = pinlocal.load(pinlocal.model_path("five_bar_symmetric"))
    r = pinlocal.scan(fb, sweep={"1": (-1, 1, 11), "5": (-1, 1, 11)}, outputs=["link3"], show_progress=False)
    print(scan_text(r).splitlines()[1], "\n")
    res["grid_curves"] = len(r.grid.curves)
    if out_dir:
        from pinlocal.viz.scan_plot import save_scan_plot
        save_scan_plot(r, os.path.join(out_dir, "scan_grid.png"))

    # a touching zero between samples: the input path is tangent to the type I curve at t = 4.37
    k = np.arange(11)
    path = {"1": -math.pi / 6 + 0.09 * (k - 4.37), "5": -math.pi / 6 + 0.21 * (k - 4.37)}
    r = pinlocal.scan(fb, path=path, outputs=["link3"], show_progress=False)
    print(scan_text(r), "\n")
    res["touch"] = r.events[0].t

    # a joint limit on the slider (passive): the scan stops where the path reaches it
    lim = replace(sc, limits=(None, None, None, (-1.0, 0.5)))
    r = pinlocal.scan(lim, sweep={"A": (0.0, -0.6, 7)}, show_progress=False)
    print(scan_text(r), "\n")
    res["limit"] = float(r.events[-1].drive[0])

    ff = pinlocal.load(pinlocal.model_path("flat_four_bar_family"))
    r = pinlocal.scan(ff, sweep={"p": (0.55, 4.05, 8)}, show_progress=False)
    print("\n".join(r.designs.text_lines()))
    res["critical_designs"] = [c["value"] for c in r.designs.changes]

    # along a path: the four-bar crank stops turning round below Grashof's change point c*
    gf = pinlocal.load(pinlocal.model_path("grashof_four_bar_family"))
    r = pinlocal.scan(gf, sweep={"c": (1.3, 1.9, 4), "A": (0.0, 2.5, 11)}, show_progress=False)
    print("\n".join(r.designs.text_lines()))
    res["grashof"] = r.designs.changes[0]["value"]
    return res


if __name__ == "__main__":
    run(sys.argv[1] if len(sys.argv) > 1 else None)
