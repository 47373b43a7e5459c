"""Benchmark of ``pinlocal scan``: samples per second along a path, cells per second on a grid.

Same run, same machine, same paths:

* **scan** -- :func:`pinlocal.scan` (series predictor from the seed's expansion, corrector on the
  true loops, step control, monitors with event location and the full analysis at each event);
* **baseline** -- a naive Newton stepper (:func:`pinlocal.scan.tracking.naive_newton_path`: Newton on the
  passive joints from the previous sample, no predictor, no step control, no monitors, no events);
  on the grid every cell is solved by Newton from its left neighbour's solution;
* the grid serially and on a Dask ``LocalCluster`` with 2 worker processes (cluster start-up
  included, as a user of ``--workers 2`` sees it).

Paths: the slider-crank driven by its crank through both dead centres (outputs: the slider), the
symmetric 5-bar on a straight input path (one type I event); grid: the symmetric 5-bar on 11 x 11
input values (singular curves: type I and the workspace boundary = type II).  Writes the table
into docs/benchmarks.md between the scan markers.

Usage::

    python benchmarks/bench_scan.py [--no-write] [--no-dask]
"""
from __future__ import annotations

import argparse
import os
import platform
import sys
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

import pinlocal  # noqa: E402
from pinlocal.scan.tracking import Drive, naive_newton_path  # noqa: E402

BEGIN, END = "<!-- bench_scan:begin -->", "<!-- bench_scan:end -->"


def _best(fn, repeat: int = 2) -> tuple[float, object]:
    best, out = np.inf, None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def _paths():
    sc = pinlocal.load(pinlocal.model_path("slider_crank"))
    fb = pinlocal.load(pinlocal.model_path("five_bar_symmetric"))
    s = np.linspace(0.0, -0.7, 200)
    return [("slider-crank, crank -pi/2..pi", sc, {"A": np.linspace(-np.pi / 2, np.pi, 400)}, ["slider"]),
            ("symmetric 5-bar, x1 = -x5", fb, {"1": -s, "5": s}, ["link3"])]


def bench_paths() -> list[dict]:
    rows = []
    for label, m, path, outputs in _paths():
        N = len(next(iter(path.values())))
        ts, r = _best(lambda: pinlocal.scan(m, path=path, outputs=outputs, show_progress=False))
        d = Drive.from_table(m, list(path), np.column_stack(list(path.values())))
        tn, (Q, ok) = _best(lambda: naive_newton_path(m, d, np.zeros(m.n)))
        rows.append({"case": label, "samples": N, "events": len(r.events), "scan_s": ts, "naive_s": tn,
                     "scan_rate": len(r.trace.t) / ts, "naive_rate": N / tn, "naive_ok": int(ok.sum())})
    return rows


def _naive_grid(m, A, B) -> float:
    t0 = time.perf_counter()
    d0 = Drive.from_table(m, ["1", "5"], np.column_stack([np.full_like(B, A[0]), B]))
    Q0, _ = naive_newton_path(m, d0, np.zeros(m.n))
    for j in range(len(B)):
        d = Drive.from_table(m, ["1", "5"], np.column_stack([A, np.full_like(A, B[j])]))
        naive_newton_path(m, d, Q0[j])
    return time.perf_counter() - t0


def bench_grid(dask: bool) -> list[dict]:
    m = pinlocal.load(pinlocal.model_path("five_bar_symmetric"))
    A = B = np.linspace(-1, 1, 11)
    kw = dict(sweep={"1": (-1, 1, 11), "5": (-1, 1, 11)}, outputs=["link3"], show_progress=False)
    rows = []
    ts, r = _best(lambda: pinlocal.scan(m, **kw), repeat=1)
    cells = int(np.isfinite(r.grid.sigma_min).sum())
    rows.append({"case": "scan, serial", "cells": cells, "seconds": ts, "rate": cells / ts,
                 "curves": len(r.grid.curves)})
    if dask:
        td, rd = _best(lambda: pinlocal.scan(m, workers=2, **kw), repeat=1)
        rows.append({"case": "scan, Dask LocalCluster 2 workers (start-up included)", "cells": cells,
                     "seconds": td, "rate": cells / td, "curves": len(rd.grid.curves)})
    tn = _naive_grid(m, A, B)
    rows.append({"case": "naive Newton stepper (no events)", "cells": 121, "seconds": tn, "rate": 121 / tn,
                 "curves": 0})
    return rows


def table(paths: list[dict], grid: list[dict]) -> str:
    out = [f"Machine: {platform.processor() or platform.machine()}, Python {platform.python_version()}, "
           f"{os.cpu_count()} cores (shared); best of 2 for paths, one run for grids.", "",
           "| path | samples | events | scan [s] | samples/s | naive Newton [s] | samples/s | naive converged |",
           "|---|---|---|---|---|---|---|---|"]
    for r in paths:
        out.append(f"| {r['case']} | {r['samples']} | {r['events']} | {r['scan_s']:.2f} | {r['scan_rate']:.0f} | "
                   f"{r['naive_s']:.3f} | {r['naive_rate']:.0f} | {r['naive_ok']}/{r['samples']} |")
    out += ["", "| grid: symmetric 5-bar, 11 x 11 inputs | cells reached | seconds | cells/s | points on singular curves |",
            "|---|---|---|---|---|"]
    for r in grid:
        out.append(f"| {r['case']} | {r['cells']} | {r['seconds']:.2f} | {r['rate']:.1f} | {r['curves']} |")
    return "\n".join(out)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--no-write", action="store_true")
    ap.add_argument("--no-dask", action="store_true")
    args = ap.parse_args()
    text = table(bench_paths(), bench_grid(not args.no_dask))
    print(text)
    if args.no_write:
        return
    path = os.path.join(ROOT, "docs", "benchmarks.md")
    doc = open(path).read()
    block = f"{BEGIN}\n{text}\n{END}"
    if BEGIN in doc:
        doc = doc[:doc.index(BEGIN)] + block + doc[doc.index(END) + len(END):]
    else:
        doc = doc.rstrip() + "\n\n## scan (issue: singularities along paths, grids, designs)\n\n" + block + "\n"
    with open(path, "w") as fh:
        fh.write(doc)


if __name__ == "__main__":
    main()
