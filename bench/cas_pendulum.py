#!/usr/bin/env python3
"""tethys against Symbolica, SymEngine and SymPy on the planar n-link pendulum.

Pairs with ``cargo bench -p tethys-derive --bench pendulum`` (groups
``pendulum`` for unit masses and ``pendulum_symbolic`` for symbolic masses) and
with ``cargo run --release -p tethys-derive --example pendulum_values``.

Construction (the same as derive/benches/common/mod.rs): link k carries a point
mass m_k at its end and has length l_k ("symbolic"), or m_k = l_k = 1 ("unit");
absolute angles q_k from the downward vertical, gravity g.

    x_k = sum_{i<=k} l_i sin q_i,   y_k = -sum_{i<=k} l_i cos q_i
    T = 1/2 sum_k m_k (x_k'^2 + y_k'^2),   V = g sum_k m_k y_k
    E_i = d/dt dT/dq_i' - d(T - V)/dq_i

Time derivatives use the chain rule over q_j, q_j' and q_j'' (plain symbols
q_j, u_j, a_j), since none of these engines has tethys's coordinates.

Canonical form: fully expanded, then sin(q)^2 -> 1 - cos(q)^2 and a second
expansion (these engines do not decide sin^2 + cos^2 = 1; tethys's simplify
does). The result then has exactly tethys's terms, which the script checks,
with the values at tethys's points.

Two constructions per engine, both timed; the table uses the faster one:
  diff    differentiate T and V as built, then bring each E_i to canonical form
  expand  bring T to canonical form first (expand V), then differentiate and
          bring each E_i to canonical form

Symbolica runs in its free restricted mode (no licence key: one thread).

Packages: if symengine or symbolica does not import, the script makes a venv
at target/cas-venv (beside the build, ignored by git) with the pinned versions
below and runs itself again inside it.

Output: one JSON object on stdout, progress on stderr.
Usage:  bench/cas_pendulum.py [--quick] [--ns 4,6,8,10,12] [--rounds R]
                              [--sympy-cap SECONDS] [--no-tethys]
        bench/cas_pendulum.py --table RESULTS.json    (markdown table)
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import re
import statistics
import subprocess
import sys
import time

PINS = ["symengine==0.15.0", "symbolica==3.0.2", "sympy==1.14.0"]
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
VENV = os.path.join(ROOT, "target", "cas-venv")
# A power of a sine left in a printed result (Symbolica writes ^, the others **).
SIN_POWER = re.compile(r"sin\(\w+\)(\^|\*\*)")


def log(*a) -> None:
    print(*a, file=sys.stderr, flush=True)


def ensure_packages() -> None:
    """Re-runs this script in target/cas-venv when the engines are missing."""
    try:
        import symbolica  # noqa: F401
        import symengine  # noqa: F401
        import sympy  # noqa: F401

        return
    except ImportError:
        pass
    py = os.path.join(VENV, "bin", "python")
    if os.path.abspath(sys.executable) == os.path.abspath(py):
        sys.exit("cas_pendulum.py: the venv at target/cas-venv lacks the engines; remove it and retry")
    if not os.path.exists(py):
        log(f"making {VENV} with {' '.join(PINS)} ...")
        subprocess.check_call([sys.executable, "-m", "venv", VENV], stdout=sys.stderr)
    subprocess.check_call([py, "-m", "pip", "install", "--quiet", *PINS], stdout=sys.stderr)
    os.execv(py, [py, os.path.abspath(__file__), *sys.argv[1:]])


# ---------------------------------------------------------------------------
# Engines. Each adapter offers symbols, sin/cos, diff, expand, the sin^2
# rewrite, term count and float evaluation; the construction is shared.


class SymbolicaEngine:
    name = "symbolica"

    def __init__(self):
        import symbolica as sb

        self.sb = sb
        self.E = sb.Expression
        self.w = sb.S("x_")
        self.version = version_of("symbolica")

    def reset(self):
        """Symbolica keeps no results between calls."""

    def symbols(self, names):
        return list(self.sb.S(*names)) if len(names) > 1 else [self.sb.S(names[0])]

    def num(self, k):
        return self.E.num(k)

    def sin(self, x):
        return self.E.SIN(x)

    def cos(self, x):
        return self.E.COS(x)

    def diff(self, e, x):
        return e.derivative(x)

    def expand(self, e):
        return e.expand()

    def rewrite(self, e, qs):
        return e.replace(self.E.SIN(self.w) ** 2, 1 - self.E.COS(self.w) ** 2)

    def terms(self, e):
        return len(e) if e.get_type() == self.sb.AtomType.Add else 1

    def value(self, e, env):
        v = e.evaluate(env)
        return complex(v).real

    def has_sin_square(self, e):
        return bool(SIN_POWER.search(str(e)))


class SymEngineLike:
    """SymEngine and SymPy share one adapter: their APIs agree here."""

    def __init__(self, mod, name):
        self.m = mod
        self.name = name
        self.version = version_of(name)

    def reset(self):
        """SymPy memoises results; a timed run starts from an empty cache."""
        if self.name == "sympy":
            from sympy.core.cache import clear_cache

            clear_cache()

    def symbols(self, names):
        return [self.m.Symbol(s) for s in names]

    def num(self, k):
        return self.m.Integer(k)

    def sin(self, x):
        return self.m.sin(x)

    def cos(self, x):
        return self.m.cos(x)

    def diff(self, e, x):
        return self.m.diff(e, x)

    def expand(self, e):
        return self.m.expand(e)

    def rewrite(self, e, qs):
        return e.xreplace({self.m.sin(q) ** 2: 1 - self.m.cos(q) ** 2 for q in qs})

    def terms(self, e):
        return len(e.args) if isinstance(e, self.m.Add) else 1

    def value(self, e, env):
        return float(e.xreplace(env))

    def has_sin_square(self, e):
        return bool(SIN_POWER.search(str(e)))


def version_of(pkg):
    from importlib.metadata import version

    return version(pkg)


# ---------------------------------------------------------------------------
# The construction.


class Pendulum:
    def __init__(self, eng, n, masses):
        self.eng, self.n = eng, n
        names = ["g"] + [f"{p}{k}" for k in range(1, n + 1) for p in ("q", "qd", "qdd")]
        if masses == "symbolic":
            names += [f"{p}{k}" for k in range(1, n + 1) for p in ("m", "l")]
        self.sym = dict(zip(names, eng.symbols(names)))
        s = self.sym
        self.q = [s[f"q{k}"] for k in range(1, n + 1)]
        self.u = [s[f"qd{k}"] for k in range(1, n + 1)]
        self.a = [s[f"qdd{k}"] for k in range(1, n + 1)]
        one = eng.num(1)
        self.m = [s[f"m{k}"] for k in range(1, n + 1)] if masses == "symbolic" else [one] * n
        self.l = [s[f"l{k}"] for k in range(1, n + 1)] if masses == "symbolic" else [one] * n

    def dt(self, f):
        """d/dt by the chain rule through q_j -> u_j -> a_j."""
        d = self.eng.num(0)
        for q, u, a in zip(self.q, self.u, self.a):
            d = d + self.eng.diff(f, q) * u + self.eng.diff(f, u) * a
        return d

    def energies(self):
        e = self.eng
        x = y = e.num(0)
        kin = pot = e.num(0)
        for q, m, l in zip(self.q, self.m, self.l):
            x = x + l * e.sin(q)
            y = y - l * e.cos(q)
            kin = kin + m * (self.dt(x) ** 2 + self.dt(y) ** 2)
            pot = pot + m * y
        return kin / 2, self.sym["g"] * pot

    def canonical(self, e):
        eng = self.eng
        return eng.expand(eng.rewrite(eng.expand(e), self.q))

    def derive(self, strategy):
        kin, pot = self.energies()
        if strategy == "expand":
            kin = self.canonical(kin)
            pot = self.eng.expand(pot)
        lag = kin - pot
        return [
            self.canonical(self.dt(self.eng.diff(kin, u)) - self.eng.diff(lag, q))
            for q, u in zip(self.q, self.u)
        ]


# ---------------------------------------------------------------------------
# Checks against tethys and timing.


def tethys_values(ns):
    """Runs the pendulum_values example: tethys's terms and values at its points."""
    cmd = ["cargo", "run", "--release", "--quiet", "-p", "tethys-derive", "--example", "pendulum_values", "--"]
    out = subprocess.run(cmd + [str(n) for n in ns], cwd=ROOT, check=True, capture_output=True, text=True)
    return {(c["n"], c["masses"]): c for c in json.loads(out.stdout)["cases"]}


