#!/usr/bin/env python3
"""Finite-element reference for the multiphase slab (paper Sec. 3.1, studies/slab.toml).

Solves rho c dT/dt = d/dx(k dT/dx) on the real finite domain 0 <= x <= L (L = 1.5 m) with
adiabatic ends, air left of the interface x_i = 0.75 m and water right of it, and writes T at
the particle positions of every resolution of the Rust study at the times that resolution
reaches (n dt, docs/paper-notes.md §1 and §4).

The header of the data file names the case-file parameters it was computed from, one
``# param <dotted.key> = <value>`` line each (``slab_case.Slab.param_lines``).

Discretisation (reasons in reference/README.md):
- quadratic Lagrange (P2) elements, scikit-fem; a mesh node exactly on x_i; rho c in the mass
  matrix and k in the stiffness matrix, both from a per-element (P0) phase field;
- the mesh is graded towards x_i on each side: element size min(h_max, h_min + g d) at the
  distance d from x_i (separate h_min, g, h_max for air and water);
- the initial step (T_g | T_l) is projected in L2 with the rho c weight, so the discrete
  energy equals the exact one at t = 0;
- time: a few backward-Euler steps, then variable-step BDF2. Steps grow as
  min(dt_max, dt_0 + c t) and land exactly on every output time of every resolution;
- the unknown is theta = T - T_g, and each step solves for the increment theta^{n+1} - theta^n
  with K theta applied to differences, which keeps round-off near 1e-14 K.

Refinement level ``--level L`` halves every element and every time step L times (nested
meshes in space and time), which is what ``--check-convergence`` compares.

Usage:
  python reference/fem_slab.py                       # writes reference/data/slab_fem.csv
  python reference/fem_slab.py --check-convergence   # level 0 against level 1, and the exact
"""

from __future__ import annotations

import argparse
import math
import sys
import time as _time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import scipy
import scipy.sparse as sp
import skfem
from scipy.linalg import solveh_banded
from skfem import Basis, BilinearForm, ElementLineP0, ElementLineP2, LinearForm, MeshLine, asm
from skfem.helpers import dot, grad

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import slab_case  # noqa: E402

DATA = HERE / "data" / "slab_fem.csv"


@dataclass(frozen=True)
class Grading:
    """Cell (or step) size h(d) = min(h_max, h_0 + g d) along a coordinate d >= 0.

    ``count(d)`` is the integral of 1/h from 0 to d (the number of level-0 cells up to d) and
    ``inverse`` maps it back, so points uniform in ``count`` follow h(d); halving their spacing
    in ``count`` nests the refined points on the coarse ones.
    """

    h0: float
    g: float
    h_max: float

    @property
    def d_cap(self) -> float:
        return (self.h_max - self.h0) / self.g

    def count(self, d):
        d = np.asarray(d, dtype=float)
        dc = self.d_cap
        graded = np.log1p(self.g * np.minimum(d, dc) / self.h0) / self.g
        return graded + np.maximum(d - dc, 0.0) / self.h_max

    def inverse(self, s):
        s = np.asarray(s, dtype=float)
        sc = float(self.count(self.d_cap))
        graded = self.h0 * np.expm1(self.g * np.minimum(s, sc)) / self.g
        return np.where(s <= sc, graded, self.d_cap + (s - sc) * self.h_max)

    def points(self, a: float, b: float, level: int) -> np.ndarray:
        """Points from a to b (d coordinates, a < b) following h, refined `level` times."""
        ca, cb = float(self.count(a)), float(self.count(b))
        m = max(1, math.ceil(cb - ca - 1e-9)) * 2**level
        d = self.inverse(np.linspace(ca, cb, m + 1))
        d[0], d[-1] = a, b
        return d


