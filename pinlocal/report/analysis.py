"""Rendering of analyses: the JSON document (docs/json.md: analyze), the text summary and the notebook table.

Every function takes an :class:`pinlocal.analysis.Analysis` and only reads its fields.  This
module deliberately does not import :mod:`pinlocal.analysis` (not even for type hints):
``Analysis._repr_html_`` calls :func:`analysis_html`, and an import back would be a cycle.
"""
from __future__ import annotations

import html
from typing import Any

import numpy as np

from ..cones import linear_forms_text
from ..validate import one_line

__all__ = ["analysis_json", "analysis_text", "analysis_html", "type_description"]

Analysis = Any    # pinlocal.analysis.Analysis (not imported: see the module docstring)


def analysis_json(a: Analysis) -> dict:
    """The ``analyze --json`` document (docs/json.md)."""
    m = a.mechanism
    return {"model": m.name, "joints": m.n, "joint_names": m.joint_names, "loops": m.gamma,
            "exact": bool(a.exact), "closure_residual": float(a.closure_residual),
            "rank": a.rank, "max_rank": a.max_rank, "differential_dof": a.differential_dof,
            "local_dof": a.local_dof, "approximation_order": a.approximation_order,
            "tangent_cone": {"order": a.cone.order, "dimension": a.cone.dimension},
            "branches": [{"tangent": [float(v) for v in b.tangent], "smooth": bool(b.smooth)} for b in a.branches],
            "type": a.type, "singularity": a.singularity.as_dict(),
            "rank_strata": [{"k": k, "local_dimension": dim} for k, dim in a.rank_strata],
            "configuration": [float(v) for v in a.configuration],
            "components": [dict(c) for c in a.components],
            "conditioning": a.conditioning.json(),
            "certified": bool(a.certified), "notes": list(a.notes),
            "tolerances": a.tolerances.as_dict(),
            "actuation": a.actuation.json() if a.actuation is not None else None}


def _vec(v: np.ndarray) -> str:
    return "(" + ", ".join(f"{x:+.4f}" for x in v) + ")"


def _conditioning_lines(a: Analysis, at: str) -> list[str]:
    c = a.conditioning
    if c is None:
        return []
    sv = ", ".join(f"{v:.3g}" for v in c.singular_values[:max(a.rank + 1, 1)])
    more = " ..." if len(c.singular_values) > a.rank + 1 else ""
    out = [f"conditioning: singular values of the dimensionless J({at}): {sv}{more}"
           + ("" if a.units is None else f"   [unit of length {a.units.length:g}]")]
    if c.rank_margin is not None:
        out.append(f"  rank margin sigma_r / sigma_1 / tol = {c.rank_margin:.3g}"
                   + ("  (CLOSE to the tolerance)" if c.rank_margin < a.tolerances.rank_close else ""))
    if c.nearest_singular is None:
        out.append(f"  no configuration of lower rank found within {a.tolerances.nearest_radius:g} "
                   f"(rad / unit of length) of {at}")
    else:
        out.append(f"  nearest configuration of V with rank < {a.rank}: about {c.nearest_singular:.3g} away "
                   "(joint space, rad / unit of length)")
        if a.type in ("regular", "isolated") and c.nearest_singular < a.tolerances.near_singular:
            out.append(f"  WARNING: {at} is {a.type} but only {c.nearest_singular:.3g} from a configuration of "
                       "lower rank: small errors in the model or the configuration can change the answer")
    return out


def type_description(kind: str, at: str = "q0") -> str:
    """What a germ type means, in one sentence (text and HTML summaries)."""
    return {"isolated": f"{at} is an isolated point of V: the linkage cannot move (rigid)",
            "regular": f"V is a smooth manifold at {at}",
            "bifurcation": f"V is a union of two or more smooth pieces crossing at {at}",
            "cusp": f"V is a curve with a cusp at {at}: motion possible, but not along any smooth path",
            "singular": f"V is not a manifold at {at} (non-smooth germ)"}.get(kind, kind)


