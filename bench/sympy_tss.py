#!/usr/bin/env python3
"""SymPy baseline: derive the tethered-satellite equations (1.8) from (1.2)-(1.6).

Pairs with the Rust derivation bench of the tethys workspace (derive the TSS
equations of section 1 and reduce them to (1.8)).

Paper: Pascal, Djebli, El Bakkali, "A new deployment/retrieval scheme for a
tethered satellite system ...", section 1.

Stages (each timed; total = sum):

  form       T and V of (1.2)-(1.4) in the coordinates q = (R, nu, S, L, theta, phi)
             (dynamicsymbols), LagrangesMethod(T - V, q).form_lagranges_equations()
             -> all six Lagrange equations (1.5).  Generalized forces Q_theta,
             Q_phi are appended as plain symbols: eq_q - Q_q = 0.
  reduction  theta and phi equations only: insert the Kepler orbit (1.6)
             R = h^2/(f sigma), sigma = 1 + e cos nu, nudot = h/R^2,
             nuddot = d/dt nudot, change the independent variable t -> nu
             (x' = xdot/nudot, xdot = x' nudot, xddot = x'' nudot^2 + x' nuddot
             for x = theta, phi, S, L) and divide by m S^2 A nudot^2.
  proof      sympy.simplify(derived - paper) == 0 for both equations of (1.8),
             with G~ = S~'/S~, S~ = S sigma sqrt(A(S, L)) built literally from
             (1.7) and Q~ = Q/(m S^2 A nudot^2).

A numerical spot check (random parameter/state values, residual evaluated with
mpmath at 30 digits) is reported alongside the symbolic proof as a safety net;
it is not part of the timed stages.

Output: one JSON object on stdout, human-readable progress on stderr.
Usage:  python3 bench/sympy_tss.py [--quick] [--repeats N]
  --quick   one repeat, and the proof uses the cheaper expand_trig+cancel check
            instead of simplify (simplify is the full case)
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import random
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


# ----------------------------------------------------------------------------
# model
# ----------------------------------------------------------------------------

def a_of(S, L, mu2, rho, m):
    """A(S, L) of (1.3), with mu3 = rho L / m and mu1 = 1 - mu2 - mu3."""
    mu3 = rho * L / m
    mu1 = 1 - mu2 - mu3
    return mu1 * mu2 + mu3 / 4 * (mu1 + mu2 + sp.Rational(1, 3)) * (L / S) ** 2 - mu2 * mu3 * (L / S - 1)


class Syms:
    def __init__(self):
        self.t = dynamicsymbols._t
        self.R, self.nu, self.S, self.L, self.th, self.ph = dynamicsymbols("R nu S L theta phi")
        self.m, self.rho, self.mu2, self.f, self.h, self.e = sp.symbols("m rho mu2 f h e", positive=True)
        self.Qth, self.Qph = sp.symbols("Q_theta Q_phi")
        # nu as the new independent variable, and jets of S, L, theta, phi in nu
        self.v = sp.Symbol("nu", real=True)
        self.jet = {}
        for name in ("S", "L", "theta", "phi"):
            self.jet[name] = sp.symbols(f"{name}_0 {name}_1 {name}_2", real=True)


def stage_form(s: Syms):
    t = s.t
    R, nu, S, L, th, ph = s.R, s.nu, s.S, s.L, s.th, s.ph
    m, rho, mu2, f = s.m, s.rho, s.mu2, s.f
    d = lambda x: sp.diff(x, t)  # noqa: E731
    mu3 = rho * L / m
    A = a_of(S, L, mu2, rho, m)
    B = mu2 * (1 - mu2)
    T = m / 2 * (
        d(R) ** 2
        + R**2 * d(nu) ** 2
        + S**2 * A * ((d(th) + d(nu)) ** 2 * sp.cos(ph) ** 2 + d(ph) ** 2)
        + B * d(S) ** 2
        + mu3 * ((1 - mu3) * d(L) - 2 * mu2 * d(S)) * d(L)
    )
    V = -(f * m / R) * (1 + S**2 * A / (2 * R**2) * (3 * sp.cos(th) ** 2 * sp.cos(ph) ** 2 - 1))
    q = [R, nu, S, L, th, ph]
    lm = LagrangesMethod(T - V, q)
    eqs = lm.form_lagranges_equations()
    eqs = list(eqs)
    # generalized non-potential forces on theta and phi (1.5)
    eqs[4] = eqs[4] - s.Qth
    eqs[5] = eqs[5] - s.Qph
    return eqs


def orbit(s: Syms):
    """Kepler orbit (1.6) as functions of nu: sigma, R, nudot, nuddot."""
    v, e, h, f = s.v, s.e, s.h, s.f
    sigma = 1 + e * sp.cos(v)
    Rn = h**2 / (f * sigma)
    nud = h / Rn**2
    nudd = sp.diff(nud, v) * nud  # d/dt nudot = (d nudot / d nu) nudot
    return sigma, Rn, nud, nudd


def stage_reduce(s: Syms, eqs):
    t, v = s.t, s.v
    sigma, Rn, nud, nudd = orbit(s)
    rule = {
        s.R.diff(t, 2): sp.diff(Rn, v, 2) * nud**2 + sp.diff(Rn, v) * nudd,
        s.R.diff(t): sp.diff(Rn, v) * nud,
        s.R: Rn,
        s.nu.diff(t, 2): nudd,
        s.nu.diff(t): nud,
        s.nu: v,
    }
    for name, fn in (("S", s.S), ("L", s.L), ("theta", s.th), ("phi", s.ph)):
        x0, x1, x2 = s.jet[name]
        rule[fn.diff(t, 2)] = x2 * nud**2 + x1 * nudd
        rule[fn.diff(t)] = x1 * nud
        rule[fn] = x0
    S0, L0 = s.jet["S"][0], s.jet["L"][0]
    A0 = a_of(S0, L0, s.mu2, s.rho, s.m)
    scale = s.m * S0**2 * A0 * nud**2
    # xreplace is structural and top-down, so Derivative nodes are matched
    # before the bare functions inside them.
    d_th = eqs[4].xreplace(rule) / scale
    d_ph = eqs[5].xreplace(rule) / scale
    return d_th, d_ph


def paper_18(s: Syms):
    """Left minus right side of (1.8), in the nu-jet symbols."""
    v = s.v
    sigma, _Rn, nud, _nudd = orbit(s)
    th0, th1, th2 = s.jet["theta"]
    ph0, ph1, ph2 = s.jet["phi"]
    S0, S1, _ = s.jet["S"]
    L0, L1, _ = s.jet["L"]
    # G~ = S~'/S~ with S~(nu) = S sigma sqrt(A), S, L functions of nu   (1.7)
    Sf, Lf = sp.Function("S")(v), sp.Function("L")(v)
    St = Sf * sigma * sp.sqrt(a_of(Sf, Lf, s.mu2, s.rho, s.m))
    G = sp.diff(St, v) / St
    G = G.xreplace({Sf.diff(v): S1, Lf.diff(v): L1}).xreplace({Sf: S0, Lf: L0})
    A0 = a_of(S0, L0, s.mu2, s.rho, s.m)
    scale = s.m * S0**2 * A0 * nud**2
    Qth_t, Qph_t = s.Qth / scale, s.Qph / scale
    p_th = (
        th2 * sp.cos(ph0) ** 2
        + 2 * G * (th1 + 1) * sp.cos(ph0) ** 2
        - ph1 * (th1 + 1) * sp.sin(2 * ph0)
        + sp.Rational(3, 2) / sigma * sp.cos(ph0) ** 2 * sp.sin(2 * th0)
        - Qth_t
    )
    p_ph = (
        ph2
        + 2 * G * ph1
        + (th1 + 1) ** 2 / 2 * sp.sin(2 * ph0)
        + sp.Rational(3, 2) / sigma * sp.cos(th0) ** 2 * sp.sin(2 * ph0)
        - Qph_t
    )
    # the expanded form quoted in the brief: G~ = S'/S + sigma'/sigma + A'/(2A)
    A_S, A_L = sp.diff(A0, S0), sp.diff(A0, L0)
    G_expanded = S1 / S0 + sp.diff(sigma, v) / sigma + (A_S * S1 + A_L * L1) / (2 * A0)
    return p_th, p_ph, G, G_expanded


def cheap_zero(diff):
    """Cheaper decision procedure: expand trig of multiple angles, put over a
    common denominator and cancel (sufficient here, since sin(2x), cos(x)^2
    are the only trig relations needed)."""
    return sp.cancel(sp.expand(sp.expand_trig(sp.together(diff))))


def stage_proof(s: Syms, d_th, d_ph, quick: bool):
    p_th, p_ph, _G, _Gx = paper_18(s)
    res = []
    for derived, paper in ((d_th, p_th), (d_ph, p_ph)):
        diff = derived - paper
        res.append(cheap_zero(diff) if quick else sp.simplify(diff))
    return res


def numeric_check(s: Syms, d_th, d_ph, seed: int = 1) -> dict:
    """Evaluate derived - paper at random points with 30-digit arithmetic."""
    p_th, p_ph, G, Gx = paper_18(s)
    rng = random.Random(seed)
    worst = {"theta": 0.0, "phi": 0.0, "G": 0.0}
    syms = [s.m, s.rho, s.mu2, s.f, s.h, s.e, s.v, s.Qth, s.Qph] + [x for j in s.jet.values() for x in j]
    for _ in range(5):
        vals = {x: sp.Float(rng.uniform(0.1, 0.9), 30) for x in syms}
        vals[s.m] = sp.Float(rng.uniform(1.0, 3.0), 30)
        vals[s.jet["L"][0]] = vals[s.jet["S"][0]] * sp.Float(1.5, 30)  # S <= L
        for key, a, b in (("theta", d_th, p_th), ("phi", d_ph, p_ph), ("G", G, Gx)):
            r = abs(sp.N((a - b).xreplace(vals), 30))
            scale = abs(sp.N(b.xreplace(vals), 30)) + 1
            worst[key] = max(worst[key], float(r / scale))
    return worst


# ----------------------------------------------------------------------------
# driver
# ----------------------------------------------------------------------------

def run_once(quick: bool) -> dict:
    clear_cache()
    s = Syms()
    t0 = time.perf_counter()
    eqs = stage_form(s)
    t1 = time.perf_counter()
    d_th, d_ph = stage_reduce(s, eqs)
    t2 = time.perf_counter()
    res = stage_proof(s, d_th, d_ph, quick)
    t3 = time.perf_counter()
    alt = {}
    if not quick:
        # not part of total_s: the cheaper check, for reference
        clear_cache()
        ta = time.perf_counter()
        p_th, p_ph, _G, _Gx = paper_18(s)
        ok = [cheap_zero(d_th - p_th) == 0, cheap_zero(d_ph - p_ph) == 0]
        alt = {"proof_alt_s": time.perf_counter() - ta, "proved_alt": bool(all(ok))}
    return {
        "form_s": t1 - t0,
        "reduction_s": t2 - t1,
        "proof_s": t3 - t2,
        "total_s": t3 - t0,
        "proved_theta": bool(res[0] == 0),
        "proved_phi": bool(res[1] == 0),
        "residual_theta": str(res[0])[:500],
        "residual_phi": str(res[1])[:500],
        **alt,
        "count_ops_lagrange_eqs": int(sp.count_ops(eqs)),
        "count_ops_derived": [int(sp.count_ops(d_th)), int(sp.count_ops(d_ph))],
        "_keep": (s, d_th, d_ph),
    }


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
    return {"nproc": os.cpu_count(), "cpu": cpu or platform.processor(),
            "python": platform.python_version(), "sympy": sp.__version__,
            "loadavg_at_start": os.getloadavg()}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true",
                    help="1 repeat; proof by expand_trig+cancel instead of simplify")
    ap.add_argument("--repeats", type=int, default=None, help="number of cold-cache repeats (default 3; 1 with --quick)")
    args = ap.parse_args()
    reps = args.repeats or (1 if args.quick else 3)
    machine = machine_info()

    runs = []
    for i in range(reps):
        r = run_once(args.quick)
        runs.append(r)
        log(f"run {i + 1}/{reps}: form {r['form_s']:.3f}s  reduction {r['reduction_s']:.3f}s  "
            f"proof {r['proof_s']:.3f}s  total {r['total_s']:.3f}s  "
            f"proved theta={r['proved_theta']} phi={r['proved_phi']}"
            + (f"  [alt check {r['proof_alt_s']:.3f}s proved={r['proved_alt']}]" if "proof_alt_s" in r else ""))
    s, d_th, d_ph = runs[0]["_keep"]
    for r in runs:
        r.pop("_keep")
    med = {k: statistics.median(r[k] for r in runs) for k in ("form_s", "reduction_s", "proof_s", "total_s")}
    t0 = time.perf_counter()
    num = numeric_check(s, d_th, d_ph)
    t_num = time.perf_counter() - t0
    log(f"median: form {med['form_s']:.3f}s  reduction {med['reduction_s']:.3f}s  "
        f"proof {med['proof_s']:.3f}s  total {med['total_s']:.3f}s")
    log(f"numeric spot check (max rel. residual, 30 digits): {num}")
    out = {
        "benchmark": "sympy_tss",
        "pairs_with": "tethys derivation bench (TSS section 1 -> (1.8))",
        "quick": bool(args.quick),
        "proof_method": "cancel(expand(expand_trig(together(d))))" if args.quick else "simplify(d)",
        "machine": machine,
        "median": med,
        "proved": all(r["proved_theta"] and r["proved_phi"] for r in runs),
        "runs": runs,
        "numeric_check_max_rel_residual": num,
        "numeric_check_s": t_num,
    }
    json.dump(out, sys.stdout, indent=1)
    sys.stdout.write("\n")


if __name__ == "__main__":
    main()