def check(eng, case, eqs, pend):
    """Largest relative difference from tethys's values, and the term counts."""
    worst = 0.0
    for pt in case["points"]:
        env = {pend.sym[k]: v for k, v in pt["vars"].items()}
        ours = [eng.value(e, env) for e in eqs]
        scale = max(1.0, max(abs(v) for v in pt["values"]))
        worst = max(worst, max(abs(a - b) for a, b in zip(ours, pt["values"])) / scale)
    terms = [eng.terms(e) for e in eqs]
    left = sum(eng.has_sin_square(e) for e in eqs)
    return {
        "max_rel_diff": worst,
        "terms": terms,
        "terms_total": sum(terms),
        "terms_match_tethys": terms == case["terms"],
        "eqs_with_sin_power": left,
    }


def time_runs(fn, reset, min_runs, min_total, max_runs):
    times = []
    start = time.perf_counter()
    while len(times) < max_runs and (len(times) < min_runs or time.perf_counter() - start < min_total):
        reset()
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return {"median_s": statistics.median(times), "min_s": min(times), "max_s": max(times), "runs": len(times)}


def measure_engine(eng, ns, masses, cases, args, cap):
    rows = []
    for n in ns:
        row = {"n": n}
        for strategy in ("diff", "expand"):
            prev = [r[strategy] for r in rows if "median_s" in r.get(strategy, {})]
            if prev and cap and prev[-1]["median_s"] * (n / prev[-1]["n"]) ** 4 > cap:
                row[strategy] = {"skipped": f"predicted over {cap:.0f} s from n = {prev[-1]['n']}"}
                continue
            pend = Pendulum(eng, n, masses)
            eqs = pend.derive(strategy)
            res = check(eng, cases[(n, masses)], eqs, pend)
            slow = cap is not None
            res.update(
                time_runs(
                    lambda: Pendulum(eng, n, masses).derive(strategy),
                    eng.reset,
                    1 if slow else 5,
                    0.0 if slow else args.min_total,
                    1 if slow else 200,
                )
            )
            res["n"] = n
            row[strategy] = res
            log(
                f"  {eng.name:9} {masses:8} n={n:2} {strategy:6} {res['median_s'] * 1e3:9.2f} ms"
                f"  terms={res['terms_total']} match={res['terms_match_tethys']} rel={res['max_rel_diff']:.1e}"
            )
        rows.append(row)
    return rows


