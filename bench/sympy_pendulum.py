#!/usr/bin/env python3
"""SymPy baseline: Lagrange's equations of a planar n-link pendulum.

Pairs with the Rust criterion bench ``cargo bench -p tethys-derive --bench pendulum``.

Model: n point masses (all masses = 1) on massless rigid links (all lengths = 1),
gravity g, generalized coordinates the *absolute* link angles theta1..thetan
measured from the downward vertical.  Mass k sits at

    x_k =  sum_{i<=k} sin(theta_i),   y_k = -sum_{i<=k} cos(theta_i)

T = 1/2 sum_k (x_k'^2 + y_k'^2),  V = g sum_k y_k,  L = T - V.

Stages timed for every n (each run starts from an empty SymPy cache):

  setup     build positions, T - V and the LagrangesMethod object
  form      LagrangesMethod.form_lagranges_equations() alone
  expand    form + sympy.expand(eq, trig=False)     (polynomial expansion;
            does NOT apply sin^2+cos^2=1, so it is not trig-canonical)
  exp       form + expand(eq.rewrite(exp))          (a true canonical form:
            Laurent polynomial in exp(i*theta_k))
  trigsimp  form + sympy.trigsimp per equation      (capped)
  simplify  form + sympy.simplify per equation      (capped)

The capped stages run in a forked child that is killed after --cap seconds
(default 60); once a stage times out for some n it is not attempted for
larger n (reported as "skipped").  Times are the median over a few repeats
(5 if a run takes < 1 s, 3 if < 5 s, otherwise 1).

Output: one JSON object on stdout, human-readable progress on stderr.
Usage:  python3 bench/sympy_pendulum.py [--quick] [--nmax N] [--cap SECONDS]
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import os
import platform
import statistics
import subprocess
import sys
import time


def _ensure_packages() -> None:
    try:
        import sympy  # noqa: F401
    except ImportError:
        print("installing sympy from PyPI ...", file=sys.stderr)
        subprocess.check_call(
            [sys.executable, "-m", "pip", "install", "--quiet", "sympy"],
            stdout=sys.stderr,
        )


_ensure_packages()

import sympy as sp  # noqa: E402
from sympy.core.cache import clear_cache  # noqa: E402
from sympy.physics.mechanics import LagrangesMethod, dynamicsymbols  # noqa: E402


def log(*a) -> None:
    print(*a, file=sys.stderr, flush=True)


def build(n: int) -> LagrangesMethod:
    t = dynamicsymbols._t
    q = dynamicsymbols(f"theta1:{n + 1}")
    if n == 1:
        q = [q] if not isinstance(q, (list, tuple)) else q
    g = sp.Symbol("g")
    x = sp.S.Zero
    y = sp.S.Zero
    T = sp.S.Zero
    V = sp.S.Zero
    for qi in q:
        x += sp.sin(qi)
        y += -sp.cos(qi)
        T += (sp.diff(x, t) ** 2 + sp.diff(y, t) ** 2) / 2
        V += g * y
    return LagrangesMethod(T - V, list(q))


def _post(stage: str, eqs):
    """Apply the post-processing of `stage` to the list of equations."""
    if stage in ("form", "setup"):
        return eqs
    if stage == "expand":
        return [sp.expand(e, trig=False) for e in eqs]
    if stage == "exp":
        return [sp.expand(e.rewrite(sp.exp)) for e in eqs]
    if stage == "trigsimp":
        return [sp.trigsimp(e) for e in eqs]
    if stage == "simplify":
        return [sp.simplify(e) for e in eqs]
    raise ValueError(stage)


def run_once(n: int, stage: str) -> dict:
    """One cold-cache run: returns per-phase times and a size measure."""
    clear_cache()
    t0 = time.perf_counter()
    lm = build(n)
    t1 = time.perf_counter()
    eqs = list(lm.form_lagranges_equations())
    t2 = time.perf_counter()
    out = _post(stage, eqs)
    t3 = time.perf_counter()
    res = {"setup_s": t1 - t0, "form_s": t2 - t1, "post_s": t3 - t2, "total_s": t3 - t1}
    if stage == "expand" or stage == "exp":
        res["terms"] = sum(len(sp.Add.make_args(e)) for e in out)
    elif stage in ("trigsimp", "simplify"):
        res["count_ops"] = int(sp.count_ops(out))
    elif stage == "form":
        res["count_ops"] = int(sp.count_ops(eqs))
    return res


def _child(n, stage, conn):
    try:
        conn.send(("ok", run_once(n, stage)))
    except BaseException as exc:  # pragma: no cover - reported to parent
        conn.send(("err", repr(exc)))
    finally:
        conn.close()


def run_capped(n: int, stage: str, cap: float):
    ctx = mp.get_context("fork")
    parent, child = ctx.Pipe(duplex=False)
    p = ctx.Process(target=_child, args=(n, stage, child))
    p.start()
    child.close()
    if parent.poll(cap):
        status, payload = parent.recv()
        p.join()
        if status == "ok":
            return payload
        raise RuntimeError(payload)
    p.kill()
    p.join()
    return None  # timeout


def repeats_for(first: float) -> int:
    if first < 1.0:
        return 5
    if first < 5.0:
        return 3
    return 1


def measure(n: int, stage: str, cap: float | None):
    """Median over repeats.  Returns dict or {'timeout': True}."""
    runs = []
    first = run_capped(n, stage, cap) if cap else run_once(n, stage)
    if first is None:
        return {"timeout": True, "cap_s": cap}
    runs.append(first)
    for _ in range(repeats_for(first["total_s"]) - 1):
        r = run_capped(n, stage, cap) if cap else run_once(n, stage)
        if r is None:
            break
        runs.append(r)
    med = {k: statistics.median(r[k] for r in runs) for k in ("setup_s", "form_s", "post_s", "total_s")}
    for k in ("terms", "count_ops"):
        if k in first:
            med[k] = first[k]
    med["repeats"] = len(runs)
    return med


def machine_info() -> dict:
    cpu = None
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return {
        "nproc": os.cpu_count(),
        "cpu": cpu or platform.processor(),
        "python": platform.python_version(),
        "sympy": sp.__version__,
        "loadavg_at_start": os.getloadavg(),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="n = 1..3 only, cap 20 s")
    ap.add_argument("--nmax", type=int, default=None, help="largest n (default 8, 3 with --quick)")
    ap.add_argument("--cap", type=float, default=None, help="timeout for trigsimp/simplify (default 60 s, 20 with --quick)")
    args = ap.parse_args()
    nmax = args.nmax or (3 if args.quick else 8)
    cap = args.cap or (20.0 if args.quick else 60.0)

    uncapped = ["form", "expand", "exp"]
    capped = ["trigsimp", "simplify"]
    machine = machine_info()
    dead: dict[str, int] = {}
    results = []
    t_start = time.perf_counter()
    for n in range(1, nmax + 1):
        row = {"n": n}
        for stage in uncapped + capped:
            if stage in dead:
                row[stage] = {"skipped": True, "reason": f"timed out at n={dead[stage]}"}
                continue
            m = measure(n, stage, cap if stage in capped else None)
            if m.get("timeout"):
                dead[stage] = n
            row[stage] = m
        results.append(row)
        parts = []
        for stage in uncapped + capped:
            m = row[stage]
            if m.get("timeout"):
                parts.append(f"{stage}=TIMEOUT(>{cap:.0f}s)")
            elif m.get("skipped"):
                parts.append(f"{stage}=skipped")
            else:
                parts.append(f"{stage}={m['total_s']:.4f}s")
        log(f"n={n}: " + "  ".join(parts) + f"   [form alone {row['form']['form_s']:.4f}s]")

    out = {
        "benchmark": "sympy_pendulum",
        "pairs_with": "cargo bench -p tethys-derive --bench pendulum",
        "quick": bool(args.quick),
        "cap_s": cap,
        "machine": machine,
        "notes": {
            "form": "LagrangesMethod.form_lagranges_equations() alone (total_s == form_s)",
            "expand": "form + expand(trig=False); 'terms' = total Add terms over all n equations",
            "exp": "form + expand(rewrite(exp)); canonical Laurent polynomial in exp(I*theta_k)",
            "trigsimp": "form + trigsimp per equation; 'count_ops' of the result",
            "simplify": "form + simplify per equation; 'count_ops' of the result",
            "times": "seconds, median over 'repeats' cold-cache runs; total_s = form_s + post_s (setup excluded)",
        },
        "results": results,
        "wall_s": time.perf_counter() - t_start,
    }
    json.dump(out, sys.stdout, indent=1)
    sys.stdout.write("\n")


if __name__ == "__main__":
    main()
