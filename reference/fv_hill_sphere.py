#!/usr/bin/env python3
"""A second, independent reference for the hot sphere in Hill's vortex (studies/hill_sphere.toml):
finite volumes on a spherical (r, theta) grid whose faces lie on the interface r = R.

It shares with fem_hill_sphere.py the problem only (the case file's values and the stream
function psi = varpi^2 G(r) that defines the flow, fem_hill_sphere.HillSphere.g); the
discretisation in space and in time is its own:

- Cells [r_i, r_i+1] x [theta_j, theta_j+1] of the meridian half-plane, rotated about the z
  axis: volume 2 pi (r_i+1^3 - r_i^3)/3 (cos theta_j - cos theta_j+1). r = R is a face, so each
  cell is wholly in one phase; no interface is reconstructed and the sphere is exact.
- Volume fluxes from the stream function at the cell corners: through the face r = r_i between
  theta_a < theta_b, Q = 2 pi (psi(r_i, theta_b) - psi(r_i, theta_a)) outwards; through the face
  theta = theta_j between r_a < r_b, Q = -2 pi (psi(r_b, theta_j) - psi(r_a, theta_j)) towards
  +theta. The four fluxes of a cell telescope to zero, so the discrete flow is divergence-free
  to round-off, and psi = 0 on r = R and on the axis makes those faces carry no flow exactly.
- Advection: rho c Q T_f with T_f linear between the two cell centres (central, second order;
  no limiter, so the scheme is linear and its error is smooth in h).
- Conduction: k A (T_N - T_P)/d across each face, with the series resistance d_P/k_P + d_N/k_N
  across r = R (the flux continuous and the temperature continuous at the face; exact for
  piecewise-linear profiles). At r = R the face temperature follows from the same balance,
  T_R = (k_P T_P/d_P + k_N T_N/d_N)/(k_P/d_P + k_N/d_N).
- The outer sphere r = r_domain (as the FEM's): T = t_outside carried in where Q < 0, the
  cell's own T carried out where Q >= 0, no conduction through it.
- Time: Alexander's three-stage, third-order, L-stable SDIRK (1977, SIAM J. Numer. Anal. 14,
  1006, Table 1: gamma = 0.4358665215), rather than the FEM's BDF2: the stages share one
  matrix M - gamma dt L per step size, factored once (SuperLU). Steps: dt_max/2^doublings for
  2 m steps, then doubling every m steps up to dt_max (the sum lands on 2^doublings m dt0 =
  m dt_max), dt_max dividing every output time.

Values at a point (r, theta) of a phase: bilinear in (r, theta) between the cells' centroids
(a cell's mean is its field at the centroid to second order), with the face value T_R at r = R,
the innermost shell's volume mean at r = 0, and the values continued evenly across the axes
(dT/dtheta = 0 at theta = 0, pi).

The grid: the gas's cells grow from 4 um at R to 25 um, the water's from 1 um to 0.2 mm. The gas
needs the fine cells next to the centre, where the spherical grid's cells are thin cones: with
gas cells growing to 0.15 mm the difference from the FEM was 0.75 K there, and it fell at second
order with the cells (reference/README.md has the measurements).

Usage:
  python reference/fv_hill_sphere.py              # max |FV - FEM table| per output time and phase
  python reference/fv_hill_sphere.py --level 1    # every cell and every step halved
"""

from __future__ import annotations

import argparse
import math
import sys
import time as _time
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import splu

from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import fem_hill_sphere as fh  # noqa: E402  (the case and the table; its FEM is not used)
from fem_slab import Grading  # noqa: E402  (point spacing only)

