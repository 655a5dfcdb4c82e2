#!/usr/bin/env python3
"""A second implementation of the finite volumes on the cylinder (studies/cylinder.toml), written
from the schemes' definitions, not from the Rust code: what the `verify` thresholds of `upwind`,
`bquick` and `bquick-fractions` there hold the study's L_inf and L_2 to.

The fluid is at rest, so every face reconstruction carries nothing and upwind, QUICK, BQUICK and
van Leer are one scheme: conduction between cells, each cell with its own (rho c)_c and k_c,

    (rho c)_c dT_c/dt = sum_nb k_f (T_nb - T_c) / dx^2,   k_f = 2 k_c k_nb / (k_c + k_nb)

over the four faces in x and y (the box is periodic; the field is uniform along z, so the two
z faces carry nothing), advanced by the Shu-Osher SSP-RK3 (Shu & Osher 1988). BQUICK's switch
changes faces only where a stage value leaves the bounds, and a conduction stage under the
stable step is a convex combination of bounded values, so it never acts here.

The cells' properties:
- the phase at the centre (`upwind`, `bquick`): a cell is of the inside phase where
  (x - L/2)^2 + (y - L/2)^2 < R^2 at its centre ((i + 1/2) dx, (j + 1/2) dx), and starts at
  that phase's temperature;
- the phase fractions (`bquick-fractions`): 8 x 8 x 8 samples at the centres of a subdivision
  of the cell; (rho c)_c = sum_p f_p (rho c)_p, k_c = 1 / sum_p (f_p / k_p) (the phases in
  series), T_c(0) = sum_s (rho c)_s T_s / sum_s (rho c)_s.

The step sizes are the study's, from the case file: dt = factor dx^2 / alpha_max
(alpha_max = the larger k / (rho c) of the two materials), shortened to t1 / ceil(t1 / dt) so
that the first output t1 is reached exactly; the last output after round(t / dt) steps; and
the fewest equal substeps that keep each within the stable step 1 / max_c s_c,
s_c = sum over the six faces of k_f / (dx^2 (rho c)_c).

The reference is the study's: the FEM table (reference/data/cylinder_fem.csv) at the last
output, linear in r between its rows. L_inf and L_2 (the root mean square over the cells) of
T - T_FEM, in % of the 1 K difference.

Two implementations of one discrete scheme agree to round-off or not at all, so the thresholds
allow 1e-6 % of the difference (1e-8 K).

Usage:
  python reference/fv_cylinder.py            # L_inf and L_2 at the last output
  python reference/fv_cylinder.py --toml     # the same as `[[variants.V.threshold]]` blocks
"""

from __future__ import annotations

import argparse
import csv
import math
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import case_file  # noqa: E402
import verify_toml  # noqa: E402

CASE_FILE = HERE.parent / "studies" / "cylinder.toml"
VARIANTS = ("water-in-air", "air-in-water")
# the scheme labels of the case file that this script computes, and how each takes its cells
SCHEMES = {"upwind": "centre", "bquick": "centre", "bquick-fractions": "fractions"}
SUBSAMPLES = 8
TOL_PCT = verify_toml.TOL_PCT


@dataclass(frozen=True)
class Material:
    rho: float  # kg/m^3
    k: float  # W/(m K)
    c: float  # J/(kg K)

    @property
    def rc(self) -> float:
        return self.rho * self.c


