#!/usr/bin/env python3
"""SciPy baseline: integrate the tether attitude equations (1.8) with DOP853.

Pairs with the Rust integrator bench of the tethys workspace (generated RHS of
(1.8) + the Rust DOP853 integrator).

Case (circular orbit, no control forces, linear deployment law):
  e = 0 (sigma = 1), Q~_theta = Q~_phi = 0,
  p~(nu) = 1 + (p~_f - 1) nu / nu_f,  p~_f = 10,  nu_f = 40 pi,
  G~(nu) = p~'/p~ = (p~_f - 1) / (nu_f + (p~_f - 1) nu),
  state (theta, theta', phi, phi') = (0.1, 0, 0.1, 0) at nu = 0, integrated to nu_f,
  solve_ivp(method="DOP853", rtol=1e-10, atol=1e-12).

theta'' and phi'' are solved from (1.8) with sympy.solve (general sigma, G~, Q~),
then sigma = 1, Q~ = 0 and G~(nu) are substituted and the right-hand side is
turned into Python with sympy.lambdify.  RHS variants timed:

  lambdify_numpy   lambdify(..., modules="numpy")   (the headline number)
  lambdify_math    lambdify(..., modules="math")    (scalar math functions)
  handwritten      hand-written numpy RHS, for reference
  linear_2_1       hand-written RHS of the *linearized* system (2.1) -- the
                   problem the Rust bench `cargo bench -p tethys-generated
                   --bench integrator` times, so this row pairs with it 1:1

Wall time = median of 5 (1 with --quick) solve_ivp calls.  Also reported:
nfev, number of accepted steps, final state, and agreement between variants.

Sanity check: the linearized system (2.1) with this G~ (delta = 0) has the
closed-form solution (2.3); the linear_2_1 run is compared with it at nu_f.

--quick: nu_f = 4 pi (p~_f kept), 1 repeat.
Output: one JSON object on stdout, human-readable progress on stderr.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import statistics
import subprocess
import sys
import time


def _ensure_packages() -> None:
    try:
        import numpy  # noqa: F401
        import scipy  # noqa: F401
        import sympy  # noqa: F401
    except ImportError:
        print("installing sympy scipy numpy from PyPI ...", file=sys.stderr)
        subprocess.check_call(
            [sys.executable, "-m", "pip", "install", "--quiet", "sympy", "scipy", "numpy"],
            stdout=sys.stderr,
        )


_ensure_packages()

import numpy as np  # noqa: E402
import scipy  # noqa: E402
import sympy as sp  # noqa: E402
from scipy.integrate import solve_ivp  # noqa: E402

PF = 10.0
RTOL, ATOL = 1e-10, 1e-12
Y0 = [0.1, 0.0, 0.1, 0.0]


def log(*a) -> None:
    print(*a, file=sys.stderr, flush=True)


def symbolic_rhs(nu_f: float):
    """Solve (1.8) for theta'', phi''; return (sympy exprs, symbols, timing)."""
    t0 = time.perf_counter()
    nu = sp.Symbol("nu", real=True)
    th, dth, ph, dph, th2, ph2 = sp.symbols("theta dtheta phi dphi theta2 phi2", real=True)
    G, sigma, Qth, Qph = sp.symbols("G sigma Q_theta Q_phi", real=True)
    eq_th = (th2 * sp.cos(ph) ** 2 + 2 * G * (dth + 1) * sp.cos(ph) ** 2
             - dph * (dth + 1) * sp.sin(2 * ph)
             + sp.Rational(3, 2) / sigma * sp.cos(ph) ** 2 * sp.sin(2 * th) - Qth)
    eq_ph = (ph2 + 2 * G * dph + (dth + 1) ** 2 / 2 * sp.sin(2 * ph)
             + sp.Rational(3, 2) / sigma * sp.cos(th) ** 2 * sp.sin(2 * ph) - Qph)
    sol = sp.solve([eq_th, eq_ph], [th2, ph2], dict=True)[0]
    pf, nf = sp.Float(PF), sp.Float(nu_f)
    G_nu = (pf - 1) / (nf + (pf - 1) * nu)
    case = {sigma: 1, Qth: 0, Qph: 0, G: G_nu}
    a_th = sp.simplify(sol[th2].subs(case))
    a_ph = sp.simplify(sol[ph2].subs(case))
    t1 = time.perf_counter()
    return (a_th, a_ph), (nu, th, dth, ph, dph), t1 - t0


def make_lambdified(exprs, syms, modules):
    nu, th, dth, ph, dph = syms
    t0 = time.perf_counter()
    f = sp.lambdify((nu, th, dth, ph, dph), [dth, exprs[0], dph, exprs[1]], modules=modules)
    dt = time.perf_counter() - t0

    def rhs(t, y):
        return f(t, y[0], y[1], y[2], y[3])

    return rhs, dt


def make_handwritten(nu_f: float):
    k = PF - 1.0

    def rhs(t, y):
        th, dth, ph, dph = y
        G = k / (nu_f + k * t)
        w = dth + 1.0
        s2p = np.sin(2.0 * ph)
        c = np.cos(ph)
        ddth = -2.0 * G * w + dph * w * s2p / (c * c) - 1.5 * np.sin(2.0 * th)
        ddph = -2.0 * G * dph - 0.5 * w * w * s2p - 1.5 * np.cos(th) ** 2 * s2p
        return np.array([dth, ddth, dph, ddph])

    return rhs


def time_solve(rhs, nu_f: float, reps: int):
    times, sol = [], None
    for _ in range(reps):
        t0 = time.perf_counter()
        sol = solve_ivp(rhs, (0.0, nu_f), Y0, method="DOP853", rtol=RTOL, atol=ATOL)
        times.append(time.perf_counter() - t0)
    assert sol.success, sol.message
    return {
        "wall_s_median": statistics.median(times),
        "wall_s_all": times,
        "nfev": int(sol.nfev),
        "steps": int(len(sol.t) - 1),
        "final_nu": float(sol.t[-1]),
        "final_state": [float(x) for x in sol.y[:, -1]],
        "us_per_fev": 1e6 * statistics.median(times) / sol.nfev,
    }


def make_linear(nu_f: float):
    """Hand-written RHS of the linearized system (2.1), delta = 0 law."""
    k = PF - 1.0

    def rhs(v, y):
        G = k / (nu_f + k * v)
        return [y[1], -2.0 * G * (y[1] + 1.0) - 3.0 * y[0], y[3], -2.0 * G * y[3] - 4.0 * y[2]]

    return rhs


def linear_closed_form(nu_f: float) -> list:
    """(2.3) with delta = 0 (p~ linear, G~ = p~'/p~), Q = 0, matched to Y0."""
    k = PF - 1.0
    G0 = k / nu_f
    r3 = math.sqrt(3.0)
    # theta = -2/3 G + (C sin(r3 nu) + D cos(r3 nu)) / p~ ; phi = (E sin 2nu + F cos 2nu) / p~
    D = Y0[0] + 2.0 / 3.0 * G0                  # theta(0)  = -2/3 G0 + D
    C = (G0 * D - 2.0 / 3.0 * G0**2) / r3       # theta'(0) = 2/3 G0^2 + r3 C - G0 D = 0
    F = Y0[2]                                   # phi(0)    = F
    E = G0 * F / 2.0                            # phi'(0)   = 2E - G0 F = 0
    v = nu_f
    G = k / (nu_f + k * v)
    p = 1.0 + k * v / nu_f
    sn, cs = math.sin(r3 * v), math.cos(r3 * v)
    u = C * sn + D * cs
    du = r3 * (C * cs - D * sn)
    th = -2.0 / 3.0 * G + u / p
    dth = 2.0 / 3.0 * G**2 + du / p - G * u / p   # G' = -G^2, p'/p = G
    w = E * math.sin(2 * v) + F * math.cos(2 * v)
    dw = 2 * (E * math.cos(2 * v) - F * math.sin(2 * v))
    return [th, dth, w / p, dw / p - G * w / p]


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
            "scipy": scipy.__version__, "numpy": np.__version__,
            "loadavg_at_start": os.getloadavg()}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="nu_f = 4 pi, 1 repeat")
    ap.add_argument("--repeats", type=int, default=None, help="solve_ivp repeats (default 5; 1 with --quick)")
    args = ap.parse_args()
    nu_f = (4.0 if args.quick else 40.0) * math.pi
    reps = args.repeats or (1 if args.quick else 5)
    machine = machine_info()

    exprs, syms, t_sym = symbolic_rhs(nu_f)
    log(f"symbolic solve of (1.8) for theta'', phi'': {t_sym:.3f}s")
    log(f"  theta'' = {exprs[0]}")
    log(f"  phi''   = {exprs[1]}")

    variants = {}
    rhs_np, t_l_np = make_lambdified(exprs, syms, "numpy")
    rhs_m, t_l_m = make_lambdified(exprs, syms, "math")
    rhs_h = make_handwritten(nu_f)
    for name, rhs, t_build in (("lambdify_numpy", rhs_np, t_l_np),
                               ("lambdify_math", rhs_m, t_l_m),
                               ("handwritten_numpy", rhs_h, 0.0),
                               ("linear_2_1", make_linear(nu_f), 0.0)):
        r = time_solve(rhs, nu_f, reps)
        r["lambdify_s"] = t_build
        variants[name] = r
        log(f"{name:18s}: {r['wall_s_median']:.4f}s median of {reps}  nfev={r['nfev']}  steps={r['steps']}  "
            f"{r['us_per_fev']:.2f} us/fev  final={['%.12g' % x for x in r['final_state']]}")
    ref = np.array(variants["lambdify_numpy"]["final_state"])
    agree = {k: float(np.max(np.abs(np.array(v["final_state"]) - ref)))
             for k, v in variants.items() if k != "linear_2_1"}
    cf = linear_closed_form(nu_f)
    lin = {"closed_form_final_state": cf,
           "max_abs_diff_vs_integrated": float(np.max(np.abs(np.array(cf) - np.array(variants["linear_2_1"]["final_state"]))))}
    log(f"max |final state - lambdify_numpy final state| per nonlinear variant: {agree}")
    log(f"linear (2.1) integrated vs closed form (2.3) at nu_f: max diff {lin['max_abs_diff_vs_integrated']:.3e}")

    out = {
        "benchmark": "scipy_dop853",
        "pairs_with": "tethys integrator bench (DOP853 on the generated (1.8) RHS)",
        "quick": bool(args.quick),
        "case": {"e": 0, "sigma": 1, "Q": 0, "p_f": PF, "nu_f": nu_f, "nu_f_over_pi": nu_f / math.pi,
                 "y0": Y0, "rtol": RTOL, "atol": ATOL, "method": "DOP853",
                 "G": "(p_f-1)/(nu_f+(p_f-1)*nu)"},
        "machine": machine,
        "symbolic_solve_s": t_sym,
        "rhs_exprs": [str(e) for e in exprs],
        "variants": variants,
        "final_state_max_abs_diff_vs_lambdify_numpy": agree,
        "linear_closed_form_check": lin,
    }
    json.dump(out, sys.stdout, indent=1)
    sys.stdout.write("\n")


if __name__ == "__main__":
    main()
