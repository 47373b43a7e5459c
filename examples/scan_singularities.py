"""Finding singularities along paths, over a grid of inputs and over a design parameter (pinlocal scan).

1. slider-crank driven by its crank through a full half-turn and more: the two dead centres
   (type I with the slider as output) at crank displacements -pi/4 and 3pi/4;
2. change-point 4-bar driven by its crank: the flat configurations at pi/2 and 3pi/2 are
   bifurcations the crank angle cannot decide; --branch 1 goes straight on;
3. symmetric 5-bar on an 11 x 11 grid of its inputs: the type I curve and the workspace boundary
   (type II); a colour map with the singular curves (scan_grid.png);
4. flat 4-bar family: the critical designs p = 1 and p = 3 where the type of q0 changes.

Usage: ``python examples/scan_singularities.py [OUT_DIR]`` (default: no files, only text).
"""
from __future__ import annotations

import math
import os
import sys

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

    ff = pinlocal.load(pinlocal.model_path("flat_four_bar_family"))
    r = pinlocal.scan(ff, sweep={"p": (0.55, 4.05, 8)}, show_progress=False)
    print("\n".join(r.designs.text_lines()))
    res["critical_designs"] = [c["value"] for c in r.designs.changes]
    return res


if __name__ == "__main__":
    run(sys.argv[1] if len(sys.argv) > 1 else None)