@dataclass(frozen=True)
class Params:
    """Discretisation parameters of the committed reference (level 0)."""

    # space: element sizes [m] as a function of the distance from the interface
    air: Grading = field(default_factory=lambda: Grading(h0=1e-6, g=0.015, h_max=2.5e-3))
    water: Grading = field(default_factory=lambda: Grading(h0=1e-7, g=0.015, h_max=2.5e-2))
    # time: step sizes [s] as a function of t
    time: Grading = field(default_factory=lambda: Grading(h0=5e-7, g=0.001, h_max=0.125))
    be_steps: int = 4  # backward-Euler start-up steps
    level: int = 0  # halvings of every element and every time step

    def describe(self) -> str:
        f = lambda gr: f"h0={gr.h0:g} g={gr.g:g} h_max={gr.h_max:g}"  # noqa: E731
        return (
            f"element P2; air mesh {f(self.air)} m; water mesh {f(self.water)} m; "
            f"time steps {f(self.time)} s; be_steps={self.be_steps}; level={self.level}"
        )


def mesh_points(case: slab_case.Slab, p: Params) -> np.ndarray:
    """Vertices: graded towards x_i from both sides, x_i itself a vertex."""
    da = p.air.points(0.0, case.x_i, p.level)  # distance from x_i into the air
    dw = p.water.points(0.0, case.length - case.x_i, p.level)
    left = case.x_i - da[::-1]
    right = case.x_i + dw[1:]
    x = np.concatenate([left, right])
    x[0], x[-1] = 0.0, case.length
    assert x[len(da) - 1] == case.x_i
    assert np.all(np.diff(x) > 0)
    return x


def time_grid(case: slab_case.Slab, p: Params, t_stop: float | None = None) -> np.ndarray:
    """Step times from 0, hitting every output time of every resolution exactly."""
    marks = [0.0] + case.all_output_times()
    ts = [np.array([0.0])]
    for a, b in zip(marks[:-1], marks[1:]):
        ts.append(p.time.points(a, b, p.level)[1:])
        if t_stop is not None and b >= t_stop:
            break
    return np.concatenate(ts)


