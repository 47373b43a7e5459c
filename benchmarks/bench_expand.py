"""Benchmark of ``pinlocal.expand`` against the explicit formulas and against sympy brute force.

Usage::

    python benchmarks/bench_expand.py            # full run, writes docs/benchmarks.md (expand section)
    python benchmarks/bench_expand.py --quick    # small orders only, prints the table

Methods, all side by side in one run, each on the same signed screws:

``engine exact``   ``expand(m, K, exact=True)``: the seed's recursion over python-flint fmpq_mpoly.
``engine float``   ``expand(m, K, exact=False)``: the same recursion over dense floating polynomials.
``formula exact``  ``pinlocal.reference``: nested brackets (dnS, dnS2) for d^k S_i, k < K, plus the
                   product of exponential series (dkf1) for d^k f, k <= K, in flint fmpq arithmetic.
``formula float``  the same explicit formulas in numpy floats.
``sympy``          ``pinlocal.reference.brute_force_series``: sympy series of the product of
                   closed-form exponentials, symbolic in x (d^k f only).

Each (case, method, order) runs in a fresh subprocess on one core
(``OMP_NUM_THREADS=1`` etc.): time is the CPU time (``time.process_time``) of the first call in
that process, caches cold (the warm best of repeats is kept in the JSON), peak memory is the growth of ``ru_maxrss`` during the first run (it sees flint's and
numpy's allocations, which tracemalloc does not).  A method whose previous order took longer
than ``--budget`` seconds (or timed out) is not run at the higher orders.

The output size is the number of non-zero rational coefficients of all Taylor terms
T_1..T_K of all loops (the entries of the SPEC 5.1 JSON): no method can produce the expansion
faster than it can write these down.
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, HERE)

METHODS = ["engine exact", "engine float", "formula exact", "formula float", "sympy"]


# ------------------------------------------------------------------ cases

def build_case(name: str):
    import pinlocal
    if name == "double_watt":
        return pinlocal.load(pinlocal.model_path("double_watt"))
    if name == "stewart_gough":
        return pinlocal.load(pinlocal.model_path("stewart_gough"))
    if name == "spatial30":
        import tomllib

        from model_generators import random_loop_toml
        from pinlocal.io.toml_model import mechanism_from_dict
        types = ["revolute", "revolute", "helical", "revolute", "prismatic"] * 6
        text = random_loop_toml(30, 30, types=types, name="Random spatial 30-joint loop")
        return mechanism_from_dict(tomllib.loads(text), source="spatial30")
    raise KeyError(name)


def signed_screws(mech):
    import sympy as sp
    out = []
    for loop in mech.loops:
        out.append([[s * sp.Rational(c) for c in mech.joints[j].screw] for j, s in zip(loop.joints, loop.signs)])
    return out


def run_method(mech, method: str, order: int):
    from pinlocal.expansion import expand
    from pinlocal.reference import brute_force_series, nested_bracket_screws, product_series
    if method == "engine exact":
        return expand(mech, order, exact=True)
    if method == "engine float":
        return expand(mech, order, exact=False)
    Z = signed_screws(mech)
    if method.startswith("formula"):
        exact = method == "formula exact"
        if not exact:
            Z = [[[float(c) for c in z] for z in loop] for loop in Z]
        return [(nested_bracket_screws(z, order - 1, exact=exact), product_series(z, order, exact=exact)) for z in Z]
    if method == "sympy":
        return [brute_force_series(z, order) for z in Z]
    raise KeyError(method)


def output_size(mech, order: int) -> int:
    from pinlocal.expansion import expand
    e = expand(mech, order, exact=True)
    count = 0
    for l in range(mech.gamma):
        for k in range(1, order + 1):
            for row in e.loops[l].df[k]:
                for c in row:
                    count += len(e.ring.terms(c))
    return count


MEMORY_LIMIT = 8 * 1024**3   # bytes of address space per worker: fail rather than swap


def worker(case: str, method: str, order: int) -> dict:
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_LIMIT, MEMORY_LIMIT))
    mech = build_case(case)
    if method == "size":
        return {"coefficients": output_size(mech, order)}
    # CPU time of this process (the machine is shared: wall time would measure the neighbours)
    rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    t0 = time.process_time()
    run_method(mech, method, order)
    first = time.process_time() - t0
    rss1 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    best, total, reps = first, first, 1
    while total < 1.0 and reps < 50:
        t0 = time.process_time()
        run_method(mech, method, order)
        dt = time.process_time() - t0
        best, total, reps = min(best, dt), total + dt, reps + 1
    return {"time": first, "warm": best, "repeats": reps, "peak_mb": max(rss1 - rss0, 0) / 1024.0}


def run_in_subprocess(case: str, method: str, order: int, timeout: float) -> dict:
    env = dict(os.environ, OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1", MKL_NUM_THREADS="1",
               FLINT_NUM_THREADS="1")
    cmd = [sys.executable, os.path.abspath(__file__), "--worker", case, method, str(order)]
    try:
        r = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, env=env)
    except subprocess.TimeoutExpired:
        return {"timeout": timeout}
    if r.returncode != 0:
        last = (r.stderr.strip().splitlines() or [f"exit status {r.returncode}"])[-1]
        if "MemoryError" in r.stderr or r.returncode < 0 or not r.stderr.strip():
            last = f"out of memory or killed (limit {MEMORY_LIMIT / 1024**3:.0f} GB address space; {last})"
        return {"error": last}
    return json.loads(r.stdout.strip().splitlines()[-1])


# ------------------------------------------------------------------ driver

PLAN_FULL = [("double_watt", list(range(2, 9))), ("spatial30", [2, 3, 4, 5]), ("stewart_gough", [2, 3, 4])]
PLAN_QUICK = [("double_watt", [2, 3, 4]), ("spatial30", [2, 3]), ("stewart_gough", [2])]


def run_plan(plan, budget: float, timeout: float, engine_timeout: float, log=print) -> list[dict]:
    rows = []
    for case, orders in plan:
        stopped: dict[str, str] = {}
        for K in orders:
            row = {"case": case, "order": K}
            size = run_in_subprocess(case, "size", K, engine_timeout)
            row["coefficients"] = size.get("coefficients")
            for method in METHODS:
                if method in stopped:
                    row[method] = {"skipped": stopped[method]}
                    continue
                res = run_in_subprocess(case, method, K, engine_timeout if method.startswith("engine") else timeout)
                row[method] = res
                if "timeout" in res:
                    stopped[method] = f"order {K} timed out (> {res['timeout']:.0f} s)"
                elif "error" in res:
                    stopped[method] = f"order {K} failed: {res['error']}"
                elif res["time"] > budget:
                    stopped[method] = f"order {K} took {res['time']:.0f} s"
                log(f"{case} K={K} {method}: {res}")
            rows.append(row)
            if all(m in stopped for m in METHODS[:2]):
                break
    return rows


def _cell(res: dict) -> str:
    if "time" in res:
        t = res["time"]
        return f"{t * 1e3:.1f} ms" if t < 1 else f"{t:.2f} s"
    if "timeout" in res:
        return f"> {res['timeout']:.0f} s"
    if "skipped" in res:
        return "skipped"
    if "memory" in res.get("error", ""):
        return "out of memory (8 GB)"
    return "failed"


def _ratio(a: dict, b: dict) -> str:
    if "time" in a and "time" in b:
        return f"{b['time'] / a['time']:.0f}x"
    if "time" in a and "timeout" in b:
        return f"> {b['timeout'] / a['time']:.0f}x"
    return "-"


def _mem(res: dict) -> str:
    return f"{res['peak_mb']:.1f}" if "peak_mb" in res else "-"


CASE_TITLES = {
    "double_watt": "double-Watt (seed; n = 10, 3 loops)",
    "spatial30": "30-joint spatial single loop (random rational R/H/P screws)",
    "stewart_gough": "Stewart-Gough-like 6-UPS (models/stewart_gough.toml; n = 36, 5 computed loops)",
}


def table(rows: list[dict]) -> str:
    out = []
    for case in [c for c, _ in PLAN_FULL]:
        rs = [r for r in rows if r["case"] == case]
        if not rs:
            continue
        out.append(f"\n### {CASE_TITLES[case]}\n")
        out.append("| K | coefficients | engine exact | engine float | formula exact | formula float | sympy | "
                   "formula exact / engine exact | sympy / engine exact | engine exact us/coef | "
                   "peak MB (engine exact / float / formula exact / sympy) |")
        out.append("|---" * 11 + "|")
        for r in rs:
            ee, ef, fe, ff, sy = (r[m] for m in METHODS)
            per = f"{ee['time'] / r['coefficients'] * 1e6:.1f}" if "time" in ee and r.get("coefficients") else "-"
            out.append(f"| {r['order']} | {r.get('coefficients') or '-'} | {_cell(ee)} | {_cell(ef)} | {_cell(fe)} | "
                       f"{_cell(ff)} | {_cell(sy)} | {_ratio(ee, fe)} | {_ratio(ee, sy)} | {per} | "
                       f"{_mem(ee)} / {_mem(ef)} / {_mem(fe)} / {_mem(sy)} |")
        notes = []
        for r in rs:
            for m in METHODS:
                if "skipped" in r[m] and (m, r[m]["skipped"]) not in notes:
                    notes.append((m, r[m]["skipped"]))
        for m, why in notes:
            out.append(f"\n*{m}*: not run at higher orders ({why}).")
    return "\n".join(out)


def _find(rows, case, K):
    return next((r for r in rows if r["case"] == case and r["order"] == K), None)


def summary(rows: list[dict]) -> str:
    """Targets of the issue, and growth of time against output size (from the measured rows)."""
    out = ["\n### Targets (issue 2)\n"]
    r = _find(rows, "double_watt", 4)
    if r and "time" in r["engine exact"]:
        sy = r["sympy"]
        ratio = sy["time"] / r["engine exact"]["time"] if "time" in sy else None
        out.append(f"- double-Watt, order 4: sympy brute force / engine exact = "
                   f"{f'{ratio:.0f}x' if ratio else _cell(sy)} (target >= 100x): "
                   f"{'met' if ratio and ratio >= 100 else 'NOT met'}.")
    r = _find(rows, "stewart_gough", 4)
    if r:
        ee, ef = r["engine exact"], r["engine float"]
        ok_e = "time" in ee and ee["time"] < 10
        ok_f = "time" in ef and ef["time"] < 1
        out.append(f"- Stewart-Gough-like, order 4: exact {_cell(ee)} (target < 10 s): {'met' if ok_e else 'NOT met'}; "
                   f"floating {_cell(ef)} (target < 1 s): {'met' if ok_f else 'NOT met'}.")
    out.append("\n### Growth with the order\n")
    for case, _ in PLAN_FULL:
        rs = [r for r in rows if r["case"] == case and "time" in r["engine exact"] and r.get("coefficients")]
        if len(rs) < 2:
            continue
        def steps(get):
            vals = [get(r) for r in rs]
            if any(v is None for v in vals):
                return "-"
            return ", ".join(f"{vals[i + 1] / vals[i]:.1f}x" for i in range(len(vals) - 1))
        t = lambda m: (lambda r: r[m]["time"] if "time" in r[m] else None)   # noqa: E731
        out.append(f"- {CASE_TITLES[case]}, K = {rs[0]['order']}..{rs[-1]['order']}, per order step: output "
                   f"{steps(lambda r: r['coefficients'])}; engine exact {steps(t('engine exact'))}; "
                   f"engine float {steps(t('engine float'))}; formula float {steps(t('formula float'))}.")
    out.append(
        "\nWhy: the recursion (dSk, dkf, dkfinv) multiplies whole homogeneous polynomials of degrees r and k - r "
        "(bracket of a prefix sum with d^(k-1-r) S_i; d^i f times d^(k-i) f^-1), so its cost grows like the "
        "product of the operand sizes, about C(m+r-1, r) C(m+k-r-1, k-r) for a loop of m joints, while the "
        "output grows like C(m+K-1, K); on the 30-joint loop the time per output coefficient therefore rises "
        "with K.  Against sympy brute force and against the same explicit formulas in exact flint arithmetic "
        "the engine's lead grows with the order and the size of the model (ratio columns).  In floating point the explicit "
        "product of exponential series (one 4x4 product per monomial, work proportional to the output) is "
        "about as fast as the engine on these cases: the recursion's advantage is exactness with parameters, "
        "the screw differentials d^k S_i it yields on the way (needed by the minors, eq. dm), and one code "
        "path for all rings.  Small models are dominated by fixed costs (closure check, constant conversion: "
        "a few ms).  Memory is dominated by the stored d^k S_i and prefix sums.")
    return "\n".join(out)


def write_docs(text: str) -> None:
    path = os.path.join(ROOT, "docs", "benchmarks.md")
    with open(path) as fh:
        doc = fh.read()
    begin, end = "<!-- BEGIN expand -->", "<!-- END expand -->"
    i, j = doc.index(begin) + len(begin), doc.index(end)
    with open(path, "w") as fh:
        fh.write(doc[:i] + "\n" + text.strip() + "\n" + doc[j:])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--budget", type=float, default=60.0, help="skip higher orders of a method slower than this (s)")
    ap.add_argument("--timeout", type=float, default=300.0, help="per-run timeout of the baselines (s)")
    ap.add_argument("--no-docs", action="store_true", help="do not rewrite docs/benchmarks.md")
    ap.add_argument("--note", default="", help="text appended to the header of the docs section")
    ap.add_argument("--from-json", metavar="FILE", help="only render FILE (results of an earlier run) into the docs")
    ap.add_argument("--worker", nargs=3, metavar=("CASE", "METHOD", "ORDER"), help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.worker:
        case, method, order = args.worker
        print(json.dumps(worker(case, method, int(order))))
        return 0
    plan = PLAN_QUICK if args.quick else PLAN_FULL
    if args.from_json:
        with open(args.from_json) as fh:
            rows = json.load(fh)
    else:
        rows = run_plan(plan, args.budget, args.timeout, engine_timeout=max(args.timeout, 600.0),
                        log=lambda s: print(s, file=sys.stderr, flush=True))
        with open(os.path.join(HERE, "results_expand.json"), "w") as fh:
            json.dump(rows, fh, indent=1)
    import flint
    import numpy
    import sympy
    head = (f"Run: `python benchmarks/bench_expand.py` ({time.strftime('%Y-%m-%d')}, {platform.processor() or platform.machine()}, "
            f"Python {platform.python_version()}, python-flint {flint.__version__}, numpy {numpy.__version__}, "
            f"sympy {sympy.__version__}; one core, each cell a fresh process; CPU time of the first call, caches cold).  "
            "Times are for the whole model (all loops), from the signed screws to d^k f, k <= K.  "
            "*coefficients*: non-zero rational coefficients of T_1..T_K over all loops (the output floor).  "
            "*us/coef*: engine exact time per output coefficient.  Peak MB: growth of ru_maxrss during one run.")
    if args.note:
        head += "  " + args.note
    text = "## expand (issue: foundation)\n\n" + head + "\n" + table(rows) + "\n" + summary(rows)
    print(text)
    if not args.no_docs and not args.quick:
        write_docs(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