def run_criterion(ns):
    """Runs the criterion bench for these n and reads its median estimates."""
    pat = "^pendulum(_symbolic)?/(" + "|".join(str(n) for n in ns) + ")$"
    cmd = ["cargo", "bench", "-p", "tethys-derive", "--bench", "pendulum", "--", "--noplot", pat]
    proc = subprocess.run(cmd, cwd=ROOT, check=True, capture_output=True, text=True)
    out = {}
    for group, masses in (("pendulum", "unit"), ("pendulum_symbolic", "symbolic")):
        for n in ns:
            path = os.path.join(ROOT, "target", "criterion", group, str(n), "new", "estimates.json")
            with open(path) as fh:
                est = json.load(fh)
            out[f"{masses}/{n}"] = {
                "median_s": est["median"]["point_estimate"] * 1e-9,
                "median_ci_s": [x * 1e-9 for x in est["median"]["confidence_interval"].values() if isinstance(x, float)],
            }
    return out, proc.stderr


def machine_info():
    cpu = None
    with open("/proc/cpuinfo") as fh:
        for line in fh:
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    return {"nproc": os.cpu_count(), "cpu": cpu, "python": platform.python_version()}


def one_round(engines, ns, cases, args, first):
    rnd = {"loadavg_start": os.getloadavg()}
    if not args.no_tethys:
        log("tethys: cargo bench (criterion) ...")
        rnd["tethys"], rnd["tethys_stage_report"] = run_criterion(ns)
        for k, v in rnd["tethys"].items():
            log(f"  tethys    {k:12} {v['median_s'] * 1e3:9.3f} ms")
    for eng in engines:
        if eng.name == "sympy" and not first:
            continue
        cap = args.sympy_cap if eng.name == "sympy" else None
        for masses in ("unit", "symbolic"):
            rnd.setdefault(eng.name, {})[masses] = measure_engine(eng, ns, masses, cases, args, cap)
    rnd["loadavg_end"] = os.getloadavg()
    return rnd


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="n = 2,4 only, one round, no SymPy")
    ap.add_argument("--ns", default="4,6,8,10,12")
    ap.add_argument("--rounds", type=int, default=1, help="repeat the comparison, for a range (SymPy in the first round only)")
    ap.add_argument("--min-total", type=float, default=1.0, help="seconds of repeats per fast case")
    ap.add_argument("--sympy-cap", type=float, default=60.0, help="skip SymPy where one run is predicted over this")
    ap.add_argument("--no-tethys", action="store_true", help="skip the criterion bench")
    ap.add_argument("--table", metavar="JSON", help="print the README table from a results file and exit")
    args = ap.parse_args()
    if args.table:
        with open(args.table) as fh:
            print(table(json.load(fh)))
        return
    ensure_packages()
    # Symbolica prints its licence banner on fd 1; the JSON keeps fd 1's file
    # and everything else written to fd 1 goes to stderr.
    json_out = os.fdopen(os.dup(1), "w")
    os.dup2(2, 1)
    ns = [2, 4] if args.quick else [int(x) for x in args.ns.split(",")]
    import symengine
    import sympy

    engines = [SymbolicaEngine(), SymEngineLike(symengine, "symengine")]
    if not args.quick:
        engines.append(SymEngineLike(sympy, "sympy"))
    log("tethys: pendulum_values ...")
    cases = tethys_values(ns)
    rounds = []
    for r in range(1 if args.quick else args.rounds):
        log(f"round {r + 1}, load {os.getloadavg()}")
        rounds.append(one_round(engines, ns, cases, args, r == 0))
    out = {
        "benchmark": "cas_pendulum",
        "machine": machine_info(),
        "versions": {e.name: e.version for e in engines},
        "symbolica_mode": "restricted (no licence key): one thread",
        "ns": ns,
        "tethys_terms": {f"{m}/{n}": sum(c["terms"]) for (n, m), c in sorted(cases.items())},
        "rounds": rounds,
    }
    json.dump(out, json_out, indent=1)
    json_out.write("\n")
    json_out.close()