class SlabFEM:
    """Assembled P2 system for the slab, in x-sorted (banded) dof order."""

    def __init__(self, case: slab_case.Slab, p: Params):
        self.case, self.p = case, p
        self.mesh = MeshLine(mesh_points(case, p))
        self.basis = Basis(self.mesh, ElementLineP2())
        mid = self.mesh.p[0, self.mesh.t].mean(axis=0)
        liquid = mid > case.x_i  # every element lies wholly in one phase
        b0 = self.basis.with_element(ElementLineP0())
        rc = np.where(liquid, case.liquid.rho * case.liquid.c, case.gas.rho * case.gas.c)
        kk = np.where(liquid, case.liquid.k, case.gas.k)
        self.rho_c = b0.interpolate(rc)
        self.k = b0.interpolate(kk)
        self.phase_liquid = b0.interpolate(liquid.astype(float))

        @BilinearForm
        def mass(u, v, w):
            return w.rc * u * v

        @BilinearForm
        def stiffness(u, v, w):
            return w.kk * dot(grad(u), grad(v))

        @LinearForm
        def initial(v, w):  # rho c theta_0 with theta_0 = 0 (air), T_l - T_g (water)
            return w.rc * w.liq * (case.t_liquid - case.t_gas) * v

        M = asm(mass, self.basis, rc=self.rho_c)
        K = asm(stiffness, self.basis, kk=self.k)
        b = asm(initial, self.basis, rc=self.rho_c, liq=self.phase_liquid)
        self._install(M, K, b, case.x_i)

    def _install(self, M, K, b, x_interface: float) -> None:
        """Keep the assembled system with the dofs sorted by position, banded for the solves."""
        self.order = np.argsort(self.basis.doflocs[0], kind="stable")
        o = self.order
        self.x = self.basis.doflocs[0][o]
        self.M = M[o][:, o].tocsr()
        self.K = K[o][:, o].tocsr()
        self.Mb, self.Kb = _banded(self.M), _banded(self.K)
        # K's rows sum to zero (adiabatic ends): take the diagonal as minus the off-diagonal sum,
        # so that 1^T K = 0 holds to round-off and K theta can be applied to differences.
        self.k1, self.k2 = self.Kb[1, 1:].copy(), self.Kb[0, 2:].copy()
        kd = np.zeros(len(self.x))
        kd[:-1] -= self.k1
        kd[1:] -= self.k1
        kd[:-2] -= self.k2
        kd[2:] -= self.k2
        self.Kb[2] = kd
        self.b0 = b[o]
        self.i_interface = int(np.flatnonzero(self.x == x_interface)[0])
        # exact integral of rho c (times the geometric weight): 1^T M 1
        self.heat_capacity = float(self.M.sum())

    def initial_theta(self) -> np.ndarray:
        """L2 (rho c weighted) projection of the initial step: 1^T M theta_0 = int rho c theta_0."""
        return solveh_banded(self.Mb, self.b0)

    def energy(self, theta: np.ndarray) -> float:
        """int rho c T dx [J/m^2] of the discrete field."""
        return float(np.sum(self.M @ theta)) + self.case.t_gas * self.heat_capacity

    def probe(self, x: np.ndarray) -> sp.csr_matrix:
        """Matrix mapping the (sorted) dofs to values at x."""
        P = self.basis.probes(np.atleast_2d(np.asarray(x, dtype=float)))
        return sp.csr_matrix(P)[:, self.order]

    def apply_k(self, theta: np.ndarray) -> np.ndarray:
        """K theta, summed over differences theta_j - theta_i: no cancellation of large terms
        where theta is smooth and the elements are small."""
        d1 = theta[1:] - theta[:-1]
        d2 = theta[2:] - theta[:-2]
        r = np.zeros_like(theta)
        r[:-1] += self.k1 * d1
        r[1:] -= self.k1 * d1
        r[:-2] += self.k2 * d2
        r[2:] -= self.k2 * d2
        return r

    def run(self, times: np.ndarray, record: set[int], on_step=None) -> dict[int, np.ndarray]:
        """Integrate theta over the step times; return theta at the step indices in `record`.

        Solved for the increment delta = theta^{n+1} - theta^n, so the solve's round-off is
        relative to the change in a step, not to theta:
          BE:   (M + dt K) delta = -dt K theta^n
          BDF2: (a M + dt K) delta = c M delta^{n-1} - dt K theta^n,
                w = dt_n/dt_{n-1}, a = (1 + 2w)/(1 + w), c = w^2/(1 + w)
        (the variable-step BDF2 formula a theta^{n+1} - (1 + w) theta^n + c theta^{n-1}
        = -dt K theta^{n+1}, rewritten).
        """
        theta = self.initial_theta()
        delta = None
        out: dict[int, np.ndarray] = {}
        if 0 in record:
            out[0] = theta.copy()
        for n in range(1, len(times)):
            dt = times[n] - times[n - 1]
            rhs = -dt * self.apply_k(theta)
            if n <= self.p.be_steps or delta is None:
                A = self.Mb + dt * self.Kb
            else:  # variable-step BDF2
                w = dt / (times[n - 1] - times[n - 2])
                A = (1.0 + 2.0 * w) / (1.0 + w) * self.Mb + dt * self.Kb
                rhs += (w * w / (1.0 + w)) * (self.M @ delta)
            delta = solveh_banded(A, rhs, overwrite_ab=True, check_finite=False)
            theta = theta + delta
            if on_step is not None:
                on_step(n, theta)
            if n in record:
                out[n] = theta.copy()
        return out


