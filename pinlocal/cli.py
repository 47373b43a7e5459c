"""Command line: ``pinlocal expand | analyze | minors | check | show | plot | scan``.

Every command takes any model input described in the README ("Model formats").  Invalid input exits
with status 2 and one line on stderr naming the file and the field; no
traceback is ever printed (set ``PINLOCAL_DEBUG=1`` to see one).
"""
from __future__ import annotations

import argparse
import json
import os
import sys
from typing import Any, Callable, Sequence

from .budget import time_limit
from .errors import ModelError, PinlocalError
from .validate import MAX_ORDER, check_joint_values, joint_values, minor_scale, minor_size, one_line, validate_arguments

__all__ = ["main", "build_parser", "load_model"]


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors and exit status 2."""

    def error(self, message: str) -> None:  # type: ignore[override]
        raise _UsageError(f"{self.prog}: {message}")


class _UsageError(Exception):
    pass


def _parse_set(items: Sequence[str] | None) -> dict[str, str]:
    out = {}
    for item in items or []:
        if "=" not in item:
            raise ModelError(f"--set {item}: expected NAME=VALUE")
        k, v = item.split("=", 1)
        out[k.strip()] = v.strip()
    return out


def _parse_q(text: str | None, where: str = "--at") -> list[float] | None:
    if text is None:
        return None
    return joint_values(text, where)


def load_model(args: argparse.Namespace):
    """Load the model named on the command line, applying ``--closures``, ``--set``, ``--assemble``, ``--at``.

    Returns ``(mechanism, q)`` where ``q`` is the configuration to work at
    (``None``: the mechanism's own ``q0``).
    """
    from . import io
    from .expr import parse_number
    options: dict[str, Any] = {}
    if getattr(args, "closures", None):
        options["closures"] = args.closures
    if getattr(args, "fix_base", False):
        options["fix_base"] = True
    mech = io.load(args.model, **options)
    values = _parse_set(getattr(args, "set", None))
    if values:
        parsed = {}
        for k, v in values.items():
            if any(c.isalpha() or c == "_" for c in v.replace("e", "").replace("E", "")):
                raise ModelError(f"{args.model}: --set {k}={v}: the value must be a number")
            parsed[k] = parse_number(v, {}, f"{args.model}: --set {k}")
        mech = mech.substituted(parsed)
    q = _parse_q(getattr(args, "at", None))
    if q is not None and len(q) != mech.n:
        raise ModelError(f"--at: {len(q)} values given, the model has {mech.n} joints ({', '.join(mech.joint_names)})")
    if q is not None:
        check_joint_values(mech, q, f"{args.model}: --at")
    if getattr(args, "hold", None) and not getattr(args, "assemble", False):
        raise ModelError(f"{args.model}: --hold applies to --assemble")
    if getattr(args, "assemble", False):
        from .assembly import assemble
        limit = getattr(args, "time_limit", 30.0)
        if limit is not None and not limit > 0:
            raise ModelError(f"{args.model}: --time-limit {limit}: must be a positive number of seconds")
        mech, report = assemble(mech, q, hold=getattr(args, "hold", None) or (), time_limit=limit, report=True)
        args.assembly_report = report
        q = None
    elif q is not None and getattr(mech, "robot", None) is not None and getattr(args, "command", "") != "check":
        # robots: --at Q becomes the configuration of interest, spherical triples
        # near their gimbal singularity re-based there (no artificial singularity)
        from .assembly import at_configuration
        mech = at_configuration(mech, q)
        q = None
    return mech, q


def _emit(args: argparse.Namespace, doc: dict, text: Callable[[], str]) -> None:
    if getattr(args, "json", False):
        json.dump(doc, sys.stdout, indent=None, separators=(",", ":"))
        sys.stdout.write("\n")
    else:
        rep = getattr(args, "assembly_report", None)
        if rep is not None:
            held = f", holding {', '.join(rep.held)}" if rep.held else ""
            sys.stdout.write(f"assembled: closed configuration found in {rep.seconds:.2f} s ({rep.starts} start(s){held}, "
                             f"residual {rep.residual:.2g}): q = ("
                             + ", ".join(f"{v:.6g}" for v in rep.configuration) + ")\n")
        sys.stdout.write(text() + "\n")


def _positive_order(args: argparse.Namespace, value: int, flag: str = "--order") -> int:
    if value < 1:
        raise ModelError(f"{args.model}: {flag} {value}: must be an integer >= 1")
    return value


# ---------------------------------------------------------------- commands

def cmd_expand(args: argparse.Namespace) -> int:
    from .expansion import expand
    from .report import expansion_json, expansion_latex, expansion_text
    order = _positive_order(args, args.order)
    mech, q = load_model(args)
    e = expand(mech, order, q=q)
    if args.latex:
        sys.stdout.write(expansion_latex(e, args.tol or 0.0) + "\n")
        return 0
    _emit(args, expansion_json(e, args.tol or 0.0) if args.json else {}, lambda: expansion_text(e, args.tol or 0.0))
    return 0


def _names(text: str | None) -> list[str] | None:
    """``--inputs a,b`` / ``--outputs F,G`` as a list (``None`` when not given)."""
    if text is None:
        return None
    return [t.strip() for t in text.split(",") if t.strip()]


def cmd_analyze(args: argparse.Namespace) -> int:
    from dataclasses import replace
    from .actuation import analyze
    from .report import analysis_json, analysis_text
    if args.order is not None:
        _positive_order(args, args.order)
    mech, q = load_model(args)
    result = analyze(mech, q=q, order=args.order, tol=args.tol, inputs=_names(args.inputs),
                     outputs=_names(args.outputs))
    if getattr(args, "at", None) is not None and not getattr(args, "assemble", False):
        result = replace(result, label="q")      # the configuration given, not the model's q0
    _emit(args, analysis_json(result) if args.json else {}, lambda: analysis_text(result))
    return 0


def cmd_minors(args: argparse.Namespace) -> int:
    from .minors import minor_differentials
    from .report import minors_json, minors_text
    order = _positive_order(args, args.order)
    _positive_order(args, args.k, "--k")
    mech, q = load_model(args)
    minor_size(args.k, 6 * mech.gamma, mech.n, f"{args.model}: --k")
    size = max((abs(float(v)) for v in mech.screw_array().ravel()), default=0.0)
    minor_scale(args.k, size, mech.exact, f"{args.model}: --k")
    result = minor_differentials(mech, args.k, order, q=q, tol=args.tol)
    _emit(args, minors_json(result) if args.json else {}, lambda: minors_text(result))
    return 0


def cmd_check(args: argparse.Namespace) -> int:
    """``pinlocal check MODEL``: print the largest deviations; exit 1 above tolerance, else 0."""
    from .io.pinocchio import check
    mech, q = load_model(args)
    samples = int(getattr(args, "samples", 20) or 0)
    if samples < 0:
        raise ModelError(f"{mech.source or mech.name}: --samples {samples}: must be >= 0")
    res = check(mech, samples=samples, seed=int(getattr(args, "seed", 0) or 0), q=q, tol=getattr(args, "tol", None))
    if str(mech.source).lower().endswith(".urdf"):
        from .io.urdf_tree import urdf_tree_differences     # the second, independent URDF parse (yourdfpy)
        res.tree = urdf_tree_differences(mech)
    if getattr(args, "json", False):
        json.dump(res.to_json(), sys.stdout, separators=(",", ":"))
        sys.stdout.write("\n")
    else:
        sys.stdout.write(res.text() + "\n")
    return 0 if res.ok else 1


def _show_actuation(mech, q, motions, args, steps: int, step: float):
    """With inputs known (``--inputs``, name_mot, TOML actuated): the finite type-II motion added to
    the curves, and the actuation layer (:func:`pinlocal.viz.actuation_scene.draw_actuation`) to draw."""
    from dataclasses import replace
    from .actuation import actuation_analysis, self_motions
    from .analysis import analyze
    from .viz.actuation_scene import draw_actuation
    inputs, outputs = _names(getattr(args, "inputs", None)), _names(getattr(args, "outputs", None))
    if inputs is None and not mech.actuated:
        return motions, None
    a = analyze(mech, q=q, order=getattr(args, "order", None), tol=getattr(args, "tol", None), with_strata=False)
    act = actuation_analysis(a, inputs, outputs)
    if act is None:
        return motions, None
    extra = self_motions(act, steps=steps, step_size=step)
    if extra:        # the self-motion first: it is the curve shown when the page opens
        motions = replace(motions, motions=extra + list(motions.motions))
    return motions, (lambda vis, info: draw_actuation(vis, mech, q, act, info.view))


def cmd_show(args: argparse.Namespace) -> int:
    """``pinlocal show MODEL [--html OUT.html] [--png OUT.png] [--order N] [--steps K] [--step H] [--at Q]``."""
    from .motions import candidate_motions
    from .viz.meshcat_scene import scene_html, serve_scene
    from .viz.picture import scene_picture
    mech, q = load_model(args)
    steps = getattr(args, "steps", None) or 30
    step = getattr(args, "step", None) or 0.025
    if steps < 1 or not step > 0:
        raise ModelError(f"{args.model}: --steps must be >= 1 and --step > 0")
    out = None
    if getattr(args, "html", None):
        try:   # refuse an unwritable page before the tracing, not after it
            out = open(args.html, "w", encoding="utf-8")
        except OSError as exc:
            raise ModelError(f"--html {args.html}: {exc.strerror}") from None
    png = getattr(args, "png", None)
    if png:
        if os.path.splitext(png)[1].lower() not in (".png", ".svg"):
            raise ModelError(f"--png {png}: expected a .png or .svg file name")
        try:
            open(png, "ab").close()
        except OSError as exc:
            raise ModelError(f"--png {png}: {exc.strerror}") from None
    motions = candidate_motions(mech, q, order=getattr(args, "order", None), tol=getattr(args, "tol", None),
                                steps=steps, step_size=step)
    motions, decorate = _show_actuation(mech, q, motions, args, steps, step)
    for mo in motions.motions:
        worst = max(float(r) for r in mo.residuals)
        print(f"{mo.label}: {len(mo.q) - 1} steps, closure residual <= {worst:.1e}"
              f"{'' if mo.complete else ' (stopped early)'}", file=sys.stderr)
    if png:
        scene_picture(mech, png, q, motions)
        print(png)
    if out is not None:
        with out:
            out.write(scene_html(mech, q, motions, decorate=decorate))
        print(args.html)
    if png or out is not None:
        return 0
    serve_scene(mech, q, motions, decorate)
    return 0


def cmd_plot(args: argparse.Namespace) -> int:
    """``pinlocal plot MODEL --vars x1,x5 [--order N] [--window R] --out FIG.png|svg``."""
    from .motions import candidate_motions
    from .viz.plots import draw_section, parse_vars, section_curves
    mech, q = load_model(args)
    variables = parse_vars(args.vars, mech)
    window = getattr(args, "window", None) or 0.6
    if not window > 0:
        raise ModelError(f"--window {window}: must be positive")
    if os.path.splitext(args.out)[1].lower() not in (".png", ".svg"):
        raise ModelError(f"--out {args.out}: expected a .png or .svg file name")
    m = mech.substituted() if mech.parameters else mech
    tol = getattr(args, "tol", None)
    # the half-branches of V from the analysis at the order it needs (steps=0: first points only)
    motions = candidate_motions(m, q, order=None, tol=tol, steps=0, step_size=window / 60)
    sec = section_curves(m, variables, q, motions=motions, order=getattr(args, "order", None), window=window,
                         tol=tol)
    for c in sec.curves:
        print(f"{c.kind} {c.label}: {len(c.x) - 1} points, residual <= {max(float(r) for r in c.residuals):.1e}",
              file=sys.stderr)
    if sec.note:
        print(f"note: {sec.note}", file=sys.stderr)
    draw_section(sec, mech, args.out)
    print(args.out)
    return 0


def cmd_scan(args: argparse.Namespace) -> int:
    from .scan.command import scan_command
    mech, q = load_model(args)
    return scan_command(mech, args, q)


# ------------------------------------------------------------------ parser

def _common(p: argparse.ArgumentParser, json_flag: bool = True) -> None:
    p.add_argument("model", help="model file: .toml screw model, .urdf (+ closure YAML), .xml MJCF")
    p.add_argument("--closures", metavar="FILE", help="loop-closure YAML for a URDF (default: robot.yaml beside it)")
    p.add_argument("--set", action="append", metavar="NAME=VALUE", help="parameter value (repeatable)")
    p.add_argument("--tol", type=float, default=None,
                   help="relative tolerance of rank/zero decisions in floating mode (0 < T < 1)")
    p.add_argument("--max-seconds", type=float, default=None, metavar="S",
                   help="stop with a clear message after S seconds of computing (default: no limit)")
    p.add_argument("--fix-base", action="store_true",
                   help="URDF/MJCF: fix a floating (free-flyer) root joint at its placement")
    p.add_argument("--hold", metavar="inputs|A,B",
                   help="with --assemble: keep these joints (or the model's inputs) at their start values")
    p.add_argument("--time-limit", type=float, default=30.0, metavar="S",
                   help="with --assemble: give up after S seconds (default 30)")
    if json_flag:
        p.add_argument("--json", action="store_true", help="print one JSON document")


def _actuation_flags(p: argparse.ArgumentParser) -> None:
    p.add_argument("--inputs", metavar="a,b", help="actuated joints (override the model's name_mot / actuated)")
    p.add_argument("--outputs", metavar="F,G",
                   help="output bodies: URDF links or frames, MJCF bodies, TOML body names")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="pinlocal", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version="pinlocal 0.1.0")
    sub = parser.add_subparsers(dest="command", parser_class=_Parser)

    p = sub.add_parser("expand", help="Taylor expansion of the loop constraints")
    _common(p)
    p.add_argument("--order", type=int, required=True, help=f"highest degree K (1..{MAX_ORDER})")
    p.add_argument("--latex", action="store_true", help="print LaTeX")
    p.add_argument("--at", metavar="Q", help="expand at joint values Q (comma separated)")
    p.add_argument("--assemble", action="store_true", help="assemble a closed configuration first")
    p.set_defaults(func=cmd_expand)

    p = sub.add_parser("analyze", help="local DOF, branches, singularity type")
    _common(p)
    _actuation_flags(p)
    p.add_argument("--order", type=int, default=None,
                   help=f"approximation order (1..{MAX_ORDER}; default: automatic)")
    p.add_argument("--at", metavar="Q", help="analyse at joint values Q (comma separated)")
    p.add_argument("--assemble", action="store_true", help="assemble a closed configuration first")
    p.set_defaults(func=cmd_analyze)

    p = sub.add_parser("minors", help="differentials of the Jacobian minors")
    _common(p)
    p.add_argument("--k", type=int, required=True, help="minor size (1 <= K <= min(6 loops, joints))")
    p.add_argument("--order", type=int, required=True, help=f"highest differential N (1..{MAX_ORDER})")
    p.add_argument("--at", metavar="Q", help="at joint values Q (comma separated)")
    p.add_argument("--assemble", action="store_true", help="assemble a closed configuration first")
    p.set_defaults(func=cmd_minors)

    p = sub.add_parser("check", help="cross-check screws and loop residuals against Pinocchio")
    _common(p)
    p.add_argument("--samples", type=int, default=20, help="random configurations to test")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--at", metavar="Q", help="also check at joint values Q")
    p.add_argument("--assemble", action="store_true", help="assemble a closed configuration first")
    p.set_defaults(func=cmd_check)

    p = sub.add_parser("show", help="meshcat scene of the configuration and its candidate motions")
    _common(p, json_flag=False)
    _actuation_flags(p)
    p.add_argument("--html", metavar="OUT.html", help="write a self-contained static page instead of serving")
    p.add_argument("--png", metavar="OUT.png",
                   help="write a static picture (PNG or SVG, no browser needed): one panel per curve of motion")
    p.add_argument("--steps", type=int, default=None, metavar="K",
                   help="points traced along each candidate motion (default 30)")
    p.add_argument("--step", type=float, default=None, metavar="H",
                   help="distance between traced points in joint space (default 0.025)")
    p.add_argument("--order", type=int, default=None, help=f"approximation order (1..{MAX_ORDER})")
    p.add_argument("--at", metavar="Q", help="at joint values Q (comma separated)")
    p.add_argument("--assemble", action="store_true", help="assemble a closed configuration first")
    p.set_defaults(func=cmd_show)

    p = sub.add_parser("plot", help="2D sections/projections of V^nu and V near q0")
    _common(p, json_flag=False)
    p.add_argument("--vars", required=True, metavar="x1,x5", help="two joint variables")
    p.add_argument("--order", type=int, default=None, help=f"approximation order (1..{MAX_ORDER})")
    p.add_argument("--out", required=True, metavar="FIG.png|svg", help="figure file (its folder must exist)")
    p.add_argument("--window", type=float, default=None, metavar="R",
                   help="half-width of the plotted window in both variables (default 0.6)")
    p.add_argument("--at", metavar="Q", help="at joint values Q (comma separated)")
    p.add_argument("--assemble", action="store_true", help="assemble a closed configuration first")
    p.set_defaults(func=cmd_plot)
    p = sub.add_parser("scan", help="find the singular configurations along a path, a grid or design parameters")
    _common(p)
    p.add_argument("--sweep", action="append", metavar="NAME=A:B:N",
                   help="N values of joint (or parameter) NAME from A to B; twice: a grid")
    p.add_argument("--path", metavar="FILE.csv", help="header row of joint names, one row of values per sample")
    p.add_argument("--inputs", metavar="A,B", help="input joints (default: the model's actuated joints, else the driven ones)")
    p.add_argument("--outputs", metavar="F,G", help="output bodies (type I singularities)")
    p.add_argument("--branch", metavar="K[,K2...]",
                   help="half-branch to continue on at each undecided bifurcation (1 = straight on)")
    p.add_argument("--workers", type=int, default=None, metavar="N", help="grid / design sweeps on a local Dask cluster")
    p.add_argument("--scheduler", metavar="ADDRESS", help="grid / design sweeps on an existing Dask scheduler")
    p.add_argument("--plot", metavar="FIG.png|svg", help="sigma_min along the path (events marked), or the grid map")
    p.add_argument("--html", metavar="OUT.html", help="meshcat page animating the path, singular configurations marked")
    p.add_argument("--at", metavar="Q", help="start at joint values Q (comma separated)")
    p.add_argument("--assemble", action="store_true", help="assemble a closed start configuration first")
    p.set_defaults(func=cmd_scan)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
        if not getattr(args, "func", None):
            parser.print_help(sys.stderr)
            return 2
        validate_arguments(args)      # bad flags and unwritable outputs fail before any computing
        label = f"{args.command} {one_line(str(getattr(args, 'model', '')))}".strip()
        with time_limit(getattr(args, "max_seconds", None), label):
            return int(args.func(args) or 0)
    except _UsageError as exc:
        print(one_line(str(exc)), file=sys.stderr)
        return 2
    except PinlocalError as exc:
        print(f"pinlocal: {one_line(str(exc))}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("pinlocal: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 0
    except Exception as exc:  # noqa: BLE001 - one line, never a traceback
        if os.environ.get("PINLOCAL_DEBUG"):
            raise
        print(f"pinlocal: internal error ({type(exc).__name__}: {one_line(str(exc))}); "
              "rerun with PINLOCAL_DEBUG=1 for details", file=sys.stderr)
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
