"""PySPH side of the peer comparison (run by peer/pysph_slab.sh, outside CI).

The slab of studies/slab.toml with the particles of `elpmp-bench`: one particle at every cell
centre of the Nx x Nx/3 x 3 mesh, air (x < 0.75 m) at 300 K against water at 301 K, the M4 cubic
spline (PySPH's CubicSpline, support 2h) at h = 1.2 dx, the Cleary-Monaghan conduction operator
with the harmonic pair conductivity, dt = 0.144 dx^2 / alpha_air, and the shear v(x) of Eq. 13
moving the particles in y every step. Periodic in y and z (PySPH's DomainManager ghosts);
PySPH has no mirror images, so near the x walls the particles see fewer neighbours (the pair
counts of both codes are printed).

A step is what `elpmp-bench bench` times: move the particles, rebuild the neighbour search
(ghosts included), evaluate the conduction sum over the neighbours and update T.

A "pair interaction" is an ordered (destination, source) visit inside the support, the
particle itself excluded, as both codes count it: per destination over its neighbours.
"""

import argparse
import json
import sys
import time
import tomllib

import numpy as np
from pysph.sph.equation import Equation



class Conduction(Equation):
    """Cleary & Monaghan: dT_i/dt = 1/(rho_i c_i) sum_j V_j K_ij (T_i - T_j) F_ij,
    F_ij = (x_ij . grad_i W_ij) / r_ij^2, K_ij = 4 k_i k_j / (k_i + k_j)."""

    def initialize(self, d_idx, d_dT):
        d_dT[d_idx] = 0.0

    def loop(self, d_idx, s_idx, d_T, s_T, d_kc, s_kc, s_m, s_rho, d_rho, d_cp, d_dT,
             DWIJ, XIJ, R2IJ):
        if R2IJ > 1e-30:
            kij = 4.0 * d_kc[d_idx] * s_kc[s_idx] / (d_kc[d_idx] + s_kc[s_idx])
            fij = (XIJ[0] * DWIJ[0] + XIJ[1] * DWIJ[1] + XIJ[2] * DWIJ[2]) / R2IJ
            d_dT[d_idx] += (s_m[s_idx] / s_rho[s_idx] * kij * (d_T[d_idx] - s_T[s_idx]) * fij
                            / (d_rho[d_idx] * d_cp[d_idx]))


def parse():
    ap = argparse.ArgumentParser()
    ap.add_argument("--case", default="studies/slab.toml")
    ap.add_argument("--nx", type=int, default=120)
    ap.add_argument("--steps", type=int, default=20)
    ap.add_argument("--openmp", action="store_true", help="PySPH with OpenMP (OMP_NUM_THREADS)")
    return ap.parse_args()


def main():
    args = parse()
    from compyle.config import get_config

    get_config().use_openmp = bool(args.openmp)
    from pysph.base.kernels import CubicSpline
    from pysph.base.nnps import DomainManager
    from pysph.base.utils import get_particle_array
    from pysph.tools.sph_evaluator import SPHEvaluator

    with open(args.case, "rb") as f:
        case = tomllib.load(f)
    st = case["setup"]
    air, water = case["materials"][st["gas"]], case["materials"][st["liquid"]]
    nx = args.nx
    lx, ly = st["length_x"], st["length_y"]
    dx = lx / nx
    ny, nz = round(nx * ly / lx), st["cells_z"]
    lz = nz * dx
    xm = st["interface_x"]
    h = 1.2 * dx
    alpha = air["k"] / (air["rho"] * air["c"])
    dt = case["time"]["factor"] * dx * dx / alpha

    # cell centres in mesh order, as schemes::particles::seed with per_cell = 1
    i, j, k = np.meshgrid(np.arange(nx), np.arange(ny), np.arange(nz), indexing="ij")
    x = ((i + 0.5) * dx).ravel()
    y = ((j + 0.5) * (ly / ny)).ravel()
    z = ((k + 0.5) * dx).ravel()
    liquid = x >= xm
    rho = np.where(liquid, water["rho"], air["rho"])
    c = np.where(liquid, water["c"], air["c"])
    kc = np.where(liquid, water["k"], air["k"])
    t = np.where(liquid, st["t_liquid"], st["t_gas"])
    vol = dx * (ly / ny) * dx
    pa = get_particle_array(
        name="fluid", x=x, y=y, z=z, h=np.full(x.size, h), m=rho * vol, rho=rho,
        additional_props=["T", "dT", "kc", "cp"],
    )
    pa.T[:] = t
    pa.kc[:] = kc
    pa.cp[:] = c

    dm = DomainManager(xmin=0.0, xmax=lx, ymin=0.0, ymax=ly, zmin=0.0, zmax=lz,
                       periodic_in_y=True, periodic_in_z=True)
    eqs = [Conduction(dest="fluid", sources=["fluid"])]
    t0 = time.perf_counter()
    ev = SPHEvaluator([pa], eqs, dim=3, kernel=CubicSpline(dim=3), domain_manager=dm, backend="cython")
    build_s = time.perf_counter() - t0

    # pairs: ordered neighbours inside the support 2h, itself excluded (counted once, untimed)
    from cyarray.carray import UIntArray

    nbrs = UIntArray()
    nreal = pa.get_number_of_particles(real=True)
    ev.update()
    ev.nnps.set_context(0, 0)
    ax, ay, az = (pa.get_carray(p).get_npy_array() for p in "xyz")
    pairs = 0
    for d in range(nreal):
        ev.nnps.get_nearest_particles(0, 0, d, nbrs)
        s = nbrs.get_npy_array()
        r2 = (ax[s] - ax[d]) ** 2 + (ay[s] - ay[d]) ** 2 + (az[s] - az[d]) ** 2
        pairs += int(np.count_nonzero((r2 < 4.0 * h * h) & (r2 > 0.0)))

    v_shear = (2.0 * xm - x) / (2.0 * xm) * dx / dt  # Eq. 13, in y

    def step():
        n = pa.get_number_of_particles(real=True)
        pa.y[:n] = np.mod(pa.y[:n] + v_shear[:n] * dt, ly)
        ev.update()
        ev.evaluate(0.0, dt)
        pa.T[:n] += dt * pa.dT[:n]

    step()  # warm-up
    e0 = float(np.sum((pa.m * pa.cp * pa.T)[:nreal]))
    wall = []
    for _ in range(args.steps):
        t1 = time.perf_counter()
        step()
        wall.append(time.perf_counter() - t1)
    e1 = float(np.sum((pa.m * pa.cp * pa.T)[:nreal]))
    ms = 1e3 * float(np.median(wall))
    out = {
        "code": "pysph",
        "nx": nx,
        "particles": int(nreal),
        "steps": args.steps,
        "ms_per_step": ms,
        "ms_per_step_mean": 1e3 * float(np.mean(wall)),
        "pairs_per_step": pairs,
        "pairs_per_s": pairs / (ms * 1e-3),
        "openmp": bool(args.openmp),
        "compile_s": build_s,
        "energy_drift": abs(e1 - e0) / e0,
        "max_abs_dT": float(np.abs(pa.dT[:nreal]).max()),
        "t_min": float(pa.T[:nreal].min()),
        "t_max": float(pa.T[:nreal].max()),
    }
    json.dump(out, sys.stdout)
    print()


if __name__ == "__main__":
    main()