GAMMA = 0.43586652150845899941601945
SDIRK_B1 = -(6.0 * GAMMA**2 - 16.0 * GAMMA + 1.0) / 4.0
SDIRK_B2 = (6.0 * GAMMA**2 - 20.0 * GAMMA + 5.0) / 4.0
# the stage matrix A of the tableau (lower triangular, gamma on the diagonal, b = its last row)
SDIRK_A = ((GAMMA, 0.0, 0.0), ((1.0 - GAMMA) / 2.0, GAMMA, 0.0), (SDIRK_B1, SDIRK_B2, GAMMA))


@dataclass(frozen=True)
class Params:
    """The grid and the steps (level 0); ``level`` halves every cell and every step."""

    # radial cell sizes [m] against the distance from r = R, gas inside and water outside
    inner: Grading = field(default_factory=lambda: Grading(h0=4e-6, g=0.06, h_max=2.5e-5))
    outer: Grading = field(default_factory=lambda: Grading(h0=1e-6, g=0.06, h_max=2e-4))
    n_theta: int = 240  # equal angular cells over [0, pi]
    dt_max: float = 1.5e-3  # s
    doublings: int = 10
    m: int = 16
    level: int = 0


class Grid:
    """Cell faces r_f (0 .. r_domain, R a face) and theta_f (0 .. pi), centres, volumes."""

    def __init__(self, case: fh.HillSphere, p: Params):
        R = case.radius
        din = p.inner.points(0.0, R, p.level)
        dout = p.outer.points(0.0, case.r_domain - R, p.level)
        rf = np.concatenate([R - din[::-1], R + dout[1:]])
        self.iR = len(din) - 1  # rf[iR] = R; cells 0..iR-1 are phase 0
        rf[0], rf[self.iR], rf[-1] = 0.0, R, case.r_domain
        self.rf = rf
        self.tf = np.linspace(0.0, math.pi, p.n_theta * 2**p.level + 1)
        self.rc = 0.5 * (rf[1:] + rf[:-1])
        self.tc = 0.5 * (self.tf[1:] + self.tf[:-1])
        self.nr, self.nt = len(self.rc), len(self.tc)
        cos = np.cos(self.tf)
        self.vol = (2.0 * math.pi / 3.0) * np.outer(np.diff(rf**3), cos[:-1] - cos[1:])
        # face areas: radial faces (nr+1, nt), angular faces (nr, nt+1)
        self.area_r = 2.0 * math.pi * np.outer(rf**2, cos[:-1] - cos[1:])
        self.area_t = math.pi * np.outer(np.diff(rf**2), np.sin(self.tf))

    def index(self, i, j):
        return i * self.nt + j


