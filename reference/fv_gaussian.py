#!/usr/bin/env python3
"""A second implementation of the finite volumes' upwind, QUICK and van Leer steps on the Gaussian
(studies/gaussian.toml), written from the schemes' definitions, not from the Rust code: what
the `verify` thresholds of `upwind`, `quick` and `vanleer` there hold the study's L_inf to.

On the case's fields, uniform across y and z, the finite volumes reduce to the cells along x,
periodic, with u0 > 0:

    dT_i/dt = -u0 (q_{i+1/2} - q_{i-1/2})/dx + alpha (T_{i+1} - 2 T_i + T_{i-1})/dx^2,
    upwind: q_{i-1/2} = T_{i-1}  (Courant, Isaacson & Rees 1952),
    QUICK:  q_{i-1/2} = (-T_{i-2} + 5 T_{i-1} + 2 T_i)/6  (the cell-average form),
    van Leer: q_{i-1/2} = T_{i-1} + a b/(a + b) where a b > 0, else T_{i-1},
              a = T_{i-1} - T_{i-2}, b = T_i - T_{i-1}  (van Leer 1974),

the y-shear carrying nothing (T does not vary along y), advanced by the Shu-Osher SSP-RK3
(Shu & Osher 1988): s1 = T + d L T, s2 = 3/4 T + 1/4 (s1 + d L s1),
T' = 1/3 T + 2/3 (s2 + d L s2). The study starts from the exact field at the cell centres.

The step sizes are the study's, from the case file: dt from time.rule and time.factor, the last
output at round(t/dt) steps, and the substeps the fewest that keep each within the scheme's
stable step 1 / max_c (w sum of outflow |u_f| A / V + sum of k A / (dx rho c V)) over the 3D
cells, w = 1 (2 for van Leer); the y-shear v = (L - x)/L dx/dt counts there, and the
conduction of all six faces. The exact solution is that of the Rust side's reference, T0 + A (sigma/s)
sum_n exp(-(x - u0 t - x0 - n L)^2 / s^2), s^2 = sigma^2 + 4 alpha t, written here again.

Two implementations of one discrete scheme agree to round-off or not at all, so the thresholds
allow 1e-6 % of the amplitude (measured agreement: 2.1e-10 % or better, every committed value).

BQUICK is implemented here too (`--bquick`) but holds no threshold: its switch compares each
stage value with the bound less 4 eps max(|T|), and on these fields stage values fall exactly on
that line (300 K less 5 ulp) from the second step on, so which cells are switched can depend on
the order of the sums; the two implementations part (on `zero` at Nx = 90 between 6 and 7 s,
by 1.3e-4 % at 10 s).

Usage:
  python reference/fv_gaussian.py            # L_inf at the last output per variant, scheme, resolution
  python reference/fv_gaussian.py --toml     # the same as `[[variants.V.threshold]]` blocks
  python reference/fv_gaussian.py --bquick   # BQUICK's as well
"""

from __future__ import annotations

import argparse
import math
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import case_file  # noqa: E402
import verify_toml  # noqa: E402

CASE_FILE = HERE.parent / "studies" / "gaussian.toml"
VARIANTS = ("high", "zero")


@dataclass(frozen=True)
class Gaussian:
    length: float  # m
    u0: float  # m/s
    t0: float  # K
    amplitude: float  # K
    x0: float  # m
    sigma: float  # m (the setup's sigma times the length)
    alpha: float  # m^2/s
    rule: str
    factor: float
    output: float  # s, the last output
    resolutions: tuple[int, ...]

    def exact(self, x: np.ndarray, t: float) -> np.ndarray:
        """T0 + A (sigma/s) sum_n exp(-(x - u0 t - x0 - n L)^2 / s^2), s^2 = sigma^2 + 4 alpha t."""
        s = math.sqrt(self.sigma**2 + 4.0 * self.alpha * t)
        c = (self.x0 + self.u0 * t) % self.length
        d = x[None, :] - c - self.length * np.arange(-2, 3)[:, None]
        return self.t0 + self.amplitude * (self.sigma / s) * np.exp(-(d * d) / (s * s)).sum(axis=0)

    def steps(self, n: int, scheme: str = "upwind") -> tuple[float, int, int]:
        """(dt [s], substeps, case steps to the last output) at n cells along x; van Leer's
        stable step counts the advective rate twice (its limiter's weights reach twice
        upwind's, Harten 1983)."""
        dx = self.length / n
        dt = self.factor * dx * dx / self.alpha if self.rule == "diffusive" else self.factor * dx / abs(self.u0)
        steps = max(1, round(self.output / dt))
        v_max = (self.length - 0.5 * dx) / self.length * dx / dt  # the shear at the first cells
        twice = 2.0 if scheme == "vanleer" else 1.0
        rate = twice * (abs(self.u0) + v_max) / dx + 6.0 * self.alpha / (dx * dx)
        stable = 1.0 / rate
        sub = max(1, math.ceil(dt / stable * (1.0 - 1e-12)))
        return dt, sub, steps


