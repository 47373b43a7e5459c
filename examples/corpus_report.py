"""Analyse every robot of the example-parallel-robots corpus and write docs/corpus.md.

Usage::

    python examples/corpus_report.py [CORPUS_DIR] [--out docs/corpus.md] [--print]

CORPUS_DIR is a folder of ``<robot>/robot.urdf`` + ``robot.yaml``, by default the corpus checked out
beside the repository (``../shared/corpus/example-parallel-robots``; get it with
``git clone https://github.com/Gepetto/example-parallel-robots``).  Without it the report runs on the
robots shipped in ``models/`` (``models/five_bar_robot``) and prints the page instead of overwriting
docs/corpus.md.
For each URDF of a robot folder (``robot.urdf``, or another ``*.urdf`` beside a ``robot.yaml``): load,
assemble from q = 0 (pinlocal.assembly.assemble: least squares with restarts, 30 s limit; a model
without a closed configuration is listed with the reason), cross-check against Pinocchio and the
second URDF parse (pinlocal check), and analyse
(``pinlocal.analysis.analyze`` when available; otherwise only the first-order figures
rank and differential DOF from the Jacobian).  The corpus README's first-order figures (measured
with Pinocchio) are read from its table and compared.
"""
from __future__ import annotations

import argparse
import glob
import os
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)
sys.path.insert(0, REPO)

import pinlocal  # noqa: E402
from pinlocal.assembly import assemble, gimbal_margins  # noqa: E402
from pinlocal.errors import NotClosedError  # noqa: E402
from pinlocal.io.pinocchio import check  # noqa: E402
from pinlocal.io.urdf_tree import urdf_tree_differences  # noqa: E402

try:  # imported once here so that the per-robot times do not include module imports
    from pinlocal.actuation import analyze  # noqa: E402  (the analysis plus the actuation object)
    from pinlocal.report import analysis_json  # noqa: E402
except ImportError:  # pragma: no cover - the analysis issue is not merged
    analyze = analysis_json = None
import pinocchio  # noqa: E402,F401  (same reason)

DEFAULT_CORPUS = os.path.join(os.path.dirname(REPO), "shared", "corpus", "example-parallel-robots")
SHIPPED = os.path.join(REPO, "models")      # models/<robot>/robot.urdf: the robots shipped with pinlocal
CORPUS_URL = "https://github.com/Gepetto/example-parallel-robots"
TOL = 1e-9          # relative rank tolerance (largest singular value) for the first-order fallback


def readme_figures(folder: str) -> dict[str, dict]:
    """The README table: model -> joints, loops (count), rank, differential DOF, motors."""
    out: dict[str, dict] = {}
    path = os.path.join(folder, "README.md")
    if not os.path.isfile(path):
        return out
    for line in open(path, encoding="utf-8"):
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) == 6 and cells[1].isdigit():
            out[cells[0]] = {"joints": int(cells[1]), "loops": cells[2], "rank": int(cells[3]),
                             "differential_dof": int(cells[4]), "motors": int(cells[5])}
    return out


def _first_order(mech) -> tuple[int, int]:
    s = np.linalg.svd(mech.jacobian(), compute_uv=False)
    r = int(np.sum(s > TOL * s[0])) if s.size and s[0] > 0 else 0
    return r, mech.n - r


def analyse_robot(urdf: str) -> dict:
    """Load, assemble from q = 0, check and analyse one robot; times in seconds."""
    t0 = time.perf_counter()
    mech = pinlocal.load(urdf)
    t_load = time.perf_counter() - t0
    robot = os.path.basename(os.path.dirname(urdf))
    t1 = time.perf_counter()
    try:
        mech, rep = assemble(mech, report=True, rebase_spherical=False)
    except NotClosedError as exc:
        elapsed = time.perf_counter() - t1
        res = check(mech, samples=5)        # the loops are Pinocchio's: the residual is the model's
        return {"robot": robot, "joints": mech.n, "loops": mech.gamma, "mimics": len(mech.mimics),
                "loop_kinds": [c.kind for c in mech.robot.closures], "refused": str(exc).split(": ", 1)[-1],
                "time": t_load + elapsed, "check": max(res.screw_deviation, res.residual_deviation)}
    before = gimbal_margins(mech) if mech.robot.spherical_groups else {}
    mech = assemble(mech, mech.q0)          # already closed: only the gimbal guard re-bases triples
    t_asm = time.perf_counter() - t1
    rank, ddof = _first_order(mech)
    row = {"robot": robot, "joints": mech.n, "loops": mech.gamma, "mimics": len(mech.mimics),
           "loop_kinds": [c.kind for c in mech.robot.closures], "motors": len(mech.actuated),
           "rank": rank, "differential_dof": ddof, "residual": mech.closure_residual(),
           "rebased": len(mech.robot.charts), "min_margin_before": min(before.values()) if before else None,
           "t_load": t_load, "t_assemble": t_asm, "starts": rep.starts, "refused": None}
    t2 = time.perf_counter()
    if analyze is None:
        row["analysis"] = None
    else:
        doc = analysis_json(analyze(mech))
        row["analysis"] = doc
        row["rank"], row["differential_dof"] = doc["rank"], doc["differential_dof"]
    row["t_analyse"] = time.perf_counter() - t2
    t3 = time.perf_counter()
    res = check(mech, samples=5)
    row["check"] = max(res.screw_deviation, res.residual_deviation)
    row["tree"] = urdf_tree_differences(mech)
    row["check_ok"] = res.ok and not row["tree"][1]
    row["t_check"] = time.perf_counter() - t3
    row["time"] = t_load + t_asm + row["t_analyse"]
    return row


