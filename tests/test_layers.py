"""One-way layers: no import cycle inside pinlocal, counting the imports inside functions too.

A function-level import is how a cycle hides (it defers the import until the call); this test
resolves every ``import`` / ``from ... import`` of every module of the package (module level and
inside functions) to the package's own modules and fails on any strongly connected component.
"""
from __future__ import annotations

import ast
import os

import pinlocal

ROOT = os.path.dirname(os.path.abspath(pinlocal.__file__))


def _modules() -> dict[str, str]:
    mods = {}
    for dp, _, fn in os.walk(ROOT):
        for f in fn:
            if f.endswith(".py"):
                p = os.path.join(dp, f)
                rel = os.path.relpath(p, os.path.dirname(ROOT))[:-3].replace(os.sep, ".")
                mods[rel[: -len(".__init__")] if rel.endswith(".__init__") else rel] = p
    return mods


def _targets(mods: dict[str, str], cur: str, node: ast.AST) -> list[str]:
    """The package modules an import statement of module ``cur`` loads (the root package excluded)."""
    out = []
    if isinstance(node, ast.Import):
        names = [a.name for a in node.names]
    else:
        if node.level:
            pkg = cur if mods[cur].endswith("__init__.py") else cur.rsplit(".", 1)[0]
            parts = pkg.split(".")
            base = ".".join(parts[: len(parts) - node.level + 1])
            target = base + "." + node.module if node.module else base
        else:
            target = node.module or ""
        names = [target] + [target + "." + a.name for a in node.names]
    for t in names:
        while t and t not in mods:        # a name imported from a module: the module itself
            t = t.rsplit(".", 1)[0] if "." in t else ""
        if t and t != "pinlocal" and t != cur and not cur.startswith(t + "."):
            out.append(t)
    return out


def _graph() -> dict[str, set[str]]:
    mods = _modules()
    graph: dict[str, set[str]] = {m: set() for m in mods}
    for m, p in mods.items():
        with open(p, encoding="utf-8") as fh:
            tree = ast.parse(fh.read())
        for node in ast.walk(tree):          # every import, module level or inside a function
            if isinstance(node, (ast.Import, ast.ImportFrom)):
                graph[m].update(_targets(mods, m, node))
    return graph


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []
    counter = [0]

    def strong(v: str) -> None:
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph[v]:
            if w not in index:
                strong(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in list(graph):
        if v not in index:
            strong(v)
    return out


def test_the_cycle_detector_finds_a_planted_cycle():
    g = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    assert _cycles(g) == [["a", "b", "c"]]


def test_no_import_cycle_inside_pinlocal():
    graph = _graph()
    assert "pinlocal.analysis" in graph and "pinlocal.local.reduction" in graph
    assert _cycles(graph) == []


def test_lower_layers_do_not_import_higher_ones():
    graph = _graph()
    closure: dict[str, set[str]] = {}

    def reach(m: str) -> set[str]:
        if m not in closure:
            closure[m] = set()
            todo = list(graph[m])
            while todo:
                t = todo.pop()
                if t not in closure[m]:
                    closure[m].add(t)
                    todo.extend(graph[t])
        return closure[m]
    for low in ("pinlocal.linalg", "pinlocal.tolerances", "pinlocal.screws", "pinlocal.mechanism",
                "pinlocal.expansion", "pinlocal.local", "pinlocal.continuation", "pinlocal.analysis"):
        above = {m for m in reach(low) if m.startswith(("pinlocal.viz", "pinlocal.cli", "pinlocal.motions"))}
        assert not above, (low, above)


def test_engine_modules_do_not_import_the_report_layer():
    """Engine modules compute results; ``pinlocal.report`` renders them and sits above them.

    The one allowed call upwards is the notebook hook ``Analysis._repr_html_`` (the protocol wants
    the method on the object); it is excluded here, and ``report.analysis`` must not import
    ``analysis`` back (the cycle test above would fail).
    """
    mods = _modules()
    graph: dict[str, set[str]] = {m: set() for m in mods}
    for m, p in mods.items():
        with open(p, encoding="utf-8") as fh:
            tree = ast.parse(fh.read())
        hook = {id(n) for f in ast.walk(tree) if isinstance(f, ast.FunctionDef) and f.name == "_repr_html_"
                for n in ast.walk(f)}
        for node in ast.walk(tree):
            if isinstance(node, (ast.Import, ast.ImportFrom)) and id(node) not in hook:
                graph[m].update(_targets(mods, m, node))
    engine = [m for m in mods if m.startswith(("pinlocal.local", "pinlocal.rings")) or m in (
        "pinlocal.expansion", "pinlocal.analysis", "pinlocal.minors", "pinlocal.strata", "pinlocal.cones",
        "pinlocal.continuation", "pinlocal.conditioning", "pinlocal.actuation", "pinlocal.mechanism")]
    for low in engine:
        seen, todo = set(), list(graph[low])
        while todo:
            t = todo.pop()
            if t not in seen:
                seen.add(t)
                todo.extend(graph[t])
        assert not {t for t in seen if t.startswith("pinlocal.report")}, low
    assert "pinlocal.analysis" not in graph["pinlocal.report.analysis"]
