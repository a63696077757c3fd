#!/usr/bin/env python3
"""PyDy baseline: the double pendulum written, derived, generated and run.

Pairs with `cargo xtask run double_pendulum/motion` (the model
`model/models/double_pendulum.model`), the end-to-end job of issue #10: a
model written from scratch, derived, turned into code and integrated. PyDy
(`sympy.physics.mechanics` + `pydy.codegen`) is the Python toolchain that does
the same in a few lines; this script times each of its stages on the same
system and the same case as the README's run:

  derive    positions of the two bobs from the absolute angles theta1, theta2,
            Kane's method (KanesMethod.kanes_equations), the stage PyDy's own
            examples use
  codegen   pydy.codegen.ode_function_generators.generate_ode_function, with
            the 'lambdify' generator (and 'cython' where Cython and a C
            compiler are at hand)
  integrate scipy.integrate.solve_ivp(method="DOP853", rtol=1e-10, atol=1e-12)
            over t in [0, 20] from theta1 = 1.2, theta2 = -0.4, at rest, with
            m1 = 1, m2 = 2, l1 = l2 = 1, g = 9.81, 1001 samples (t_eval)

The final state and the energy drift are printed so that they can be checked
against tethys's run of the same case (`--tethys-csv`, the CSV written by
`cargo xtask run double_pendulum/motion --set θ₁=1.2 --set θ₂=-0.4
--set 'm₂=2 kg' --span 0:20 --out pendulum.csv`).

Output: one JSON object on stdout, progress on stderr.
Usage:  python3 bench/pydy_double_pendulum.py [--repeats N] [--tethys-csv FILE]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import time


def _ensure_packages() -> None:
    try:
        import Cython  # noqa: F401
        import numpy  # noqa: F401
        import pydy  # noqa: F401
        import scipy  # noqa: F401
        import sympy  # noqa: F401
    except ImportError:
        # Cython gives PyDy its fastest generator, compiled C.
        pkgs = ["pydy", "sympy", "scipy", "numpy", "cython"]
        print(f"installing {' '.join(pkgs)} from PyPI ...", file=sys.stderr)
        subprocess.check_call(
            [sys.executable, "-m", "pip", "install", "--quiet", *pkgs],
            stdout=sys.stderr,
        )


def derive():
    """Kane's equations of the planar double pendulum, absolute angles."""
    import sympy as sm
    import sympy.physics.mechanics as me

    sm.core.cache.clear_cache()
    q1, q2 = me.dynamicsymbols("theta1 theta2")
    u1, u2 = me.dynamicsymbols("omega1 omega2")
    m1, m2, l1, l2, g = sm.symbols("m1 m2 l1 l2 g")
    N = me.ReferenceFrame("N")
    O = me.Point("O")
    O.set_vel(N, 0)
    # x to the right, y up; the angles from the downward vertical.
    P1 = O.locatenew("P1", l1 * sm.sin(q1) * N.x - l1 * sm.cos(q1) * N.y)
    P2 = P1.locatenew("P2", l2 * sm.sin(q2) * N.x - l2 * sm.cos(q2) * N.y)
    kd = [q1.diff() - u1, q2.diff() - u2]
    subs = {q1.diff(): u1, q2.diff(): u2}
    P1.set_vel(N, P1.pos_from(O).dt(N).subs(subs))
    P2.set_vel(N, P2.pos_from(O).dt(N).subs(subs))
    bodies = [me.Particle("b1", P1, m1), me.Particle("b2", P2, m2)]
    loads = [(P1, -m1 * g * N.y), (P2, -m2 * g * N.y)]
    kane = me.KanesMethod(N, q_ind=[q1, q2], u_ind=[u1, u2], kd_eqs=kd)
    kane.kanes_equations(bodies, loads)
    return kane, [q1, q2], [u1, u2], [m1, m2, l1, l2, g]


def codegen(kane, q, u, constants, generator):
    from pydy.codegen.ode_function_generators import generate_ode_function

    return generate_ode_function(
        kane.forcing_full,
        q,
        u,
        constants,
        mass_matrix=kane.mass_matrix_full,
        generator=generator,
    )


CONSTANTS = [1.0, 2.0, 1.0, 1.0, 9.81]  # m1, m2, l1, l2, g
X0 = [1.2, -0.4, 0.0, 0.0]  # theta1, theta2, omega1, omega2