@dataclass(frozen=True)
class Cylinder:
    length: float  # m
    radius: float  # m
    inside: Material
    outside: Material
    t_in: float  # K
    t_out: float  # K
    factor: float
    outputs: tuple[float, ...]  # s
    resolutions: tuple[int, ...]
    fem: Path
    reference_variant: str

    def inside_at(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        c = 0.5 * self.length
        return (x - c) * (x - c) + (y - c) * (y - c) < self.radius * self.radius

    def cells(self, n: int, how: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """((rho c)_c, k_c, T_c(0)) on the n x n cells, indexed [i, j]."""
        dx = self.length / n
        centre = (np.arange(n) + 0.5) * dx
        if how == "centre":
            x, y = np.meshgrid(centre, centre, indexing="ij")
            inside = self.inside_at(x, y)
            rc = np.where(inside, self.inside.rc, self.outside.rc)
            k = np.where(inside, self.inside.k, self.outside.k)
            t = np.where(inside, self.t_in, self.t_out)
            return rc, k, t
        # the sample offsets of one cell along an axis; z does not matter (uniform)
        off = ((np.arange(SUBSAMPLES) + 0.5) / SUBSAMPLES - 0.5) * dx
        xs = centre[:, None] + off[None, :]  # [i, a]
        inside = self.inside_at(xs[:, None, :, None], xs[None, :, None, :])  # [i, j, a, b]
        f_in = inside.sum(axis=(2, 3)) / float(SUBSAMPLES * SUBSAMPLES)
        f_out = 1.0 - f_in
        rc = f_in * self.inside.rc + f_out * self.outside.rc
        k = 1.0 / (f_in / self.inside.k + f_out / self.outside.k)
        heat = np.where(inside, self.inside.rc * self.t_in, self.outside.rc * self.t_out).sum(axis=(2, 3))
        cap = np.where(inside, self.inside.rc, self.outside.rc).sum(axis=(2, 3))
        return rc, k, heat / cap

    def steps(self, n: int, rc: np.ndarray, k: np.ndarray) -> tuple[float, int, int]:
        """(dt [s], substeps, case steps to the last output) at n cells a side."""
        dx = self.length / n
        alpha = max(m.k / m.rc for m in (self.inside, self.outside))
        dt = self.factor * dx * dx / alpha
        t1 = self.outputs[0]
        dt = t1 / math.ceil(t1 / dt)
        steps = round(self.outputs[-1] / dt)
        faces = sum(face_k(k, np.roll(k, s, axis=a)) for a in (0, 1) for s in (1, -1)) + 2.0 * k
        stable = 1.0 / float(np.max(faces / (dx * dx * rc)))
        sub = max(1, math.ceil(dt / stable * (1.0 - 1e-12)))
        return dt, sub, steps

    def reference(self, r: np.ndarray, t: float) -> np.ndarray:
        """The FEM table at time t, linear in r between its rows (clamped)."""
        rows = []
        with self.fem.open() as f:
            for row in csv.DictReader(line for line in f if not line.startswith("#")):
                if row["variant"] == self.reference_variant and abs(float(row["time_s"]) - t) <= 1e-9 * t:
                    rows.append((float(row["r_m"]), float(row["t_K"])))
        if not rows:
            raise ValueError(f"{self.fem}: no rows for {self.reference_variant} at t = {t} s")
        rows.sort()
        rr, tt = np.array([a for a, _ in rows]), np.array([b for _, b in rows])
        return np.interp(r, rr, tt)

    def norms(self, t: np.ndarray, time: float) -> dict:
        """L_inf and L_2 of the n x n cell-centre field `t` against the FEM at `time`, in % of
        the difference (the samples of the finite volumes and of the particles alike)."""
        n = t.shape[0]
        centre = (np.arange(n) + 0.5) * (self.length / n)
        x, y = np.meshgrid(centre, centre, indexing="ij")
        r = np.sqrt((x - 0.5 * self.length) ** 2 + (y - 0.5 * self.length) ** 2)
        return verify_toml.norms(np.abs(t - self.reference(r, time)), abs(self.t_in - self.t_out))


def face_k(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The harmonic mean 2 a b / (a + b) (the two half cells in series)."""
    return 2.0 * a * b / (a + b)


def load(variant: str, path: Path = CASE_FILE) -> Cylinder:
    d = case_file.resolve(case_file.load(path), variant)
    s, mats, time = d["setup"], d["materials"], d["time"]
    if time.get("rule") != "diffusive" or time.get("exact_outputs") is not True:
        raise ValueError(f"{path}: this script takes time.rule = \"diffusive\" with exact_outputs = true")

    def mat(name: str) -> Material:
        m = mats[name]
        return Material(rho=float(m["rho"]), k=float(m["k"]), c=float(m["c"]))

    return Cylinder(
        length=float(s["length"]),
        radius=float(s["radius"]),
        inside=mat(s["inside"]),
        outside=mat(s["outside"]),
        t_in=float(s["t_inside"]),
        t_out=float(s["t_outside"]),
        factor=float(d["time"]["factor"]),
        outputs=tuple(float(t) for t in d["time"]["outputs"]),
        resolutions=tuple(int(r) for r in d["study"]["resolutions"]),
        fem=(path.parent / s["fem_reference"]).resolve(),
        reference_variant=str(s["reference_variant"]),
    )


def run(g: Cylinder, n: int, how: str) -> dict:
    """L_inf and L_2 at the last output [% of the difference], with the step sizes."""
    rc, k, t = g.cells(n, how)
    dt, sub, steps = g.steps(n, rc, k)
    dx = g.length / n
    kf = [(face_k(k, np.roll(k, s, axis=a)), a, s) for a in (0, 1) for s in (1, -1)]

    def rate(T):
        return sum(f * (np.roll(T, s, axis=a) - T) for f, a, s in kf) / (dx * dx * rc)

    d = dt / sub
    for _ in range(steps * sub):
        s1 = t + d * rate(t)
        s2 = 0.75 * t + 0.25 * (s1 + d * rate(s1))
        t = t / 3.0 + (2.0 / 3.0) * (s2 + d * rate(s2))
    return {"dt": dt, "substeps": sub, "steps": steps, **g.norms(t, steps * dt)}


METRICS = verify_toml.METRICS


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--toml", action="store_true")
    a = ap.parse_args(argv)
    for v in VARIANTS:
        g = load(v)
        for scheme, how in SCHEMES.items():
            for n in g.resolutions:
                r = run(g, n, how)
                if a.toml:
                    print(verify_toml.blocks(f"variants.{v}.threshold", scheme, n, [(m, r[k]) for m, k in METRICS], "reference/fv_cylinder.py"))
                else:
                    print(f"cylinder:{v} {scheme} N = {n}: dt = {r['dt']:.6e} s, {r['substeps']} substeps,"
                          f" {r['steps']} steps: L_inf = {r['linf_pct']:.12f} %, L_2 = {r['l2_pct']:.12f} %")
    return 0


if __name__ == "__main__":
    sys.exit(main())