# ---------------------------------------------------------------------------
# The README table.


def best(rows_by_round, n):
    """Per round, the faster construction's median at n; and which it was."""
    vals, which = [], []
    for rows in rows_by_round:
        row = next(r for r in rows if r["n"] == n)
        opts = [(row[s]["median_s"], s) for s in ("diff", "expand") if "median_s" in row.get(s, {})]
        if not opts:
            return None, None
        t, s = min(opts)
        vals.append(t)
        which.append(s)
    return vals, sorted(set(which))


def fmt(t):
    if t is None:
        return "–"
    return f"{t * 1e3:.3g} ms" if t < 1 else f"{t:.3g} s"


def fmt_ratio(r):
    return f"{r:.2f}×" if r < 10 else f"{r:,.0f}×"


def fmt_range(vals):
    if not vals:
        return "–"
    lo, hi, med = min(vals), max(vals), statistics.median(vals)
    return fmt(med) if len(vals) == 1 else f"{fmt(med)} ({fmt(lo)}–{fmt(hi)})"


def fit_exponent(ns, ts):
    pts = [(math.log(n), math.log(t)) for n, t in zip(ns, ts) if t]
    if len(pts) < 2:
        return None
    mx = sum(p[0] for p in pts) / len(pts)
    my = sum(p[1] for p in pts) / len(pts)
    return sum((x - mx) * (y - my) for x, y in pts) / sum((x - mx) ** 2 for x, _ in pts)


def table(res):
    rounds = res["rounds"]
    lines = []
    for masses in ("unit", "symbolic"):
        lines.append(f"\n{masses} masses and lengths\n")
        lines.append("| n | terms | tethys | Symbolica | SymEngine | SymPy | Symbolica / tethys | SymEngine / tethys | SymPy / tethys |")
        lines.append("|---|---|---|---|---|---|---|---|---|")
        med = {"tethys": [], "symbolica": [], "symengine": [], "sympy": []}
        for n in res["ns"]:
            tt = [r["tethys"][f"{masses}/{n}"]["median_s"] for r in rounds]
            cells, ratios = [], []
            med["tethys"].append(statistics.median(tt))
            for eng in ("symbolica", "symengine", "sympy"):
                vals, which = best([r[eng][masses] for r in rounds if eng in r], n)
                med[eng].append(statistics.median(vals) if vals else None)
                cells.append(fmt_range(vals) + (f" [{'/'.join(which)}]" if which else ""))
                ratios.append(fmt_ratio(statistics.median(vals) / statistics.median(tt)) if vals else "–")
            terms = res["tethys_terms"][f"{masses}/{n}"]
            lines.append(f"| {n} | {terms} | {fmt_range(tt)} | " + " | ".join(cells + ratios) + " |")
        fits = []
        for eng, ts in med.items():
            ns = [n for n, t in zip(res["ns"], ts) if t]
            e = fit_exponent(ns, [t for t in ts if t])
            fits.append(f"{eng} n^{e:.2f}" if e is not None else f"{eng} –")
        lines.append("\nPower-law fit of time against n: " + ", ".join(fits) + ".")
    return "\n".join(lines)


if __name__ == "__main__":
    main()