def _banded(A: sp.spmatrix) -> np.ndarray:
    """Upper banded storage (bandwidth 2) of a symmetric matrix in x-sorted P2 order."""
    A = sp.csr_matrix(A)
    n = A.shape[0]
    lo = A.tocoo()
    if np.any(np.abs(lo.row - lo.col) > 2):
        raise ValueError("matrix is not pentadiagonal in this ordering")
    ab = np.zeros((3, n))
    ab[2] = A.diagonal(0)
    ab[1, 1:] = A.diagonal(1)
    ab[0, 2:] = A.diagonal(2)
    return ab


def solve_at_outputs(case: slab_case.Slab, p: Params, t_stop: float | None = None):
    """FEM solution at every distinct output time (up to t_stop): {t: (fem, theta)}."""
    fem = SlabFEM(case, p)
    times = time_grid(case, p, t_stop)
    marks = [t for t in case.all_output_times() if t <= times[-1] * (1 + 1e-12)]
    idx = {int(np.argmin(np.abs(times - t))): t for t in marks}
    for i, t in idx.items():
        assert times[i] == t
    res = fem.run(times, set(idx))
    return fem, times, {idx[i]: th for i, th in res.items()}


def _match(t: float, keys) -> float:
    return min(keys, key=lambda k: abs(k - t))


def versions() -> str:
    return f"numpy {np.__version__}, scipy {scipy.__version__}, scikit-fem {skfem.__version__}"


def rows(case, fem, sol, resolutions):
    """(resolution, step, time_s, x_m, t_K) rows for the given resolutions."""
    out = []
    for nx in resolutions:
        x = case.particle_x(nx)
        P = fem.probe(x)
        for n, t in zip(case.output_steps(nx), case.output_times(nx)):
            key = _match(t, sol)
            if abs(key - t) > 1e-9 * t:
                continue  # beyond t_stop
            T = case.t_gas + P @ sol[key]
            out.extend((nx, n, t, xi, Ti) for xi, Ti in zip(x, T))
    return out


def write_csv(path: Path, case, p: Params, fem, sol) -> None:
    lines = [
        "# reference/fem_slab.py: finite-element reference of the slab (paper Sec. 3.1)",
        f"# regenerate: python reference/fem_slab.py --level {p.level}"
        " (convergence: --check-convergence; see reference/README.md)",
        f"# case: studies/slab.toml; L = {case.length} m, x_i = {case.x_i} m, adiabatic ends;",
        f"#   air rho = {case.gas.rho} kg/m^3, k = {case.gas.k} W/(m K), c = {case.gas.c} J/(kg K);"
        f" water rho = {case.liquid.rho}, k = {case.liquid.k}, c = {case.liquid.c}",
        f"#   T_g = {case.t_gas} K, T_l = {case.t_liquid} K; dt(Nx) = {case.factor} dx^2/alpha_air,"
        f" dx = L/Nx; outputs n = round(t/dt) for t in {list(case.outputs)} s",
        f"# discretisation: {p.describe()}",
        f"#   {fem.mesh.nelements} elements, {fem.basis.N} dofs",
        f"# libraries: {versions()}; Python {sys.version.split()[0]}",
        "# columns: resolution = Nx of the Rust study; step = n; time_s = n dt(Nx) [s];"
        " x_m = particle x = (i + 1/2) dx [m]; t_K = FEM temperature [K]",
        "# max |T_fem - T_exact| over the particles of all resolutions (exact: erf + wall images,"
        " docs/paper-notes.md §8):",
    ]
    xs = np.concatenate([case.particle_x(n) for n in case.resolutions])
    P = fem.probe(xs)
    for t in sorted(sol):
        d = case.t_gas + P @ sol[t] - case.exact(xs, t)
        air, wat = xs < case.x_i, xs >= case.x_i
        lines.append(
            f"#   t = {t:.6f} s: air {np.max(np.abs(d[air])):.2e} K, water {np.max(np.abs(d[wat])):.2e} K"
        )
    lines += case.param_lines()  # the case-file parameters this data depends on
    lines.append("resolution,step,time_s,x_m,t_K")
    for nx, n, t, x, T in rows(case, fem, sol, case.resolutions):
        lines.append(f"{nx},{n},{float(t)!r},{float(x)!r},{float(T)!r}")
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")


