"""``scan --plot``: sigma_min along a path with the events marked, or the grid's map with its singular curves."""
from __future__ import annotations

import numpy as np

from .plots import save_figure

__all__ = ["save_scan_plot"]

_KIND_STYLE = {"type_I": ("#1f77b4", "o"), "type_II": ("#d62728", "s"), "turning": ("#9467bd", "v"),
               "constraint": ("#2ca02c", "D"), "cspace": ("#ff7f0e", "*"), "limit": ("#7f7f7f", "x")}


def _style(kinds) -> tuple[str, str]:
    for k in ("cspace", "turning", "type_II", "type_I", "constraint", "limit"):
        if k in kinds:
            return _KIND_STYLE[k]
    return ("#000000", "+")


def _path_axes(ax, result) -> None:
    t = result.trace.t
    floor = 1e-16
    ax.semilogy(t, np.maximum(result.trace.sigma_min, floor), "-", color="#333333", label="sigma_r / sigma_1 of J")
    ax.semilogy(t, np.maximum(result.trace.sigma_min_passive, floor), "--", color="#888888",
                label="passive part (inputs locked)")
    seen = set()
    for e in result.events:
        c, _ = _style(e.kinds)
        lab = ", ".join(e.kinds) or "rank drop"
        ax.axvline(e.t, color=c, lw=1.2, label=None if lab in seen else lab)
        seen.add(lab)
    if result.stopped is not None:
        ax.axvline(result.stopped["t"], color="k", ls=":", lw=1.0, label="stopped")
    ax.set_xlabel("path parameter t (sample index)")
    ax.set_ylabel("relative smallest singular value")
    ax.legend(fontsize=8, loc="best")


def _grid_axes(fig, ax, result) -> None:
    g = result.grid
    # the smaller of J's and the passive part's: near a type II curve the passive part degenerates
    S = np.log10(np.maximum(np.fmin(g.sigma_min, g.sigma_min_passive), 1e-16))
    mesh = ax.pcolormesh(g.a, g.b, S.T, shading="nearest", cmap="viridis")
    fig.colorbar(mesh, ax=ax, label="log10 smallest relative singular value (J, passive part)")
    seen = set()
    for e in g.curves:
        c, mk = _style(e.kinds)
        lab = ", ".join(e.kinds) or "rank drop"
        ax.plot(e.drive[0], e.drive[1], mk, color=c, ms=5, mec="white", mew=0.5, label=None if lab in seen else lab)
        seen.add(lab)
    ax.set_xlabel(g.names[0])
    ax.set_ylabel(g.names[1])
    if seen:
        ax.legend(fontsize=8, loc="best")


def _design_axes(ax, result) -> None:
    d = result.designs
    types = sorted(set(d.types))
    ax.plot(d.values, [types.index(t) for t in d.types], "o-", color="#333333")
    ax.set_yticks(range(len(types)))
    ax.set_yticklabels(types)
    for c in d.changes:
        ax.axvline(c["value"], color="#d62728", lw=1.0)
    ax.set_xlabel(d.parameter)
    ax.set_ylabel("type of the configuration")


def save_scan_plot(result, out: str) -> str:
    """Draw the scan result to ``out`` (.png, .svg or .pdf) with matplotlib (Agg); returns ``out``."""
    import matplotlib
    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(7.5, 4.5))
    if result.grid is not None:
        _grid_axes(fig, ax, result)
    elif result.designs is not None:
        _design_axes(ax, result)
    else:
        _path_axes(ax, result)
    ax.set_title(f"{result.model}: scan of {', '.join(result.drive.names)}", fontsize=10)
    return save_figure(fig, out, "--plot ")
