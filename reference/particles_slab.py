#!/usr/bin/env python3
"""A second implementation of the particle schemes on the slab (studies/slab.toml), written from
their definitions, not from the Rust code: what the `verify` thresholds of `elpmp`,
`elpmp-computed`, `elpmp-current` and `sph` there hold the study's L_inf and L_2 to.

The slab's particles start one per cell at the cell centres, and the shear v(x) (Eq. 13 of the
paper) is uniform along y and z, so every particle of one column (one x) moves by the same
shift s_i along y and the arrangement stays a stack of rigidly translated columns; the
temperature, uniform along y and z at the start, stays so. A particle of column i then sees the
images of column i + d (|d| <= 2) at

    dx = d Dx,   dy = sigma_{i,d} + l Dx,   dz = m Dx,   l, m whole numbers,

with sigma_{i,d} = s_{i+d} - s_i (the spacing is Dx along every axis: Ny = Nx L_y / L_x, three
cells along z), each image once (the columns are periodic along y and z). Past the adiabatic
walls at x = 0 and x = L_x, column i + d is the mirror image of the real column -1 - (i + d)
(or 2 Nx - 1 - (i + d)), with its shift, temperature and phase (mirror images of the particles,
docs/paper-notes.md §13; a column's own image included). So each scheme is a sum over those
offsets per column:

- ELPMP (Wenzel, Kaddoura & Garrick, Eq. 7-11; Cleary & Monaghan 1999): heat received by i from
  j, Q_ij = V_i V_j K_ij (T_i - T_j) F_ij (c_i + c_j)/2, K_ij = 4 k_i k_j / (k_i + k_j),
  F = (1/r) dW/dr of the M4 spline times c_n, zero for q = r / h < q_cut or q >= 2, V = Dx^3,
  h = 1.2 Dx; T_i += dt sum_j Q_ij / (rho_i c_i V_i) after the particles have moved by dt v;
  - `elpmp`: c_n = 1.1, q_cut = 0.1, c_i = 1;
  - `elpmp-computed`: c_n = 1, c_i = 3 / M_i with M_i = sum_j V_j (-F_ij) r_ij^2 on the
    starting lattice;
  - `elpmp-current`: the same c_i recomputed on the moved arrangement before every step;
  - `elpmp-series`: `elpmp-current` with, for a pair of two phases, the series conductivity
    of the two particles' depths in their phases, each from its own-phase kernel fraction on
    the moved arrangement (reference/plane_fraction.py);
- plain SPH: V_i = 1 / sum_j W_ij (the particle itself included; textbook M4, no cut), F of the
  textbook kernel times r^2 / (r^2 + 0.01 h^2), c_i = 1, the volumes summed on the moved
  arrangement before every step.

Particles move first (explicit midpoint on a velocity that does not vary along the path: by
dt v(x_i), v on the y faces at the cell centres' x, v = (L_x - x)/L_x Dx/dt), then the diffusion
takes one explicit step on the old temperatures. dt = factor Dx^2 / alpha_max, the last output
at round(t / dt) steps (reference/slab_case.py); the reference is the analytic solution at that
n dt. L_inf and L_2 (the root mean square over the particles) in % of the 1 K difference.

Two implementations of one scheme agree to round-off or not at all, so the thresholds allow
1e-6 % of the difference (1e-8 K).

Usage:
  python reference/particles_slab.py            # L_inf and L_2 at the last output
  python reference/particles_slab.py --toml     # the same as `[[threshold]]` blocks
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
import plane_fraction  # noqa: E402
import slab_case  # noqa: E402
import verify_toml  # noqa: E402

SCHEMES = ("elpmp", "elpmp-computed", "elpmp-current", "elpmp-series", "sph")
TOL_PCT = verify_toml.TOL_PCT
METRICS = verify_toml.METRICS
H_FACTOR = 1.2


def m4(q: np.ndarray) -> np.ndarray:
    """pi h^3 W: the M4 spline's shape, 1/4 (2-q)^3 - (1-q)^3 below 1, 1/4 (2-q)^3 below 2."""
    a = np.clip(2.0 - q, 0.0, None)
    b = np.clip(1.0 - q, 0.0, None)
    return 0.25 * a**3 - b**3