def read_csv(path: Path):
    """Rows of a slab_fem.csv as (resolution, step, time_s, x_m, t_K) tuples."""
    out = []
    with open(path, encoding="utf-8") as f:
        for line in f:
            if line.startswith("#") or line.startswith("resolution"):
                continue
            a = line.strip().split(",")
            out.append((int(a[0]), int(a[1]), float(a[2]), float(a[3]), float(a[4])))
    return out


def check_convergence(case, p: Params) -> float:
    """Compare level L with level L+1 (h and dt halved) and both with the exact solution."""
    from dataclasses import replace

    xs = np.unique(np.concatenate([case.particle_x(n) for n in case.resolutions]))
    t0 = _time.perf_counter()
    fa, _, sa = solve_at_outputs(case, p)
    t1 = _time.perf_counter()
    fb, _, sb = solve_at_outputs(case, replace(p, level=p.level + 1))
    t2 = _time.perf_counter()
    print(f"level {p.level}: {fa.basis.N} dofs, {t1 - t0:.1f} s; level {p.level + 1}: "
          f"{fb.basis.N} dofs, {t2 - t1:.1f} s")
    # on the coarse mesh's dofs (which include x_i) and on every particle position
    Pa, Pb = fa.probe(xs), fb.probe(xs)
    Pn = fb.probe(fa.x)
    worst = 0.0
    print("max over x of: |dT| = |T(level L) - T(level L+1)| at the particles of every resolution"
          " and at the level-L dofs; e_L = T(level L) - T_exact (air | water); T(x_i) - T_c")
    print(f"{'time_s':>11} {'|dT| particles':>14} {'|dT| dofs':>10} {'e_L air':>9} {'e_L water':>9}"
          f" {'e_L+1 air':>9} {'e_L+1 water':>11} {'T(x_i)-T_c':>10}")
    air, wat = xs < case.x_i, xs >= case.x_i
    for t in sorted(sa):
        ta, tb = sa[t], sb[_match(t, sb)]
        dp = np.max(np.abs(Pa @ ta - Pb @ tb))
        dn = np.max(np.abs(ta - Pn @ tb))
        ex = case.exact(xs, t)
        ea = case.t_gas + Pa @ ta - ex
        eb = case.t_gas + Pb @ tb - ex
        ti = case.t_gas + ta[fa.i_interface] - case.contact_temperature
        worst = max(worst, dp, dn)
        print(f"{t:11.6f} {dp:14.2e} {dn:10.2e} {np.max(np.abs(ea[air])):9.2e}"
              f" {np.max(np.abs(ea[wat])):9.2e} {np.max(np.abs(eb[air])):9.2e}"
              f" {np.max(np.abs(eb[wat])):11.2e} {ti:10.1e}")
    ok = worst < 1e-6
    print(f"max change on halving h and dt: {worst:.2e} K ({'<' if ok else '>='} 1e-6 K required)")
    return worst


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--case", default=str(slab_case.CASE_FILE), help="slab case file")
    ap.add_argument("--out", default=str(DATA), help="CSV to write")
    ap.add_argument("--level", type=int, default=0, help="halvings of h and dt")
    ap.add_argument("--check-convergence", action="store_true",
                    help="compare with h and dt halved; exit 1 unless the change < 1e-6 K")
    a = ap.parse_args(argv)
    case = slab_case.load(a.case)
    p = Params(level=a.level)
    if a.check_convergence:
        return 0 if check_convergence(case, p) < 1e-6 else 1
    t0 = _time.perf_counter()
    fem, times, sol = solve_at_outputs(case, p)
    el = _time.perf_counter() - t0
    write_csv(Path(a.out), case, p, fem, sol)
    print(f"wrote {a.out}: {fem.basis.N} dofs, {len(times) - 1} steps, {el:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
