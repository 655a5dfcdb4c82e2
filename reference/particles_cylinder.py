#!/usr/bin/env python3
"""A second implementation of the particle schemes on the cylinder (studies/cylinder.toml),
written from their definitions, not from the Rust code: what the `verify` thresholds of `elpmp`,
`elpmp-current` and `sph` there hold the study's L_inf and L_2 to.

The cylinder's fluid is at rest, so its particles stay where they start: one per cell at the
cell centres of the periodic n x n x 3 box, a lattice of spacing Dx. Every particle sees the
same set of lattice offsets (a, b, c) Dx with r < 2h, h = 1.2 Dx, the particle itself excluded
(a thin periodic axis of three cells reaches a neighbour through two images, each counted), and
the temperature, uniform along z at the start, stays so. Each scheme is then a stencil over
those offsets on the n x n cells:

- ELPMP (Wenzel, Kaddoura & Garrick, Eq. 7-11; Cleary & Monaghan 1999): heat received by i from
  j, Q_ij = V_i V_j K_ij (T_i - T_j) F_ij (c_i + c_j)/2, K_ij = 4 k_i k_j / (k_i + k_j),
  F = (1/r) dW/dr of the M4 spline times c_n, zero for q = r / h < q_cut or q >= 2, V = Dx^3;
  T_i += dt sum_j Q_ij / (rho_i c_i V_i);
  - `elpmp`: c_n = 1.1, q_cut = 0.1, c_i = 1;
  - `elpmp-current`: c_n = 1, c_i = 3 / M_i with M_i = sum_j V_j (-F_ij) r_ij^2 (on the lattice
    the same at every particle and every step);
  - `elpmp-series`: `elpmp-current` with, for a pair of two phases, the series conductivity of
    the two particles' depths in their phases, each from its own-phase kernel fraction
    (reference/plane_fraction.py; on the lattice fixed for the run);
- plain SPH: V_i = 1 / sum_j W_ij (the particle itself included; textbook M4, no cut), F of the
  textbook kernel times r^2 / (r^2 + 0.01 h^2), c_i = 1.

Each particle has the phase at its position (inside where (x - L/2)^2 + (y - L/2)^2 < R^2) and
starts at that phase's temperature. The step is the study's: dt = factor Dx^2 / alpha_max
shortened to t1 / ceil(t1 / dt), the last output at round(t / dt) steps. The reference is the
study's: the FEM table at the last output, linear in r (reference/fv_cylinder.py reads it).
L_inf and L_2 (the root mean square over the particles) in % of the 1 K difference.

Two implementations of one scheme agree to round-off or not at all, so the thresholds allow
1e-6 % of the difference (1e-8 K).

Usage:
  python reference/particles_cylinder.py            # L_inf and L_2 at the last output
  python reference/particles_cylinder.py --toml     # the same as `[[variants.V.threshold]]` blocks
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import fv_cylinder  # noqa: E402
import plane_fraction  # noqa: E402
from particles_slab import grad, m4  # noqa: E402
import verify_toml  # noqa: E402

SCHEMES = ("elpmp", "elpmp-current", "elpmp-series", "sph")
VARIANTS = fv_cylinder.VARIANTS
CASE_FILE = fv_cylinder.CASE_FILE
TOL_PCT = verify_toml.TOL_PCT
METRICS = verify_toml.METRICS
H_FACTOR = 1.2
CELLS_Z = 3


def offsets(dx: float, h: float) -> list[tuple[int, int, float]]:
    """(a, b, r^2) of every lattice offset within 2h, the particle itself excluded; the offsets
    along z are all whole c (the periodic z axis of CELLS_Z cells: each image once)."""
    out = []
    reach = math.ceil(2.0 * h / dx)
    for a in range(-reach, reach + 1):
        for b in range(-reach, reach + 1):
            for c in range(-reach, reach + 1):
                if (a, b, c) == (0, 0, 0):
                    continue
                r2 = (a * dx) ** 2 + (b * dx) ** 2 + (c * dx) ** 2
                if r2 < 4.0 * h * h:
                    out.append((a, b, r2))
    return out


def run(g: fv_cylinder.Cylinder, n: int, scheme: str) -> dict:
    """L_inf and L_2 at the last output [% of the difference], with the step count."""
    if scheme not in SCHEMES:
        raise ValueError(f"unknown scheme {scheme}")
    dx = g.length / n
    h = H_FACTOR * dx
    rc, k, t = g.cells(n, "centre")  # the particles sit at the centres: the centre rule
    dt, _, steps = g.steps(n, rc, k)
    vol = dx**3
    offs = offsets(dx, h)
    sph = scheme == "sph"
    if sph:
        f = [float(grad(np.array(r2), h, 1.0, 0.0, 0.01)) for _, _, r2 in offs]
        w_sum = m4(np.zeros(1))[0] / (math.pi * h**3) + sum(
            float(m4(np.array(math.sqrt(r2) / h))) / (math.pi * h**3) for _, _, r2 in offs
        )
        v = 1.0 / w_sum
        c = 1.0
    else:
        cn = 1.1 if scheme == "elpmp" else 1.0
        f = [float(grad(np.array(r2), h, cn, 0.1, 0.0)) for _, _, r2 in offs]
        v = vol
        if scheme in ("elpmp-current", "elpmp-series"):
            m = sum(vol * (-float(grad(np.array(r2), h, 1.0, 0.1, 0.0))) * r2 for _, _, r2 in offs)
            c = 3.0 / m
        else:
            c = 1.0
    shifted = lambda field, a, b: np.roll(field, (-a, -b), axis=(0, 1))  # noqa: E731
    kij = [4.0 * k * shifted(k, a, b) / (k + shifted(k, a, b)) for a, b, _ in offs]
    if scheme == "elpmp-series":
        phase = rc == g.inside.rc
        w0 = m4(np.zeros(1))[0] / (math.pi * h**3)
        every = np.full(phase.shape, vol * w0)
        own = np.full(phase.shape, vol * w0)
        for a, b, r2 in offs:
            w = vol * float(m4(np.array(math.sqrt(r2) / h))) / (math.pi * h**3)
            every += w
            own += np.where(shifted(phase, a, b) == phase, w, 0.0)
        depth = plane_fraction.depth(own / every) * h
        kij = [
            np.where(
                shifted(phase, a, b) != phase,
                plane_fraction.series_conductivity(k, shifted(k, a, b), depth, shifted(depth, a, b)),
                kk,
            )
            for (a, b, _), kk in zip(offs, kij)
        ]
    coef = [v * v * kk * fi * c for kk, fi in zip(kij, f)]
    for _ in range(steps):
        heat = np.zeros_like(t)
        for (a, b, _), cf in zip(offs, coef):
            heat += cf * (t - np.roll(t, (-a, -b), axis=(0, 1)))
        t = t + dt * heat / (rc * vol)
    return {"steps": steps, **g.norms(t, steps * dt)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--toml", action="store_true")
    a = ap.parse_args(argv)
    for variant in VARIANTS:
        g = fv_cylinder.load(variant)
        for scheme in SCHEMES:
            for n in g.resolutions:
                r = run(g, n, scheme)
                if a.toml:
                    print(verify_toml.blocks(f"variants.{variant}.threshold", scheme, n, [(m, r[k]) for m, k in METRICS], "reference/particles_cylinder.py"))
                else:
                    print(f"cylinder:{variant} {scheme} N = {n}: {r['steps']} steps: L_inf = {r['linf_pct']:.12f} %,"
                          f" L_2 = {r['l2_pct']:.12f} %", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
