"""docs/json.md, the user-facing reference of the JSON documents, against the real output.

Both directions: every key the program prints is documented with the right type, and every
documented key is printed by at least one of the sample runs below (so the page lists no key that
does not exist).  A documented key may be absent from one document only under an empty array or a
null value (``branches`` of a rigid linkage, ``actuation`` without inputs).
"""
from __future__ import annotations

import json
import os
import re

import pytest

from pinlocal.cli import main

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
MODELS = os.path.join(ROOT, "models")
DOC = os.path.join(ROOT, "docs", "json.md")

# the sample runs: between them every documented key must occur
SAMPLES = {
    "expand": [["expand", "four_bar.toml", "--order", "2"], ["expand", "bennett.toml", "--order", "2"]],
    "analyze": [["analyze", "four_bar.toml"], ["analyze", "double_watt.toml"], ["analyze", "flat_triangle.toml"],
                ["analyze", "rssr.urdf", "--outputs", "rocker"], ["analyze", "bennett_mjcf.xml"]],
    "minors": [["minors", "four_bar.toml", "--k", "3", "--order", "2"]],
    "scan": [["scan", "slider_crank.toml", "--sweep", "P=0:1:11"]],
    "check": [["check", "rssr.urdf"], ["check", "four_bar.toml"]],
}

_TYPES = {"string": str, "integer": int, "number": (int, float), "boolean": bool, "array": list,
          "object": dict, "null": type(None)}


def _tables() -> dict[str, dict[str, set]]:
    """``{command: {key path: allowed JSON types}}`` from the sections ``## `pinlocal CMD ...` ``."""
    text = open(DOC, encoding="utf-8").read()
    out: dict[str, dict[str, set]] = {}
    for section in re.split(r"^## ", text, flags=re.M)[1:]:
        m = re.match(r"`pinlocal (\w+)", section)
        if not m:
            continue
        rows = re.findall(r"^\| `([^`]+)` \| ([a-z ]+?) \|", section, flags=re.M)
        assert rows, f"no key table in the section of {m.group(1)}"
        table = {}
        for key, types in rows:
            names = [t.strip() for t in types.split(" or ")]
            assert all(t in _TYPES for t in names), (key, types)
            table[key] = set(names)
        out[m.group(1)] = table
    return out


def _type_ok(value, names: set) -> bool:
    if isinstance(value, bool):
        return "boolean" in names
    return any(isinstance(value, _TYPES[n]) and not (n == "null") or (n == "null" and value is None)
               for n in names)


def _flatten(doc, prefix=""):
    """Yield ``(path, value)`` for every key, descending into objects and into arrays of objects."""
    for k, v in doc.items():
        path = f"{prefix}{k}"
        yield path, v
        if isinstance(v, dict):
            yield from _flatten(v, path + ".")
        elif isinstance(v, list):
            for item in v:
                if isinstance(item, dict):
                    yield from _flatten(item, path + "[].")


def _documented(path: str, table: dict) -> str | None:
    if path in table:
        return path
    parent = path.rsplit(".", 1)[0] if "." in path else None
    if parent is not None and parent + ".*" in table:
        return parent + ".*"
    return None


def _check_document(doc: dict, table: dict, tables: dict, where: str) -> set:
    """Assert every key of ``doc`` is documented with its type; return the documented keys seen."""
    seen = set()
    nested = {k for k in table if k.endswith(".analysis")}
    for path, value in _flatten(doc):
        if any(path.startswith(n + ".") for n in nested):
            continue
        key = _documented(path, table)
        assert key is not None, f"{where}: key '{path}' is printed but not documented in docs/json.md"
        assert _type_ok(value, table[key]), f"{where}: '{path}' = {value!r} is not {' or '.join(table[key])}"
        seen.add(key)
        if path in nested and isinstance(value, dict):
            _check_document(value, tables["analyze"], tables, f"{where} {path}")
    return seen


def _run(argv, capsys):
    argv = [os.path.join(MODELS, argv[1]) if i == 1 else a for i, a in enumerate(argv)] + ["--json"]
    code = main(argv)
    out, err = capsys.readouterr()
    assert code == 0, (argv, err)
    return json.loads(out)


def test_docs_json_has_a_table_per_document():
    tables = _tables()
    assert set(SAMPLES) <= set(tables)
    assert "SPEC" not in open(DOC, encoding="utf-8").read()


@pytest.mark.parametrize("command", sorted(SAMPLES))
def test_documented_keys_match_the_real_output(command, capsys):
    tables = _tables()
    table = tables[command]
    seen: set = set()
    for argv in SAMPLES[command]:
        doc = _run(argv, capsys)
        seen |= _check_document(doc, table, tables, " ".join(argv))
    missing = sorted(set(table) - seen)
    assert not missing, f"docs/json.md documents keys that no sample run of {command} prints: {missing}"


def test_scan_events_carry_complete_analyze_documents(capsys):
    """The nested analysis of a scan event has every always-present analyze key."""
    tables = _tables()
    doc = _run(SAMPLES["scan"][0], capsys)
    assert doc["events"], "the sample scan has an event"
    top = {k for k in tables["analyze"] if "." not in k}
    for e in doc["events"]:
        assert top <= set(e["analysis"]), sorted(top - set(e["analysis"]))


def test_tolerance_rows_are_the_tolerances_docstring():
    """Each tolerance is described once, in :class:`pinlocal.tolerances.Tolerances`; docs/json.md shows that text."""
    from pinlocal.tolerances import attribute_docs
    with open(DOC, encoding="utf-8") as fh:
        rows = [l for l in fh.read().splitlines() if l.startswith("| `tolerances.")]
    want = [f"| `tolerances.{k}` | number | {v} |" for k, v in attribute_docs().items()]
    assert rows == want, "docs/json.md's tolerances rows should read:\n" + "\n".join(want)