def energy(x):
    import numpy as np

    m1, m2, l1, l2, g = CONSTANTS
    t1, t2, w1, w2 = x
    v2sq = l1**2 * w1**2 + l2**2 * w2**2 + 2 * l1 * l2 * w1 * w2 * np.cos(t1 - t2)
    t = 0.5 * m1 * l1**2 * w1**2 + 0.5 * m2 * v2sq
    v = -(m1 + m2) * g * l1 * np.cos(t1) - m2 * g * l2 * np.cos(t2)
    return t + v


def integrate(rhs):
    import numpy as np
    from scipy.integrate import solve_ivp

    p = np.array(CONSTANTS)
    t_eval = np.linspace(0.0, 20.0, 1001)
    start = time.perf_counter()
    sol = solve_ivp(
        lambda t, x: rhs(x, t, p),
        (0.0, 20.0),
        X0,
        method="DOP853",
        rtol=1e-10,
        atol=1e-12,
        t_eval=t_eval,
    )
    wall = time.perf_counter() - start
    return sol, wall


def tethys_final(path):
    """The last row of tethys's CSV: t, θ₁, θ̇₁, θ₂, θ̇₂, H."""
    with open(path, encoding="utf-8") as f:
        rows = [line.split(",") for line in f.read().splitlines()[1:]]
    last = [float(v) for v in rows[-1]]
    return {"theta1": last[1], "omega1": last[2], "theta2": last[3], "omega2": last[4]}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--tethys-csv")
    args = ap.parse_args()
    _ensure_packages()
    import pydy
    import scipy
    import sympy

    results = {}
    derive_s, codegen_s = [], {}
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        kane, q, u, c = derive()
        derive_s.append(time.perf_counter() - t0)
        for gen in ["lambdify", "cython"]:
            t0 = time.perf_counter()
            try:
                rhs = codegen(kane, q, u, c, gen)
            except Exception as e:  # Cython or a compiler may be missing.
                codegen_s.setdefault(gen, None)
                results.setdefault(gen, {"error": f"{type(e).__name__}: {e}"[:300]})
                continue
            codegen_s.setdefault(gen, []).append(time.perf_counter() - t0)
            sol, wall = integrate(rhs)
            r = results.setdefault(gen, {"integrate_s": [], "nfev": sol.nfev})
            r["integrate_s"].append(wall)
            r["final"] = {
                "theta1": float(sol.y[0, -1]),
                "theta2": float(sol.y[1, -1]),
                "omega1": float(sol.y[2, -1]),
                "omega2": float(sol.y[3, -1]),
            }
            h = [energy(sol.y[:, k]) for k in range(sol.y.shape[1])]
            r["energy_drift"] = float(h[-1] - h[0])
        print(f"round: derive {derive_s[-1] * 1e3:.1f} ms", file=sys.stderr)
    out = {
        "machine": {
            "nproc": os.cpu_count(),
            "platform": platform.platform(),
            "python": platform.python_version(),
            "loadavg": os.getloadavg(),
            "pydy": pydy.__version__,
            "sympy": sympy.__version__,
            "scipy": scipy.__version__,
        },
        "case": {"constants m1 m2 l1 l2 g": CONSTANTS, "x0": X0, "span": [0, 20],
                 "method": "DOP853", "rtol": 1e-10, "atol": 1e-12, "samples": 1001},
        "derive_s_median": statistics.median(derive_s),
        "derive_s": derive_s,
    }
    for gen, r in results.items():
        times = codegen_s.get(gen)
        if times:
            r["codegen_s_median"] = statistics.median(times)
            r["integrate_s_median"] = statistics.median(r["integrate_s"])
            r["total_s_median"] = (
                out["derive_s_median"] + r["codegen_s_median"] + r["integrate_s_median"]
            )
        out[gen] = r
    if args.tethys_csv:
        ref = tethys_final(args.tethys_csv)
        out["tethys_final"] = ref
        for gen in results:
            fin = results[gen].get("final")
            if fin:
                out[gen]["max_abs_diff_vs_tethys"] = max(abs(fin[k] - ref[k]) for k in ref)
    json.dump(out, sys.stdout, indent=2)
    print()


if __name__ == "__main__":
    main()
