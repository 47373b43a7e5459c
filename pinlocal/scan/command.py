"""``pinlocal scan``: options to :func:`pinlocal.scan`, output files checked before computing."""
from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from ..errors import ModelError
from ..validate import check_joint_values, check_output_path

__all__ = ["scan_command"]


def _check_suffix(path: str, flag: str, suffixes: tuple[str, ...]) -> None:
    if not path.lower().endswith(suffixes):
        raise ModelError(f"{flag} {path}: expected a file name ending in {' or '.join(suffixes)}")


def _names(text: str | None) -> list[str] | None:
    if text is None:
        return None
    return [t.strip() for t in text.split(",") if t.strip()]


def _branches(text: str | None) -> list[int]:
    if not text:
        return []
    try:
        out = [int(t) for t in text.split(",") if t.strip()]
    except ValueError:
        raise ModelError(f"--branch {text}: expected positive integers (comma separated)") from None
    if any(k < 1 for k in out):
        raise ModelError(f"--branch {text}: branch numbers start at 1")
    return out


def scan_command(mech, args: argparse.Namespace, q) -> int:
    """Run ``scan`` from parsed arguments; print JSON or text; write ``--plot`` / ``--html``."""
    from .api import parse_sweep, read_path_csv, scan
    from .report import scan_json, scan_text
    if bool(args.sweep) == bool(args.path):
        raise ModelError(f"{args.model}: scan needs --sweep NAME=A:B:N (once or twice) or --path FILE.csv")
    if args.plot:
        _check_suffix(args.plot, "--plot", (".png", ".svg", ".pdf"))
        check_output_path(args.plot, "--plot")
    if args.html:
        _check_suffix(args.html, "--html", (".html", ".htm"))
        check_output_path(args.html, "--html")
    if args.tol is not None and not 0 < args.tol < 1:
        raise ModelError(f"--tol {args.tol}: must satisfy 0 < tol < 1")
    if args.workers is not None and args.workers < 1:
        raise ModelError(f"--workers {args.workers}: must be at least 1")
    kw = dict(q=q, inputs=_names(args.inputs), outputs=_names(args.outputs) or (), branch=_branches(args.branch),
              tol=args.tol or 1e-9, workers=args.workers, scheduler=args.scheduler,
              show_progress=not args.json)
    if args.sweep:
        sweeps = [parse_sweep(s) for s in args.sweep]
        if len(sweeps) > 2:
            raise ModelError("--sweep: at most two (a path, or a grid); use --path FILE.csv for a multi-joint path")
        if len({s[0] for s in sweeps}) != len(sweeps):
            raise ModelError("--sweep: the same name twice")
        for nm, a, b, _ in sweeps:
            if nm in mech.joint_names:
                check_joint_values(mech, {nm: a, nm + " end": b}, f"{args.model}: --sweep")
        result = scan(mech, sweep={nm: (a, b, N) for nm, a, b, N in sweeps}, **kw)
    else:
        names, table = read_path_csv(args.path)
        check_joint_values(mech, np.asarray(table, dtype=float).ravel(), f"{args.path}: values")
        result = scan(mech, path=table, names=names, **kw)
    if args.json:
        json.dump(scan_json(result), sys.stdout, separators=(",", ":"))
        sys.stdout.write("\n")
    else:
        sys.stdout.write(scan_text(result) + "\n")
    if args.plot:
        from ..viz.scan_plot import save_scan_plot
        save_scan_plot(result, args.plot)
    if args.html:
        from ..viz.scan_page import write_scan_page
        write_scan_page(result, mech, args.html)
    return 0
