#!/usr/bin/env python3
"""A second implementation of the particle schemes on the Gaussian (studies/gaussian.toml,
variant `high`), written from their definitions, not from the Rust code: what the `verify`
thresholds of `elpmp-ubar`, `elpmp`, `elpmp-current` and `sph` there hold the study's L_inf and
L_2 to.

The particles start one per cell at the cell centres of the periodic n x 3 x 3 tube. The flow
is u0 along x plus the shear v(x) along y, uniform along y and z, so every particle of a column
(one x) moves alike: the columns all advance by u0 dt along x and each by its own shift along y,
and the arrangement stays a stack of rigidly translated columns, Dx apart along x; the
temperature, uniform along y and z at the start, stays so. A particle of column i sees the
images of column i + d (periodic in x) at (d Dx, sigma + l Dx, m Dx) for all whole l, m, sigma
the two columns' relative shift along y. The motion is the explicit midpoint rule on the
interpolated face velocities: u0, and v linear between its faces' nodes at the cell centres'
x, v = (L - x)/L Dx/dt there (the face values, periodic, so across x = L the interpolation runs
between the last node and the first).

The schemes are those of reference/particles_slab.py (Cleary-Monaghan exchange, M4 kernel;
`elpmp`: c_n = 1.1 and the cut at q = 0.1; `elpmp-current`: c_i = 3 / M_i recomputed on the moved
arrangement; `sph`: number-density volumes, the textbook kernel with eta^2 = 0.01 h^2), here
with one fluid (K = 2 k). `elpmp` runs with the residual-velocity closure, which pushes only where
|phi - phi_0| exceeds its tolerance 0.03; on these columns phi stays near its lattice value
(the study's largest |phi - 1| is 1.4e-3), so `elpmp` moves as `elpmp-ubar` does and this
script takes no push; a push would show as a disagreement.

dt = factor Dx^2 / alpha, the last output at round(t / dt) steps; the reference is the Gaussian
at n dt with its periodic images (reference/fv_gaussian.py). L_inf and L_2 (the root mean
square over the particles) in % of the 50 K amplitude.

Two implementations of one scheme agree to round-off or not at all, so the thresholds allow
1e-6 % of the amplitude.

Usage:
  python reference/particles_gaussian.py            # L_inf and L_2 at the last output
  python reference/particles_gaussian.py --toml     # the same as `[[variants.high.threshold]]` blocks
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
import fv_gaussian  # noqa: E402
from particles_slab import grad, m4  # noqa: E402
import verify_toml  # noqa: E402

VARIANT = "high"
SCHEMES = ("elpmp-ubar", "elpmp", "elpmp-current", "sph")
CASE_FILE = fv_gaussian.CASE_FILE
TOL_PCT = verify_toml.TOL_PCT
METRICS = verify_toml.METRICS
H_FACTOR = 1.2


def run(g: fv_gaussian.Gaussian, n: int, scheme: str, shear: bool) -> dict:
    """L_inf and L_2 at the last output [% of the amplitude], with the step count."""
    if scheme not in SCHEMES:
        raise ValueError(f"unknown scheme {scheme}")
    dx = g.length / n
    h = H_FACTOR * dx
    vol = dx**3
    dt, _, steps = g.steps(n)
    centre = (np.arange(n) + 0.5) * dx
    x = centre.copy()  # the columns' x [m]
    s = np.zeros(n)  # the columns' shifts along y [m]
    t = g.exact(centre, 0.0)
    v_face = (g.length - centre) / g.length * dx / dt if shear else np.zeros(n)

    def v_at(p: np.ndarray) -> np.ndarray:
        q = p / dx - 0.5
        i0 = np.floor(q)
        w = q - i0
        i0 = i0.astype(int) % n
        return (1.0 - w) * v_face[i0] + w * v_face[(i0 + 1) % n]

    sph = scheme == "sph"
    cn_kernel, q_cut, eta2 = (1.0, 0.0, 0.01) if sph else ((1.1, 0.1, 0.0) if scheme in ("elpmp", "elpmp-ubar") else (1.0, 0.1, 0.0))
    kij = 2.0 * float(case_file.resolve(case_file.load(CASE_FILE), VARIANT)["materials"]["fluid"]["k"])
    rc = g.alpha and (kij / 2.0) / g.alpha  # rho c = k / alpha
    ls = np.arange(-4, 5)
    ms = np.arange(-3, 4)
    i = np.arange(n)

    def pairs():
        out = []
        for d in range(-2, 3):
            jj = (i + d) % n
            sigma = (s[jj] - s) % dx if d != 0 else np.zeros(n)
            dy = sigma[:, None, None] + ls[None, :, None] * dx
            r2 = (d * dx) ** 2 + dy * dy + (ms[None, None, :] * dx) ** 2
            inside = r2 < 4.0 * h * h
            if d == 0:
                inside &= r2 > 0.0
            out.append((jj, np.where(inside, r2, np.inf)))
        return out

    for _ in range(steps):
        vm = v_at((x + 0.5 * dt * g.u0) % g.length)
        x = (x + dt * g.u0) % g.length
        s = (s + dt * vm) % (3.0 * dx)
        pr = pairs()
        c = np.ones(n)
        if scheme == "elpmp-current":
            m = sum((vol * (-grad(r2, h, 1.0, q_cut, 0.0)) * np.where(np.isfinite(r2), r2, 0.0)).sum(axis=(1, 2)) for _, r2 in pr)
            c = 3.0 / m
        if sph:
            w = np.full(n, m4(np.zeros(1))[0] / (math.pi * h**3))
            for _, r2 in pr:
                q = np.sqrt(np.where(np.isfinite(r2), r2, 4.0 * h * h)) / h
                w += (m4(q) / (math.pi * h**3)).sum(axis=(1, 2))
            vv = 1.0 / w
        else:
            vv = np.full(n, vol)
        heat = np.zeros(n)
        for jj, r2 in pr:
            f = grad(r2, h, cn_kernel, q_cut, eta2).sum(axis=(1, 2))
            heat += vv * vv[jj] * kij * f * 0.5 * (c + c[jj]) * (t - t[jj])
        t = t + dt * heat / (rc * vol)
    err = np.abs(t - g.exact(x, steps * dt))
    return {
        "steps": steps,
        **verify_toml.norms(err, g.amplitude),
    }


def shear_of() -> bool:
    return bool(case_file.resolve(case_file.load(CASE_FILE), VARIANT)["setup"].get("shear", False))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--toml", action="store_true")
    ap.add_argument("--resolutions", default=None, help="comma-separated Nx (default: the case file's)")
    a = ap.parse_args(argv)
    g = fv_gaussian.load(VARIANT)
    res = [int(r) for r in a.resolutions.split(",")] if a.resolutions else g.resolutions
    for scheme in SCHEMES:
        for n in res:
            r = run(g, n, scheme, shear_of())
            if a.toml:
                print(verify_toml.blocks(f"variants.{VARIANT}.threshold", scheme, n, [(m, r[k]) for m, k in METRICS], "reference/particles_gaussian.py"))
            else:
                print(f"gaussian:{VARIANT} {scheme} Nx = {n}: {r['steps']} steps: L_inf = {r['linf_pct']:.12f} %,"
                      f" L_2 = {r['l2_pct']:.12f} %", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