def analysis_text(a: Analysis) -> str:
    """Readable summary: configuration, ranks, DOFs, cone, type, branches, conditioning, flags."""
    m = a.mechanism
    at = a.label
    out = [f"{one_line(m.name)}: {m.n} joints, {m.gamma} loop(s), {'exact' if a.exact else 'floating (tol %.1e)' % a.tol}",
           "variables: " + ", ".join(f"x{i + 1}={one_line(nm)}" for i, nm in enumerate(m.joint_names)),
           *([m.mimic_text()] if m.mimics else []),
           f"configuration {at} = (" + ", ".join(f"{v:.6g}" for v in a.configuration) + ")",
           f"closure residual: {a.closure_residual:.3g}",
           f"rank J({at}) = {a.rank}, max rank d_max = {a.max_rank} (screw-algebra bound {a.screw_algebra_bound})",
           f"differential DOF n - r = {a.differential_dof}",
           f"local DOF (real local dimension of V) = {a.local_dof}   [approximation order nu = {a.approximation_order}]"]
    c = a.cone
    if c.dimension == 0:
        cone_s = "{0} (no smooth motion through %s)" % at
    elif c.full:
        cone_s = f"ker J (dimension {c.dimension})"
    else:
        parts = []
        for v, ex in zip(c.lines, c.exact_lines):
            parts.append(linear_forms_text(ex) if ex is not None else "span" + _vec(v))
        cone_s = " ∪ ".join(parts)
        if not parts and a.components and all(p["smooth"] for p in a.components):
            cone_s = (f"the union of the tangent spaces of the {len(a.components)} smooth pieces "
                      f"(linear spaces of dimension {c.dimension} in ker J)")
        elif not parts:
            cone_s = f"a cone of dimension {c.dimension} in ker J"
    out.append(f"kinematic tangent cone C^K V = {cone_s}; K^i stable from i = {c.order}, dimension {c.dimension}")
    out.append("  dim K^i: " + ", ".join(f"K^{i} {'?' if dim is None else dim}" for i, dim in c.sequence))
    out.append(f"type: {a.type} — {type_description(a.type, at)}")
    if a.components:
        out.append("components: " + ", ".join(f"dim {p['dimension']} {'smooth' if p['smooth'] else 'not smooth'}"
                                              for p in a.components))
    if a.branches:
        out.append(f"real half-branches ({len(a.branches)}):")
        for i, b in enumerate(a.branches):
            out.append(f"  {i + 1}: tangent {_vec(b.tangent)}  {'smooth' if b.smooth else 'not smooth (ramification %d)' % b.ramification}")
    s = a.singularity
    out.append("singularities (seed's definitions):")
    out.append(f"  constraint: {s.constraint} — rank {a.rank} {'<' if s.constraint else '='} d_max {a.max_rank}")
    kin = s.kinematic
    kin_s = {True: f"the differential DOF is not constant on V near {at}",
             False: f"the differential DOF is constant on V near {at}",
             None: ("undecided (V and L_{r+1} have the same dimension; containment not decided)"
                    if a.strata is not None else "undecided (rank strata not computed)")}[kin]
    out.append(f"  kinematic: {kin} — {kin_s}")
    out.append(f"  c-space: {s.cspace} — V {'is not' if s.cspace else 'is'} a smooth manifold at {at}")
    if a.rank_strata:
        eq = a.strata.equations if a.strata is not None else {}
        out.append("rank strata (L_k = points of V of rank < k):")
        for k, dim in a.rank_strata:
            counts = ""
            if k in eq.get("schur", {}):
                counts = (f"   [{eq['schur'][k]} Schur-complement minor(s); the seed's eq. Lknu: "
                          f"{eq['seed'][k]:,} {k}-minors]")
            out.append(f"  L_{k}: local dim {dim}{counts}")
    elif not s.constraint:
        out.append(f"rank strata: none (rank J({at}) = d_max)")
    else:
        out.append("rank strata: not computed")
    out.extend(_conditioning_lines(a, at))
    if a.confirmed is not None:
        out.append(f"numerical check on the true V (Newton projection): {'passed' if a.confirmed else 'FAILED'}")
    out.append("certified: " + ("yes" if a.certified else "NO (see notes)"))
    out.extend(f"note: {t}" for t in a.notes)
    if a.actuation is not None:
        out.append(a.actuation.text())
    return "\n".join(out)


def analysis_html(a: Analysis) -> str:
    """An HTML summary (notebooks: ``Analysis._repr_html_``): ranks, DOFs, type, flags, components, branches."""

    m, at, esc = a.mechanism, a.label, html.escape
    cell = 'style="text-align:left;padding:1px 8px;vertical-align:top"'
    flag = {True: "yes", False: "no", None: "undecided"}
    s = a.singularity
    rows = [("model", f"{m.name}: {m.n} joints, {m.gamma} loop(s)"),
            ("arithmetic", "exact" if a.exact else f"floating, rank tolerance {a.tol:.1e}"),
            ("closure residual", f"{a.closure_residual:.3g}"),
            (f"rank J({at}) / d_max", f"{a.rank} / {a.max_rank} (screw-algebra bound {a.screw_algebra_bound})"),
            ("differential DOF n − r", str(a.differential_dof)),
            ("local DOF", f"{a.local_dof} (approximation order ν = {a.approximation_order})"),
            ("tangent cone", f"dimension {a.cone.dimension}; K^i stable from i = {a.cone.order}"),
            ("type", f"{a.type} — {type_description(a.type, at)}"),
            ("components", ", ".join(f"dim {p['dimension']} {'smooth' if p['smooth'] else 'not smooth'}"
                                     for p in a.components) or "—"),
            ("constraint singularity", flag[s.constraint]),
            ("kinematic singularity", flag[s.kinematic]),
            ("c-space singularity", flag[s.cspace]),
            ("certified", "yes" if a.certified else "NO (see notes)")]
    out = ['<table style="border-collapse:collapse">']
    out += [f"<tr><th {cell}>{esc(k)}</th><td {cell}>{esc(v)}</td></tr>" for k, v in rows]
    out.append("</table>")
    if a.branches:
        head = esc(", ".join(f"x{i + 1}" for i in range(m.n)))
        out.append(f'<table style="border-collapse:collapse;margin-top:4px"><tr><th {cell}>half-branch</th>'
                   f"<th {cell}>tangent ray ({head})</th><th {cell}>smooth</th></tr>")
        for i, b in enumerate(a.branches):
            smooth = "yes" if b.smooth else f"no (ramification {b.ramification})"
            out.append(f"<tr><td {cell}>{i + 1}</td><td {cell}>{esc(_vec(b.tangent))}</td><td {cell}>{smooth}</td></tr>")
        out.append("</table>")
    out += [f"<div>note: {esc(t)}</div>" for t in a.notes]
    return '<div class="pinlocal-analysis">' + "".join(out) + "</div>"
