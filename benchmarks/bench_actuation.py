"""Benchmark of the actuation analysis (``pinlocal.analyze(..., inputs, outputs)``) against the plain analysis.

For each case: wall time (best of 3 after a warm-up) of the baseline ``pinlocal.analysis.analyze``
(SPEC 5.2 without actuation, rank strata included) and of the actuation analysis on top of it, split
into its parts: first order at q0 and at the nearby points of V (``higher_order=False``), and the
local analyses of the locked and welded linkages.  Cases: hand-built planar 5-bars and 3-RPR
(tests/test_actuation.py), the seed's linkages with one input, and the corpus robots when
``../shared`` is present.  Writes the table into docs/benchmarks.md between the actuation markers.

Usage::

    python benchmarks/bench_actuation.py [--no-write]
"""
from __future__ import annotations

import argparse
import os
import platform
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)
sys.path.insert(0, os.path.join(ROOT, "tests"))

import pinlocal  # noqa: E402
from pinlocal.actuation import actuation_analysis  # noqa: E402
from pinlocal.analysis import analyze  # noqa: E402


def _best(f, reps: int = 3) -> tuple[float, object]:
    out = f()
    best = float("inf")
    for _ in range(reps):
        t = time.perf_counter()
        out = f()
        best = min(best, time.perf_counter() - t)
    return best, out


def cases():
    from test_actuation import FIVE_BARS, RPR, five_bar
    yield "5-bar type II (exact)", five_bar(*FIVE_BARS["type_II"]), None, ["distal1"]
    yield "5-bar both (exact)", five_bar(*FIVE_BARS["both"]), None, ["distal1"]
    yield "3-RPR concurrent legs", RPR["concurrent"], None, ["platform"]
    yield "3-RPR congruent (self-motion)", RPR["congruent"], None, ["platform"]
    yield "seed 4-bar, input 1", pinlocal.load(pinlocal.model_path("four_bar")), ["1"], None
    yield "seed double-Watt, input 1", pinlocal.load(pinlocal.model_path("double_watt")), ["1"], None
    corpus = os.path.join(os.path.dirname(ROOT), "shared", "corpus", "example-parallel-robots")
    if not os.path.isdir(corpus):
        corpus = os.path.join(os.path.dirname(os.path.dirname(ROOT)), "shared", "corpus", "example-parallel-robots")
    if os.path.isdir(corpus):
        from pinlocal.assembly import assemble
        for name, outs in (("5bar_linkage", ["effector"]), ("robot_delta", ["effector"]), ("cassie_like", None)):
            m = assemble(pinlocal.load(os.path.join(corpus, name, "robot.urdf")))
            yield f"corpus {name}", m, None, outs


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--no-write", action="store_true")
    args = ap.parse_args()
    rows = ["| case | n | analyze (baseline) s | first order + generic s | + locked / welded linkages s | overhead |",
            "|---|---|---|---|---|---|"]
    for label, m, inputs, outputs in cases():
        tb, a = _best(lambda: analyze(m))
        t1, _ = _best(lambda: actuation_analysis(a, inputs, outputs, higher_order=False))
        t2, act = _best(lambda: actuation_analysis(a, inputs, outputs))
        rows.append(f"| {label} | {m.n} | {tb:.3f} | {t1:.3f} | {t2:.3f} | {t2 / tb:.2f}x |")
        print(rows[-1], f"type I {act.type_I}, type II {act.type_II}, locked {act.locked.json()}", flush=True)
    text = "\n".join(rows)
    header = (f"Machine: {platform.machine()}, Python {platform.python_version()}; best of 3 after a warm-up. "
              "`overhead` = full actuation analysis / baseline analysis of the same model in the same run.")
    if args.no_write:
        print(text)
        return
    path = os.path.join(ROOT, "docs", "benchmarks.md")
    doc = open(path, encoding="utf-8").read()
    a, b = "<!-- BEGIN actuation -->", "<!-- END actuation -->"
    block = f"{a}\n{header}\n\n{text}\n{b}"
    if a in doc:
        doc = doc[:doc.index(a)] + block + doc[doc.index(b) + len(b):]
    else:
        doc = doc.rstrip("\n") + "\n\n## actuation (issue: actuation, type I / II)\n\n" + block + "\n"
    with open(path, "w", encoding="utf-8") as fh:
        fh.write(doc)
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