def m4_grad_over_r(q: np.ndarray) -> np.ndarray:
    """pi h^5 (1/r) dW/dr: -3 + 9/4 q below 1, -3/4 (2-q)^2 / q below 2, zero beyond."""
    inner = -3.0 + 2.25 * q
    a = np.clip(2.0 - q, 0.0, None)
    outer = -0.75 * a * a / np.where(q > 0.0, q, 1.0)
    return np.where(q < 1.0, inner, np.where(q < 2.0, outer, 0.0))


class Columns:
    """The slab's particles as columns along x: offsets (d, l, m) of every image within 2h."""

    def __init__(self, slab: slab_case.Slab, n: int):
        self.n = n
        self.dx = slab.dx(n)
        self.h = H_FACTOR * self.dx
        self.ly = float(case_file.load(slab_case.CASE_FILE)["setup"]["length_y"])
        ny = self.ly / self.dx
        if abs(ny - round(ny)) > 1e-9 * ny:
            raise ValueError(f"length_y / dx = {ny} is not whole: the columns' particles are not Dx apart in y")
        self.x = slab.particle_x(n)
        self.s = np.zeros(n)  # the columns' shifts along y [m]

    def pairs(self):
        """For each offset d (-2..2) of every column i, the column j it sees there (past a wall,
        the real column whose mirror image it is) and the squared distances of every image
        within 2h, the particle itself excluded: a list of (i, j, r2), r2 an array per i."""
        out = []
        sup2 = (2.0 * self.h) ** 2
        i = np.arange(self.n)
        ls = np.arange(-4, 5)
        ms = np.arange(-3, 4)
        for d in range(-2, 3):
            # the column d cells away, or past a wall the mirror image of a real one
            jj = i + d
            jj = np.where(jj < 0, -1 - jj, np.where(jj >= self.n, 2 * self.n - 1 - jj, jj))
            sigma = (self.s[jj] - self.s[i]) % self.dx if d != 0 else np.zeros(self.n)
            dy = sigma[:, None, None] + ls[None, :, None] * self.dx
            dz = ms[None, None, :] * self.dx
            r2 = (d * self.dx) ** 2 + dy * dy + dz * dz
            inside = r2 < sup2
            if d == 0:
                inside &= r2 > 0.0
            out.append((i, jj, np.where(inside, r2, np.inf)))
        return out


def grad(r2: np.ndarray, h: float, cn: float, q_cut: float, eta2: float) -> np.ndarray:
    """F = (1/r) dW/dr [1/m^5]: c_n times the M4's, zero below q_cut and beyond 2h, times
    r^2 / (r^2 + eta2 h^2) where eta2 > 0."""
    q = np.sqrt(np.where(np.isfinite(r2), r2, 4.0 * h * h)) / h
    f = cn * m4_grad_over_r(q) / (math.pi * h**5)
    f = np.where((q >= q_cut) & np.isfinite(r2), f, 0.0)
    if eta2 > 0.0:
        f = f * np.where(np.isfinite(r2), r2 / (np.where(np.isfinite(r2), r2, 0.0) + eta2 * h * h), 0.0)
    return f