class HillFV:
    """The assembled system rho c V dtheta/dt = L theta, theta = T - t_outside (no source: the
    inflow brings theta = 0)."""

    def __init__(self, case: fh.HillSphere, p: Params):
        self.case, self.p = case, p
        g = self.grid = Grid(case, p)
        nr, nt, iR = g.nr, g.nt, g.iR
        inner = np.arange(nr) < iR
        self.k = np.where(inner, case.inner.k, case.outer.k)
        self.rho_c = np.where(inner, case.inner.rho * case.inner.c, case.outer.rho * case.outer.c)
        self.cap = (self.rho_c[:, None] * g.vol).ravel()  # J/K per cell

        # psi at the corners (nr+1, nt+1): psi = varpi^2 G(r)
        G = case.g(g.rf)[0]
        G[iR] = 0.0  # the sphere is a streamline
        psi = np.outer(g.rf**2 * G, np.sin(g.tf) ** 2)
        psi[:, 0] = psi[:, -1] = 0.0
        q_r = 2.0 * math.pi * (psi[:, 1:] - psi[:, :-1])  # (nr+1, nt), outwards
        q_t = -2.0 * math.pi * (psi[1:, :] - psi[:-1, :])  # (nr, nt+1), towards +theta
        self.q_r, self.q_t = q_r, q_t

        rows, cols, vals = [], [], []

        def add(a, b, v):
            rows.append(a.ravel())
            cols.append(b.ravel())
            vals.append(v.ravel())

        I, J = np.meshgrid(np.arange(nr), np.arange(nt), indexing="ij")
        # radial interior faces between cell (i, j) and (i+1, j), i = 0..nr-2
        P, N = g.index(I[:-1], J[:-1]), g.index(I[1:], J[1:])
        rcP, rcN, rF = g.rc[:-1, None], g.rc[1:, None], g.rf[1:-1, None]
        dP, dN = rF - rcP, rcN - rF
        kP, kN = self.k[:-1, None], self.k[1:, None]
        cond = g.area_r[1:-1] / (dP / kP + dN / kN)
        wP = dN / (dP + dN)  # linear interpolation to the face
        Q = q_r[1:-1]
        rc_adv = self.rho_c[:-1, None] * np.ones_like(Q)  # Q = 0 across R, so either side's rho c
        self._face(add, P, N, cond, rc_adv * Q, wP)
        # angular interior faces between (i, j) and (i, j+1)
        P, N = g.index(I[:, :-1], J[:, :-1]), g.index(I[:, 1:], J[:, 1:])
        dth = np.diff(g.tc)[None, :]
        cond = self.k[:, None] * g.area_t[:, 1:-1] / (g.rc[:, None] * dth)
        self._face(add, P, N, cond, self.rho_c[:, None] * q_t[:, 1:-1], np.full_like(cond, 0.5))
        # the outer sphere: outflow carries the cell's theta out, inflow brings theta = 0
        Qo = q_r[-1]
        P = g.index(np.full(nt, nr - 1), np.arange(nt))
        add(P, P, -self.rho_c[-1] * np.maximum(Qo, 0.0))
        self.L = sp.csc_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                               shape=(nr * nt, nr * nt))

    @staticmethod
    def _face(add, P, N, cond, flux, wP):
        """Conduction cond (theta_N - theta_P) into P, and the advective flux
        flux (wP theta_P + (1 - wP) theta_N) from P to N."""
        add(P, P, -cond - flux * wP)
        add(P, N, cond - flux * (1.0 - wP))
        add(N, N, -cond + flux * (1.0 - wP))
        add(N, P, cond + flux * wP)

    def initial(self) -> np.ndarray:
        g, c = self.grid, self.case
        th = np.zeros((g.nr, g.nt))
        th[: g.iR] = c.t_inner - c.t_outer
        return th.ravel()

    def heat(self, theta: np.ndarray) -> float:
        """int rho c theta dV [J] (theta = T - t_outside)."""
        return float(self.cap @ theta)

    def steps(self) -> list[float]:
        """The step sizes [s], up to the last output."""
        p = self.p
        dt_max = p.dt_max / 2**p.level
        m = p.m * 2**p.level
        out = [dt_max / 2**p.doublings] * (2 * m)
        for d in range(p.doublings - 1, 0, -1):
            out += [dt_max / 2**d] * m
        t_ramp = m * dt_max
        n_max = round((self.case.outputs[-1] - t_ramp) / dt_max)
        return out + [dt_max] * n_max

    def run(self, on_step=None) -> dict[float, np.ndarray]:
        """theta at every output time. on_step(n, t, theta) after each step."""
        c, p = self.case, self.p
        dt_max = p.dt_max / 2**p.level
        units = {round(t / dt_max * 2**p.doublings): t for t in c.outputs}
        theta = self.initial()
        out = {}
        lu, lu_dt = None, None
        clock = 0  # time in units of dt0
        M = sp.diags(self.cap)
        for n, dt in enumerate(self.steps()):
            if dt != lu_dt:
                lu = splu(sp.csc_matrix(M - GAMMA * dt * self.L), permc_spec="MMD_AT_PLUS_A")
                lu_dt = dt
            k = []
            for a in SDIRK_A:
                rhs = theta * self.cap
                for aij, kj in zip(a, k):
                    rhs = rhs + dt * aij * kj
                y = lu.solve(rhs)
                k.append(self.L @ y)  # M dtheta/dt at the stage
            theta = y  # stiffly accurate: the last stage is the step
            clock += round(dt / dt_max * 2**p.doublings)
            if on_step is not None:
                on_step(n, clock * dt_max / 2**p.doublings, theta)
            if clock in units:
                out[units[clock]] = theta.copy()
        assert set(out) == set(c.outputs), "the steps did not land on every output"
        return out

    # -- values at points ---------------------------------------------------------------------

    def face_temperature(self, theta: np.ndarray) -> np.ndarray:
        """T at r = R per angular cell, from flux continuity across the face."""
        g, c = self.grid, self.case
        th = theta.reshape(g.nr, g.nt)
        iR, R = g.iR, c.radius
        aP = c.inner.k / (R - g.rc[iR - 1])
        aN = c.outer.k / (g.rc[iR] - R)
        return c.t_outer + (aP * th[iR - 1] + aN * th[iR]) / (aP + aN)

    def temperature(self, theta: np.ndarray, r, th, phase: int) -> np.ndarray:
        """T [K] at points (r, theta) of `phase` (r within that phase's side of R): bilinear
        between the cells' centroids (a cell's mean is its field at the centroid to second
        order), with T_R at r = R, the innermost shell's volume mean at r = 0 (its field at the
        centre to second order) and the values continued evenly across the axes."""
        g, c = self.grid, self.case
        T = c.t_outer + theta.reshape(g.nr, g.nt)
        TR = self.face_temperature(theta)
        rf, tf = g.rf, g.tf
        r_cen = 0.75 * np.diff(rf**4) / np.diff(rf**3)
        cos, sin = np.cos(tf), np.sin(tf)
        t_cen = np.diff(sin - tf * cos) / (cos[:-1] - cos[1:])
        if phase == 0:
            centre = float(np.sum(g.vol[0] * T[0]) / np.sum(g.vol[0]))
            rr = np.concatenate([[0.0], r_cen[: g.iR], [c.radius]])
            V = np.vstack([np.full((1, g.nt), centre), T[: g.iR], TR[None, :]])
        else:
            rr = np.concatenate([[c.radius], r_cen[g.iR:]])
            V = np.vstack([TR[None, :], T[g.iR:]])
        tt = np.concatenate([[-t_cen[0]], t_cen, [2.0 * math.pi - t_cen[-1]]])
        V = np.hstack([V[:, :1], V, V[:, -1:]])
        return fh.bilinear(rr, tt, V, np.asarray(r, dtype=float), np.asarray(th, dtype=float))


