"""Rendering of expansions: polynomials as JSON term lists, text and LaTeX (docs/json.md: expand).

JSON polynomials are lists of ``[exponents, coefficient]`` pairs; exponents
have one integer per joint variable followed by one per symbolic parameter;
coefficients are strings, ``"p/q"`` or an integer in exact mode and a
decimal in floating mode; zero terms are omitted.
"""
from __future__ import annotations

from typing import Any, Sequence


from ..expansion import Expansion, poly_to_sympy
from ..validate import one_line

__all__ = ["poly_terms_json", "poly_to_sympy", "expansion_json", "expansion_text", "expansion_latex",
           "format_coefficient"]


def format_coefficient(c: Any, exact: bool) -> str:
    """``"p/q"`` / integer strings for exact coefficients, ``repr``-exact decimals for floats."""
    if exact:
        p, q = int(c.p), int(c.q)
        return str(p) if q == 1 else f"{p}/{q}"
    return repr(float(c))


def poly_terms_json(expansion: Expansion, c: Any, joints: Sequence[int], tol: float = 0.0) -> list:
    """One polynomial of ``expansion`` as the documented ``[[exponents, coefficient], ...]``."""
    ring = expansion.ring
    if ring.exact:
        terms = ring.terms(c)
    else:
        terms = ring.terms(c, joints, tol)
        npar = len(expansion.mechanism.parameters) if getattr(ring, "parameters", ()) else 0
        terms = [(e + (0,) * npar, v) for e, v in terms]
    return [[list(e), format_coefficient(v, ring.exact)] for e, v in terms]


def _variables(expansion: Expansion) -> list[str]:
    return [f"x{i + 1}" for i in range(expansion.mechanism.n)]


def _params(expansion: Expansion) -> list[str]:
    return list(expansion.mechanism.parameters) if expansion.ring.exact else []


def expansion_json(expansion: Expansion, tol: float = 0.0) -> dict:
    """The ``expand --json`` document (docs/json.md): Taylor terms ``T_k = (1/k!) d^k f_l`` per loop, as 4x4 matrices."""
    mech = expansion.mechanism
    loops = []
    for l, loop in enumerate(mech.loops):
        terms = []
        for k in range(1, expansion.order + 1):
            t = expansion.taylor_term(l, k)
            rows = [[poly_terms_json(expansion, t[a][b], loop.joints, tol) for b in range(4)] for a in range(3)]
            rows.append([[], [], [], []])
            terms.append({"degree": k, "matrix": rows})
        loops.append({"name": loop.name, "joints": mech.loop_position_names(l, signed=False),
                      "terms": terms})
    return {"model": mech.name, "joint_names": mech.joint_names, "variables": _variables(expansion),
            "parameters": _params(expansion), "exact": expansion.exact, "loops": loops}


def _matrix_sympy(expansion: Expansion, l: int, k: int, tol: float) -> Any:
    import sympy as sp
    joints = expansion.mechanism.loops[l].joints
    s = expansion.partial_sum(l, k)
    rows = [[sp.factor(poly_to_sympy(expansion, s[a][b], joints, tol)) if expansion.exact
             else poly_to_sympy(expansion, s[a][b], joints, tol) for b in range(4)] for a in range(3)]
    rows.append([0, 0, 0, 0])
    return sp.Matrix(rows)


def expansion_text(expansion: Expansion, tol: float = 0.0) -> str:
    """Partial sums ``T_1``, ``T_1 + T_2``, ... per loop, like the seed's display (df4bar)."""
    import sympy as sp
    mech = expansion.mechanism
    out = [f"{one_line(mech.name)}: {mech.n} joints, {mech.gamma} loop(s), "
           f"{'exact' if expansion.exact else 'floating'} coefficients"]
    out.append("variables: " + ", ".join(f"x{i + 1}={one_line(name)}" for i, name in enumerate(mech.joint_names)))
    if mech.mimics:
        out.append(mech.mimic_text())
    for l, loop in enumerate(mech.loops):
        names = " ".join(one_line(name) for name in mech.loop_position_names(l))
        out.append(f"\nloop {one_line(loop.name)} ({names})")
        for k in range(1, expansion.order + 1):
            lhs = " + ".join(["d f"] + [f"1/{sp.factorial(i)} d^{i} f" for i in range(2, k + 1)])
            out.append(f"  {lhs} =")
            M = _matrix_sympy(expansion, l, k, tol)
            for a in range(4):
                out.append("    [ " + " ,  ".join(str(M[a, b]) for b in range(4)) + " ]")
    return "\n".join(out)


def expansion_latex(expansion: Expansion, tol: float = 0.0) -> str:
    """LaTeX ``align*`` environment of the partial sums (for papers)."""
    import sympy as sp
    mech = expansion.mechanism
    xs = sp.symbols(f"x1:{mech.n + 1}")
    names = {x: sp.Symbol(f"x_{{{i + 1}}}") for i, x in enumerate(xs)}
    lines = ["\\begin{align*}"]
    for l, loop in enumerate(mech.loops):
        for k in range(1, expansion.order + 1):
            M = _matrix_sympy(expansion, l, k, tol).subs(names)
            lhs = " + ".join([f"\\mathrm{{d}}f_{{{loop.name}}}"] +
                             [f"\\tfrac{{1}}{{{sp.factorial(i)}}}\\mathrm{{d}}^{{{i}}}f_{{{loop.name}}}"
                              for i in range(2, k + 1)])
            lines.append(f"&{lhs} = {sp.latex(M)} \\\\")
    lines.append("\\end{align*}")
    return "\n".join(lines)