def run(slab: slab_case.Slab, n: int, scheme: str, shear: bool) -> dict:
    """L_inf and L_2 at the last output [% of the difference], with the step count."""
    if scheme not in SCHEMES:
        raise ValueError(f"unknown scheme {scheme}")
    col = Columns(slab, n)
    dx, h = col.dx, col.h
    gas = col.x < slab.x_i
    rc = np.where(gas, slab.gas.rho * slab.gas.c, slab.liquid.rho * slab.liquid.c)
    k = np.where(gas, slab.gas.k, slab.liquid.k)
    t = np.where(gas, slab.t_gas, slab.t_liquid)
    dt = slab.dt(n)
    last = slab.output_steps(n)[-1]
    x_m = 0.5 * slab.length
    v = (2.0 * x_m - col.x) / (2.0 * x_m) * dx / dt if shear else np.zeros(n)
    vol = dx**3
    sph = scheme == "sph"
    cn_kernel, q_cut, eta2 = (1.0, 0.0, 0.01) if sph else ((1.1, 0.1, 0.0) if scheme == "elpmp" else (1.0, 0.1, 0.0))

    def second_moments(pairs):
        m = np.zeros(n)
        for ii, _, r2 in pairs:
            f = grad(r2, h, 1.0, q_cut, 0.0)
            m[ii] += (vol * (-f) * np.where(np.isfinite(r2), r2, 0.0)).sum(axis=(1, 2))
        return 3.0 / m

    def depths(pairs):
        """Each column's depth in its phase [m] from its own-phase fraction (textbook M4, V = Dx^3,
        the particle itself included)."""
        own0 = vol * m4(np.zeros(1))[0] / (math.pi * h**3)
        every, own = np.full(n, own0), np.full(n, own0)
        for ii, jj, r2 in pairs:
            q = np.sqrt(np.where(np.isfinite(r2), r2, 4.0 * h * h)) / h
            w = (vol * m4(q) / (math.pi * h**3)).sum(axis=(1, 2))
            every[ii] += w
            own[ii] += np.where(gas[ii] == gas[jj], w, 0.0)
        return plane_fraction.depth(own / every) * h

    def volumes(pairs):
        s = np.full(n, m4(np.zeros(1))[0] / (math.pi * h**3))  # the particle itself
        for ii, _, r2 in pairs:
            q = np.sqrt(np.where(np.isfinite(r2), r2, 4.0 * h * h)) / h
            s[ii] += (m4(q) / (math.pi * h**3)).sum(axis=(1, 2))
        return 1.0 / s

    c = np.ones(n)
    if scheme == "elpmp-computed":
        c = second_moments(col.pairs())
    for _ in range(last):
        col.s = (col.s + dt * v) % col.ly
        pairs = col.pairs()
        if scheme in ("elpmp-current", "elpmp-series"):
            c = second_moments(pairs)
        depth = depths(pairs) if scheme == "elpmp-series" else None
        vv = volumes(pairs) if sph else np.full(n, vol)
        heat = np.zeros(n)
        for ii, jj, r2 in pairs:
            f = grad(r2, h, cn_kernel, q_cut, eta2).sum(axis=(1, 2))
            kij = 4.0 * k[ii] * k[jj] / (k[ii] + k[jj])
            if depth is not None:
                cross = gas[ii] != gas[jj]
                kij = np.where(cross, plane_fraction.series_conductivity(k[ii], k[jj], depth[ii], depth[jj]), kij)
            heat[ii] += vv[ii] * vv[jj] * kij * f * 0.5 * (c[ii] + c[jj]) * (t[ii] - t[jj])
        t = t + dt * heat / (rc * vol)
    err = np.abs(t - slab.exact(col.x, last * dt))
    delta = abs(slab.t_liquid - slab.t_gas)
    return {
        "steps": last,
        **verify_toml.norms(err, delta),
    }


def shear_of() -> bool:
    return bool(case_file.load(slab_case.CASE_FILE)["setup"].get("shear", False))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--toml", action="store_true")
    ap.add_argument("--resolutions", default=None, help="comma-separated Nx (default: the case file's)")
    a = ap.parse_args(argv)
    slab, shear = slab_case.load(), shear_of()
    res = [int(r) for r in a.resolutions.split(",")] if a.resolutions else slab.resolutions
    for scheme in SCHEMES:
        for n in res:
            r = run(slab, n, scheme, shear)
            if a.toml:
                print(verify_toml.blocks("threshold", scheme, n, [(m, r[k]) for m, k in METRICS], "reference/particles_slab.py"))
            else:
                print(f"slab {scheme} Nx = {n}: {r['steps']} steps: L_inf = {r['linf_pct']:.12f} %,"
                      f" L_2 = {r['l2_pct']:.12f} %", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
