"""Rendering of minor differentials: the JSON document (docs/json.md: minors) and the text listing."""
from __future__ import annotations

from typing import Any


from ..minors import MinorsResult
from ..validate import one_line
from .expansion import format_coefficient

__all__ = ["minors_json", "minors_text", "minor_sympy"]


def _terms_json(result: MinorsResult, p: Any, atol: float) -> list:
    js = result.series
    if js.exact:
        return [[[int(e) for e in m], format_coefficient(c, True)] for m, c in p.terms()]
    return [[list(e), format_coefficient(v, False)] for e, v in p.terms(atol)]


def minors_json(result: MinorsResult) -> dict:
    """The ``minors --json`` document (docs/json.md); also ``formed`` (minors actually formed) and ``exact``."""
    diffs = []
    for nu in range(1, result.order + 1):
        atol = result.zero_atol.get(nu, 0.0)
        diffs.append({"degree": nu,
                      "polynomials": [_terms_json(result, m.differentials[nu], atol) for m in result.nonzero(nu)]})
    return {"k": result.k, "minors": result.seed_count, "formed": result.formed, "exact": result.exact,
            "differentials": diffs}


_ROW_NAMES = ("wx", "wy", "wz", "vx", "vy", "vz")


def minor_sympy(result: MinorsResult, p: Any, nu: int) -> Any:
    """A differential as a sympy expression in ``x1..xn`` (and parameters), for display."""
    import sympy as sp
    js = result.series
    if js.exact:
        gens = sp.symbols(f"x1:{js.mechanism.n + 1}") + tuple(sp.Symbol(s) for s in js.parameters)
        out = sp.Integer(0)
        for m, c in p.terms():
            out += sp.Rational(int(c.p), int(c.q)) * sp.Mul(*[g ** int(e) for g, e in zip(gens, m)])
        return out
    xs = sp.symbols(f"x1:{js.mechanism.n + 1}")
    return sum((sp.Float(v, 12) * sp.Mul(*[x ** k for x, k in zip(xs, e)])
                for e, v in p.terms(result.zero_atol.get(nu, 0.0))), sp.Integer(0))


def minors_text(result: MinorsResult) -> str:
    """The non-zero differentials per degree, each labelled by its rows and columns."""
    import sympy as sp
    mech = result.series.mechanism
    names = [one_line(nm) for nm in mech.joint_names]
    lines = [f"{one_line(mech.name)}: {result.k}-minors of J ({6 * mech.gamma} x {mech.n}), "
             f"{'exact' if result.exact else f'floating, tol {result.tol:g}'}",
             f"seed's count C({6 * mech.gamma},{result.k}) C({mech.n},{result.k}) = {result.seed_count}; "
             f"structurally non-zero, formed: {result.formed}"]
    for nu in range(1, result.order + 1):
        nz = result.nonzero(nu)
        lines.append(f"\nd^{nu} m: {len(nz)} non-zero")
        for m in nz:
            rows = ",".join(f"{one_line(mech.loops[r // 6].name)}.{_ROW_NAMES[r % 6]}" for r in m.rows)
            cols = ",".join(names[c] for c in m.cols)
            expr = minor_sympy(result, m.differentials[nu], nu)
            lines.append(f"  rows {rows} | joints {cols}:  {sp.factor(expr) if result.exact else expr}")
    return "\n".join(lines)