def compare_with_table(fv: HillFV, sol: dict, path: Path = fh.DATA) -> dict:
    """{(t, phase): (max |FV - FEM table|, r, theta)} over the table's nodes."""
    rows = fh.read_csv(path)
    out = {}
    for t in fv.case.outputs:
        for ph in (0, 1):
            sel = rows[(rows[:, 0] == t) & (rows[:, 1] == ph)]
            d = np.abs(fv.temperature(sol[t], sel[:, 2], sel[:, 3], ph) - sel[:, 4])
            i = int(np.argmax(d))
            out[(t, ph)] = (float(d[i]), float(sel[i, 2]), float(sel[i, 3]))
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--level", type=int, default=0)
    a = ap.parse_args(argv)
    case = fh.load()
    t0 = _time.perf_counter()
    fv = HillFV(case, Params(level=a.level))
    sol = fv.run()
    g = fv.grid
    print(f"level {a.level}: {g.nr} x {g.nt} cells, {len(fv.steps())} steps,"
          f" {_time.perf_counter() - t0:.0f} s")
    for (t, ph), (e, r, th) in compare_with_table(fv, sol).items():
        print(f"t = {t:g} s phase {ph}: max |FV - FEM table| = {e:.2e} K at r = {r:.5f} m,"
              f" theta = {th:.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