def load(variant: str, path: Path = CASE_FILE) -> Gaussian:
    d = case_file.resolve(case_file.load(path), variant)
    s, m = d["setup"], d["materials"][d["setup"]["fluid"]]
    if not float(s["u0"]) > 0.0:
        raise ValueError(f"{path}: setup.u0 = {s['u0']}: the faces here are upwinded for u0 > 0")
    return Gaussian(
        length=float(s["length"]),
        u0=float(s["u0"]),
        t0=float(s["t0"]),
        amplitude=float(s["amplitude"]),
        x0=float(s["x0"]),
        sigma=float(s["sigma"]) * float(s["length"]),
        alpha=float(m["k"]) / (float(m["rho"]) * float(m["c"])),
        rule=str(d["time"]["rule"]),
        factor=float(d["time"]["factor"]),
        output=float(d["time"]["outputs"][-1]),
        resolutions=tuple(int(r) for r in d["study"]["resolutions"]),
    )


SCHEMES = ("upwind", "quick", "vanleer")  # the verify thresholds; BQUICK is not among them (main)


def operator(g: Gaussian, n: int, scheme: str):
    dx = g.length / n
    a, b = g.u0 / dx, g.alpha / (dx * dx)

    def L(T):
        Tm, Tp = np.roll(T, 1), np.roll(T, -1)
        if scheme == "upwind":
            q = Tm  # face i-1/2
        elif scheme == "quick":
            q = (-np.roll(T, 2) + 5.0 * Tm + 2.0 * T) / 6.0
        else:  # van Leer: q_U + a b/(a + b) where a b > 0, a = q_U - q_UU, b = q_D - q_U
            a_, b_ = Tm - np.roll(T, 2), T - Tm
            p = a_ * b_
            q = Tm + np.where(p > 0.0, p / np.where(p > 0.0, a_ + b_, 1.0), 0.0)
        return -a * (np.roll(q, -1) - q) + b * (Tp - 2.0 * T + Tm)

    return L


def rk3(L, T: np.ndarray, d: float) -> np.ndarray:
    s1 = T + d * L(T)
    s2 = 0.75 * T + 0.25 * (s1 + d * L(s1))
    return T / 3.0 + (2.0 / 3.0) * (s2 + d * L(s2))


def bquick_rk3(g: Gaussian, n: int, T: np.ndarray, d: float) -> np.ndarray:
    """One SSP-RK3 step of BQUICK (Herrmann, Blanquart & Raman 2006): each stage with QUICK
    faces; every cell whose stage value leaves [t0, t0 + A] by more than 4 eps max(|T_min|,
    |T_max|, T_max - T_min) has both its faces switched to upwind and the stage is computed
    again, until no cell is flagged; every stage starts from QUICK on all faces."""
    dx = g.length / n
    a, b = g.u0 / dx, g.alpha / (dx * dx)
    lo, hi = min(g.t0, g.t0 + g.amplitude), max(g.t0, g.t0 + g.amplitude)
    tol = 4.0 * np.finfo(float).eps * max(abs(lo), abs(hi), hi - lo)

    def stage(t0, ts, alpha, beta):
        up = np.zeros(n, dtype=bool)  # face i - 1/2 upwind
        Tm, Tp = np.roll(ts, 1), np.roll(ts, -1)
        quick = (-np.roll(ts, 2) + 5.0 * Tm + 2.0 * ts) / 6.0
        while True:
            q = np.where(up, Tm, quick)
            v = alpha * t0 + beta * (ts + d * (-a * (np.roll(q, -1) - q) + b * (Tp - 2.0 * ts + Tm)))
            bad = np.flatnonzero((v < lo - tol) | (v > hi + tol))
            faces = np.unique(np.concatenate([bad, (bad + 1) % n]))
            faces = faces[~up[faces]]
            if len(faces) == 0:
                return v
            up[faces] = True

    s1 = stage(T, T, 0.0, 1.0)
    s2 = stage(T, s1, 0.75, 0.25)
    return stage(T, s2, 1.0 / 3.0, 2.0 / 3.0)


def linf(g: Gaussian, n: int, scheme: str) -> dict:
    """L_inf at the last output [% of the amplitude], with the step sizes."""
    dt, sub, steps = g.steps(n, scheme)
    d = dt / sub
    x = (np.arange(n) + 0.5) * g.length / n
    T = g.exact(x, 0.0)
    if scheme == "bquick":
        for _ in range(steps * sub):
            T = bquick_rk3(g, n, T, d)
    else:
        L = operator(g, n, scheme)
        for _ in range(steps * sub):
            T = rk3(L, T, d)
    err = float(np.max(np.abs(T - g.exact(x, steps * dt))))
    return {"dt": dt, "substeps": sub, "steps": steps, "linf_pct": 100.0 * err / g.amplitude}


TOL_PCT = verify_toml.TOL_PCT


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--toml", action="store_true")
    ap.add_argument("--bquick", action="store_true",
                    help="BQUICK as well (no threshold: its switch flags cells at one ulp from the bound)")
    a = ap.parse_args(argv)
    for v in VARIANTS:
        g = load(v)
        for scheme in SCHEMES + (("bquick",) if a.bquick and not a.toml else ()):
            for n in g.resolutions:
                r = linf(g, n, scheme)
                if a.toml:
                    print(verify_toml.blocks(f"variants.{v}.threshold", scheme, n, [("linf_final_pct", r["linf_pct"])], "reference/fv_gaussian.py"))
                else:
                    print(f"gaussian:{v} {scheme} Nx = {n}: dt = {r['dt']:.6e} s, {r['substeps']} substeps,"
                          f" {r['steps']} steps: L_inf = {r['linf_pct']:.12f} %")
    return 0


if __name__ == "__main__":
    sys.exit(main())
