#!/usr/bin/env python3
"""A second implementation of the finite volumes on the slab (studies/slab.toml), written from the
schemes' definitions, not from the Rust code: what the `verify` thresholds of `upwind`, `quick`
and `bquick` there hold the study's L_inf and L_2 to.

The shear v(x) runs along y and the field is uniform along y and z, so the two y faces of a cell
carry the same flux and nothing is advected: upwind, QUICK and BQUICK are one scheme here, the
conduction of a row of cells along x between adiabatic walls, each cell of the phase at its
centre (the interface x_i lies on a face at every resolution the study runs),

    (rho c)_i dT_i/dt = [k_{i+1/2} (T_{i+1} - T_i) - k_{i-1/2} (T_i - T_{i-1})] / dx^2,
    k_f = 2 k_L k_R / (k_L + k_R), no flux through the two wall faces,

advanced by the Shu-Osher SSP-RK3 (Shu & Osher 1988) from the two phases' temperatures.

The step sizes are the study's: dt = factor dx^2 / alpha_max, each output at round(t / dt)
steps, and the fewest equal substeps that keep each within the stable step 1 / max_c s_c over
the 3D cells, s_c = |v| A / V through the cell's outflow face in y plus sum k_f A / (dx (rho c) V)
over its faces that are not walls (the y and z faces between cells of one phase: k_f = k);
v = (2 x_i - x)/(2 x_i) dx/dt at the cell centre (Eq. 13 of the paper).

The reference is the study's: the analytic solution of two semi-infinite media with the images
of both walls at the time reached, n dt (reference/slab_case.py, the formula of
src/cases/slab.rs). L_inf and L_2 (the root mean square over the cells) of T - T_exact in % of
the 1 K difference.

Two implementations of one discrete scheme agree to round-off or not at all, so the thresholds
allow 1e-6 % of the difference (1e-8 K).

Usage:
  python reference/fv_slab.py            # L_inf and L_2 at the last output
  python reference/fv_slab.py --toml     # the same as `[[threshold]]` blocks
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import case_file  # noqa: E402
import slab_case  # noqa: E402
import verify_toml  # noqa: E402

SCHEMES = ("bquick", "quick", "upwind")
TOL_PCT = verify_toml.TOL_PCT
METRICS = verify_toml.METRICS


def steps(slab: slab_case.Slab, n: int, shear: bool, rc: np.ndarray, k: np.ndarray) -> tuple[float, int, int]:
    """(dt [s], substeps, case steps to the last output) at n cells along x."""
    dx = slab.dx(n)
    dt = slab.dt(n)
    last = slab.output_steps(n)[-1]
    x = (np.arange(n) + 0.5) * dx
    v = np.abs((2.0 * slab.x_i - x) / (2.0 * slab.x_i) * dx / dt) if shear else np.zeros(n)
    kx = face_k(k[:-1], k[1:])
    conduction = 4.0 * k  # the y and z faces
    conduction[1:] += kx
    conduction[:-1] += kx
    s = v / dx + conduction / (dx * dx * rc)
    stable = 1.0 / float(np.max(s))
    sub = max(1, math.ceil(dt / stable * (1.0 - 1e-12)))
    return dt, sub, last


def face_k(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The harmonic mean 2 a b / (a + b) (the two half cells in series)."""
    return 2.0 * a * b / (a + b)


def run(slab: slab_case.Slab, n: int, shear: bool) -> dict:
    """L_inf and L_2 at the last output [% of the difference], with the step sizes."""
    dx = slab.dx(n)
    x = slab.particle_x(n)
    gas = x < slab.x_i
    rc = np.where(gas, slab.gas.rho * slab.gas.c, slab.liquid.rho * slab.liquid.c)
    k = np.where(gas, slab.gas.k, slab.liquid.k)
    t = np.where(gas, slab.t_gas, slab.t_liquid)
    dt, sub, last = steps(slab, n, shear, rc, k)
    kx = face_k(k[:-1], k[1:])

    def rate(T):
        flux = kx * (T[1:] - T[:-1])  # into cell i from i + 1, through face i + 1/2
        out = np.zeros_like(T)
        out[:-1] += flux
        out[1:] -= flux
        return out / (dx * dx * rc)

    d = dt / sub
    for _ in range(last * sub):
        s1 = t + d * rate(t)
        s2 = 0.75 * t + 0.25 * (s1 + d * rate(s1))
        t = t / 3.0 + (2.0 / 3.0) * (s2 + d * rate(s2))
    err = np.abs(t - slab.exact(x, last * dt))
    delta = abs(slab.t_liquid - slab.t_gas)
    return {
        "dt": dt,
        "substeps": sub,
        "steps": last,
        **verify_toml.norms(err, delta),
    }


def shear_of(path: Path = slab_case.CASE_FILE) -> bool:
    return bool(case_file.load(path)["setup"].get("shear", False))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--toml", action="store_true")
    a = ap.parse_args(argv)
    slab, shear = slab_case.load(), shear_of()
    for scheme in SCHEMES:
        for n in slab.resolutions:
            r = run(slab, n, shear)
            if a.toml:
                print(verify_toml.blocks("threshold", scheme, n, [(m, r[k]) for m, k in METRICS], "reference/fv_slab.py"))
            else:
                print(f"slab {scheme} Nx = {n}: dt = {r['dt']:.6e} s, {r['substeps']} substeps, {r['steps']} steps:"
                      f" L_inf = {r['linf_pct']:.12f} %, L_2 = {r['l2_pct']:.12f} %")
    return 0


if __name__ == "__main__":
    sys.exit(main())