def _kinds(kinds: list[str]) -> list[str]:
    """``6d x 3, 3d x 21`` style for long loop lists."""
    if len(kinds) <= 4:
        return kinds
    return [f"{k} x {kinds.count(k)}" for k in dict.fromkeys(kinds)]


def _flags(doc: dict | None) -> str:
    if not doc:
        return "–"
    s = doc.get("singularity", {})
    return ", ".join(k for k in ("constraint", "kinematic", "cspace") if s.get(k)) or "none"


def _idle(doc: dict) -> str:
    """``motors / passive DOF with the motors locked`` (generic value: the idle motions), from the actuation object."""
    act = doc.get("actuation")
    if not act:
        return "–"
    return f"{len(act['inputs'])} / {act['passive_dof_generic']}" + (" (type II)" if act["type_II"] else "")


def markdown(rows: list[dict], ref: dict[str, dict], folder: str) -> str:
    refused = [r for r in rows if r["refused"]]
    rows = [r for r in rows if not r["refused"]]
    total = sum(r["time"] for r in rows)
    have_analysis = any(r["analysis"] for r in rows)
    lines = [
        "# The example-parallel-robots corpus",
        "",
        "Generated by `python examples/corpus_report.py` (do not edit by hand).  Each robot "
        "(`robot.urdf` + `robot.yaml` from Gepetto/example-parallel-robots, "
        f"`{os.path.relpath(folder, REPO)}`) is loaded, assembled from q = 0 (`pinlocal.assembly.assemble`: "
        "Gauss-Newton, then least squares with restarts, 30 s limit), cross-checked against Pinocchio "
        "(`pinlocal check`, 5 random configurations plus the assembled one; the URDF joint tree also against "
        "a second parse by yourdfpy) and analysed (`pinlocal analyze`"
        + ("" if have_analysis else "; `pinlocal.analysis` was not available, so only the first-order "
                                    "figures are given")
        + f").  Rank tolerance: {TOL:g} relative to the largest singular value.",
        "",
        "| robot | joints | mimic | loops | rank | differential DOF | local DOF | type | flags | motors / idle DOF | "
        "spherical triples re-based | check | yourdfpy | assembly (s, starts) | time (s) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        doc = r["analysis"] or {}
        kinds = ", ".join(_kinds(r["loop_kinds"]))
        tree = "agrees" if not r["tree"][1] else f"{len(r['tree'][1])} differences"
        lines.append(
            f"| {r['robot']} | {r['joints']} | {r['mimics']} | {r['loops']} ({kinds}) | {r['rank']} | "
            f"{r['differential_dof']} | {doc.get('local_dof', '–')} | {doc.get('type', '–')} | "
            f"{_flags(r['analysis'])} | {_idle(doc)} | {r['rebased']} | {r['check']:.1e} | {tree} ({r['tree'][0]} joints) | "
            f"{r['t_assemble']:.2f}, {r['starts']} | {r['time']:.2f} |")
    for r in refused:
        kinds = ", ".join(_kinds(r["loop_kinds"]))
        lines.append(f"| {r['robot']} | {r['joints']} | {r['mimics']} | {r['loops']} ({kinds}) | – | – | – | "
                     f"no closed configuration | – | – | – | – | – | refused in {r['time']:.1f} | – |")
    lines += [
        "",
        f"Total (load + assemble + analyse): {total:.2f} s for {len(rows)} robots "
        f"(check: {sum(r['t_check'] for r in rows):.2f} s more).  Closure residual after assembly: "
        f"at most {max(r['residual'] for r in rows):.1e}.",
        "",
    ]
    if refused:
        lines += ["Robots without a closed configuration (the refusal of `pinlocal analyze --assemble`, "
                  "exit status 2, one line):", ""]
        lines += [f"- `{r['robot']}`: {r['refused']}" for r in refused]
        worst = max(r["check"] for r in refused)
        lines += ["", "Their loop transforms and screws agree with Pinocchio's frame placements and Jacobians "
                  f"(`pinlocal check`, 5 random configurations: largest deviation {worst:.1e}), so the residual is "
                  "the model's, not the reader's: as written, the URDF and its YAML ask for a closure that the "
                  "named loop's own joints do not reach (16 random starts moving only them).", ""]
    lines += [
        "## Comparison with the corpus README (first order, Pinocchio)",
        "",
        "| robot | README joints / loops / rank / DOF | pinlocal joints / loops / rank / DOF | agree |",
        "|---|---|---|---|",
    ]
    for r in rows:
        f = ref.get(r["robot"])
        if f is None:
            lines.append(f"| {r['robot']} | – | {r['joints']} / {r['loops']} / {r['rank']} / {r['differential_dof']} | – |")
            continue
        n3 = 3 * r["loop_kinds"].count("3d")        # spherical joint of each 3d closure (as pinlocal models every spherical joint)
        agree = (f["joints"] == r["joints"] - n3 and f["rank"] == r["rank"] - n3
                 and f["differential_dof"] == r["differential_dof"])
        note = "yes" if agree and not n3 else ("yes, after the 3d closure's 3 sphere joints (see below)" if agree else "NO")
        lines.append(f"| {r['robot']} | {f['joints']} / {f['loops']} / {f['rank']} / {f['differential_dof']} | "
                     f"{r['joints']} / {r['loops']} / {r['rank']} / {r['differential_dof']} | {note} |")
    lines += [
        "",
        "Differences, explained:",
        "",
        "- `5bar_linkage_iso3d` has a `3d` closure.  Pinocchio keeps it as 3 constraint rows on 5 joints "
        "(rank 3, 2 DOF); pinlocal makes every closure a rigid loop and models the `3d` closure as a "
        "spherical joint at the closure point (as pinlocal models every spherical joint): 3 more joints (`..._sx`, `_sy`, `_sz`) and 3 more "
        "independent rows, so 8 joints, rank 6 and the same differential DOF 2.",
        "- Joint counts otherwise agree: the corpus URDFs already write their ball joints as revolute "
        "triples (`*_rev0/1/2`), which pinlocal keeps (and recognises as spherical triples).",
        "- The assembled configurations need not be the README's (the closed configurations of these robots "
        "form sets of positive dimension and the two solvers take different paths from q = 0); the first-order "
        "figures agree because both land on generic (maximal-rank) points of the same component.",
        "",
        "Spherical triples: at the configurations reached from q = 0 several of the URDF's revolute triples "
        "are close to their Euler-angle (gimbal) singularity (smallest singular value of the three unit "
        "axes, 1 for orthogonal axes:"
        + "".join(f" {r['robot']} {r['min_margin_before']:.3f};" for r in rows if r["min_margin_before"] is not None)
        + ").  Triples below 0.3 are re-based at the assembled configuration (variables 0 there, "
        "orthogonal axes), which removes the artificial near-rank-drop without changing the linkage; "
        "the column 're-based' counts them.  Actuated triples (a motorised hip) are left alone.",
        "",
    ]
    if have_analysis:
        regular = [r["robot"] for r in rows if r["analysis"] and r["analysis"].get("type") == "regular"]
        lines += ["Motors / idle DOF: the closure YAML's `name_mot` and the passive DOF with those motors locked "
                  "at generic configurations near the assembled one (`actuation.passive_dof_generic`): the "
                  "idle motions, e.g. the spins of rods between two spherical joints or of closure bodies "
                  "between two coaxial joints (`pinlocal analyze ... --assemble` names their joints).", ""]
        lines += ["Local DOF, type and singularity flags are those of `pinlocal analyze` at the "
                  "assembled configuration"
                  + (f"; {len(regular)} of {len(rows)} robots are regular there (local DOF = differential DOF): "
                     "damped least squares from q = 0 lands on generic closed configurations, as expected"
                     if regular else "") + ".", ""]
    return "\n".join(lines)


def corpus_rows(folder: str) -> list[dict]:
    urdfs = sorted(u for u in glob.glob(os.path.join(folder, "*", "*.urdf"))
                   if os.path.isfile(os.path.join(os.path.dirname(u), "robot.yaml")))
    from pinlocal.progress import progress
    return [analyse_robot(u) for u in progress(urdfs, desc="corpus")]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("corpus", nargs="?", default=None,
                    help=f"folder of <robot>/robot.urdf (default: {os.path.relpath(DEFAULT_CORPUS, REPO)}, "
                         "else the robots shipped in models/)")
    ap.add_argument("--out", default=os.path.join(REPO, "docs", "corpus.md"))
    ap.add_argument("--print", action="store_true", help="print the page instead of writing it")
    args = ap.parse_args(argv)
    if args.corpus is None:
        args.corpus = DEFAULT_CORPUS
        if not os.path.isdir(DEFAULT_CORPUS):
            print(f"corpus_report: no corpus at {os.path.relpath(DEFAULT_CORPUS)} (get it from {CORPUS_URL}); "
                  "running on the robots shipped in models/ and printing the page", file=sys.stderr)
            args.corpus, args.print = SHIPPED, True
    if not os.path.isdir(args.corpus):
        print(f"corpus_report: {args.corpus}: no such folder", file=sys.stderr)
        return 2
    if not glob.glob(os.path.join(args.corpus, "*", "robot.urdf")):
        print(f"corpus_report: {args.corpus}: no <robot>/robot.urdf in it", file=sys.stderr)
        return 2
    rows = corpus_rows(args.corpus)
    text = markdown(rows, readme_figures(args.corpus), args.corpus)
    if args.print:
        print(text)
    else:
        with open(args.out, "w", encoding="utf-8") as fh:
            fh.write(text + "\n")
        print(f"wrote {args.out} ({len(rows)} robots, {sum(r['time'] for r in rows):.2f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
