#!/usr/bin/env python3
"""Finite-element reference for conduction across a curved interface: a cylinder of one phase
(radius R) in the other, the slab's air and water, both ways round.

Solves rho c dT/dt = (1/r) d/dr(r k dT/dr) on 0 <= r <= r_max (axisymmetric, 1D in r),
adiabatic at r_max, with the phase inside r < R at 301 K and the phase outside at 300 K at
t = 0. The Rust side places the cylinder at the centre (0.6, 0.6) of a 1.2 m x 1.2 m periodic
box; this reference is the isolated cylinder, with r_max far enough that the edge does not
matter at the tabulated radii (checked against a domain twice as large).

The case is read from ``studies/cylinder.toml`` (``--case`` for another file): radius,
materials, temperatures and output times, one FEM run per ``[variants.*]`` table, with the
variant's dotted keys applied as the Rust side applies them. Its variants:
  water-in-air: a warm water column (301 K) in cool air (300 K);
  air-in-water: a warm air column (301 K) in cool water (300 K).
The header of the data file names the case-file parameters its rows were computed from, one
``# param <dotted.key> = <value>`` line each: those every variant shares once, and the keys a
variant sets as ``variants.<name>.<key>`` (``header_lines``). The Rust loader checks them.

Discretisation (reasons in reference/README.md):
- quadratic Lagrange (P2) elements, scikit-fem, with the weight 2 pi r in the mass and the
  stiffness forms (regularity at r = 0 is natural: the weight vanishes there, no condition
  is imposed); a mesh node exactly at r = R; rho c and k per element (P0 phase field);
- the mesh is graded towards r = R on both sides, as in fem_slab.py (element size
  min(h_max, h_0 + g d) at the distance d from R, per phase);
- the initial step is projected in L2 with the weight rho c 2 pi r, so the discrete energy
  equals the exact one at t = 0;
- time: backward-Euler start-up steps, then variable-step BDF2 (the stepping of
  fem_slab.SlabFEM.run), landing exactly on t = 20, 60, 180 s.

Usage:
  python reference/fem_cylinder.py                       # writes reference/data/cylinder_fem.csv
  python reference/fem_cylinder.py --case F --out G.csv  # another case file
  python reference/fem_cylinder.py --check-convergence   # level 0 against level 1 (h, dt halved)
  python reference/fem_cylinder.py --check-edge          # r_max against 2 r_max
"""

from __future__ import annotations

import argparse
import math
import sys
import time as _time
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
from skfem import Basis, BilinearForm, ElementLineP0, ElementLineP2, LinearForm, MeshLine, asm
from skfem.helpers import dot, grad

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import case_file  # noqa: E402
import fem_slab  # noqa: E402
from fem_slab import Grading, _banded  # noqa: E402
from slab_case import Material  # noqa: E402

DATA = HERE / "data" / "cylinder_fem.csv"
CASE_FILE = HERE.parent / "studies" / "cylinder.toml"

# mesh grading per material (distance from the interface); water's diffusion length is
# sqrt(alpha_air/alpha_water) = 14 times shorter, hence its smaller first element
GRADING = {
    "air": Grading(h0=1e-6, g=0.015, h_max=2.5e-3),
    "water": Grading(h0=1e-7, g=0.015, h_max=2.5e-3),
}


@dataclass(frozen=True)
class Cylinder:
    """One variant of the case: `inner` for r < R at t_inner, `outer` beyond at t_outer.

    ``load`` fills the case-file values (radius, materials, temperatures, outputs) from
    studies/cylinder.toml; r_table and r_max are this reference's own choices.
    """

    variant: str
    inner: Material
    outer: Material
    t_inner: float  # K
    t_outer: float  # K
    radius: float  # m
    length: float  # m, side of the Rust side's periodic box (the table must reach its corner)
    # m, tabulated radii 0..r_table: the box corner is at 0.6 sqrt(2) = 0.8485 m
    r_table: float = 0.85
    # m, adiabatic edge of the FEM domain; 0.6 m (the box half-width) changes T at r = 0.6 m
    # by 4e-6 K at 180 s (water-in-air), 1.2 m changes nothing measurable (--check-edge)
    r_max: float = 1.2
    outputs: tuple[float, ...] = (20.0, 60.0, 180.0)  # s
    # (dotted key, value) of the case-file parameters this variant's data depends on
    params: tuple[tuple[str, object], ...] = ()


    @property
    def contact_temperature(self) -> float:
        """Planar contact temperature (e_i T_i + e_o T_o)/(e_i + e_o), e = sqrt(k rho c) [K]."""
        ei, eo = self.inner.effusivity, self.outer.effusivity
        return (ei * self.t_inner + eo * self.t_outer) / (ei + eo)

    def exact_energy(self) -> float:
        """int rho c T 2 pi r dr at t = 0 [J/m] (per unit length of the cylinder)."""
        R, rm = self.radius, self.r_max
        return math.pi * (
            self.inner.rho * self.inner.c * self.t_inner * R * R
            + self.outer.rho * self.outer.c * self.t_outer * (rm * rm - R * R)
        )


# the case-file parameters that determine the FEM solution, in the file's order (the materials
# of setup.inside and setup.outside follow); time.outputs, an array, is the time_s column
SETUP_KEYS = ("setup.length", "setup.radius", "setup.inside", "setup.outside", "setup.t_inside",
              "setup.t_outside")
# the keys a [variants.*] table sets: their lines name the variant (`variants.<name>.<key>`)
VARIANT_KEYS = ("setup.inside", "setup.outside")


def header_lines(variants: dict) -> list[str]:
    """The `# param` lines of the data file: the parameters every variant shares, once, in the
    order of SETUP_KEYS and the materials; then each variant's own (VARIANT_KEYS) as
    `variants.<name>.<key>`, in the order of the variants."""
    shared: list[tuple[str, object]] = []
    for cy in variants.values():
        for k, v in cy.params:
            if k in VARIANT_KEYS:
                continue
            seen = dict(shared)
            if k in seen and seen[k] != v:
                raise ValueError(f"key `{k}` differs between variants: list it in VARIANT_KEYS")
            if k not in seen:
                shared.append((k, v))
    lines = [case_file.param_line(k, v) for k, v in shared]
    for cy in variants.values():
        own = dict(cy.params)
        lines += [case_file.param_line(f"variants.{cy.variant}.{k}", own[k]) for k in VARIANT_KEYS]
    return lines


def material(doc: dict, name: str) -> Material:
    m = case_file.get(doc, f"materials.{name}")
    return Material(name, float(m["rho"]), float(m["k"]), float(m["c"]))


def variant_case(doc: dict, variant: str | None) -> Cylinder:
    """The cylinder as the Rust side resolves `study cylinder:<variant>`."""
    d = case_file.resolve(doc, variant)
    s = d["setup"]
    if not d["time"].get("exact_outputs", False):
        raise ValueError("time.exact_outputs must be true: the reference is tabulated at the outputs")
    keys = (*SETUP_KEYS, *case_file.material_keys(d, (s["inside"], s["outside"])))
    cy = Cylinder(
        variant=str(s["reference_variant"]),
        inner=material(d, s["inside"]),
        outer=material(d, s["outside"]),
        t_inner=float(s["t_inside"]),
        t_outer=float(s["t_outside"]),
        radius=float(s["radius"]),
        length=float(s["length"]),
        outputs=tuple(float(t) for t in d["time"]["outputs"]),
        params=tuple((k, case_file.get(d, k)) for k in keys),
    )
    # the table must reach the corners of the Rust side's periodic box
    corner = 0.5 * cy.length * math.sqrt(2.0)
    if corner > cy.r_table:
        raise ValueError(f"setup.length = {cy.length}: the box corner r = {corner:g} m lies"
                         f" beyond the tabulated r_table = {cy.r_table} m")
    return cy


def load(path: Path | str = CASE_FILE) -> dict[str, Cylinder]:
    """{variant: Cylinder} for every [variants.*] table of the case file (or the base case
    alone when it has none), keyed by the variant's setup.reference_variant."""
    doc = case_file.load(path)
    names = list(doc.get("variants", {})) or [None]
    out = {}
    for v in names:
        cy = variant_case(doc, v)
        out[cy.variant] = cy
    return out


VARIANTS = load()
AIR = material(case_file.load(CASE_FILE), "air")
WATER = material(case_file.load(CASE_FILE), "water")


def case(variant: str, **kw) -> Cylinder:
    return replace(VARIANTS[variant], **kw)


@dataclass(frozen=True)
class Params:
    """Discretisation parameters of the committed reference (level 0)."""

    time: Grading = field(default_factory=lambda: Grading(h0=5e-7, g=0.001, h_max=0.125))
    be_steps: int = 4  # backward-Euler start-up steps
    level: int = 0  # halvings of every element and every time step

    def describe(self) -> str:
        f = lambda gr: f"h0={gr.h0:g} g={gr.g:g} h_max={gr.h_max:g}"  # noqa: E731
        return (
            f"element P2, weight 2 pi r; air mesh {f(GRADING['air'])} m; water mesh "
            f"{f(GRADING['water'])} m; time steps {f(self.time)} s; be_steps={self.be_steps}; "
            f"level={self.level}"
        )


def mesh_points(cy: Cylinder, level: int) -> np.ndarray:
    """Vertices from 0 to r_max, graded towards R from both sides, R itself a vertex.

    Outside, the vertices up to r_table do not depend on r_max (the part beyond continues the
    grading), so a domain with a larger r_max holds the same mesh up to r_table and the
    edge check compares like with like.
    """
    R = cy.radius
    gi, go = GRADING[cy.inner.name], GRADING[cy.outer.name]
    din = gi.points(0.0, R, level)  # distance from R inwards
    dout = go.points(0.0, cy.r_table - R, level)
    parts = [R - din[::-1], R + dout[1:]]
    if cy.r_max > cy.r_table:
        ext = go.points(cy.r_table - R, cy.r_max - R, level)
        parts.append(R + ext[1:])
    elif cy.r_max < cy.r_table:
        raise ValueError("r_max must be >= r_table")
    r = np.concatenate(parts)
    r[0] = 0.0
    r[len(din) - 1] = R
    r[len(din) - 1 + len(dout) - 1] = cy.r_table
    r[-1] = cy.r_max
    assert np.all(np.diff(r) > 0)
    return r


def time_grid(cy: Cylinder, p: Params) -> np.ndarray:
    """Step times from 0, landing exactly on every output time."""
    marks = [0.0, *cy.outputs]
    ts = [np.array([0.0])]
    for a, b in zip(marks[:-1], marks[1:]):
        ts.append(p.time.points(a, b, p.level)[1:])
    t = np.concatenate(ts)
    return t


class CylinderFEM(fem_slab.SlabFEM):
    """Assembled axisymmetric P2 system, in r-sorted (banded) dof order.

    Time stepping (``run``), the difference form of K theta (``apply_k``) and the probes are
    those of the slab reference; only the assembly differs (the 2 pi r weight). The unknown
    is theta = T - t_outer.
    """

    def __init__(self, cy: Cylinder, p: Params):
        self.case, self.p = cy, p
        self.mesh = MeshLine(mesh_points(cy, p.level))
        # P2 x P2 x r is degree 5: 3-point Gauss (order 5) is exact; use order 6
        self.basis = Basis(self.mesh, ElementLineP2(), intorder=6)
        mid = self.mesh.p[0, self.mesh.t].mean(axis=0)
        inside = mid < cy.radius  # every element lies wholly in one phase
        b0 = self.basis.with_element(ElementLineP0())
        rc = np.where(inside, cy.inner.rho * cy.inner.c, cy.outer.rho * cy.outer.c)
        kk = np.where(inside, cy.inner.k, cy.outer.k)
        self.rho_c = b0.interpolate(rc)
        self.k = b0.interpolate(kk)
        self.phase_inner = b0.interpolate(inside.astype(float))
        two_pi = 2.0 * math.pi

        @BilinearForm
        def mass(u, v, w):
            return two_pi * w.x[0] * w.rc * u * v

        @BilinearForm
        def stiffness(u, v, w):
            return two_pi * w.x[0] * w.kk * dot(grad(u), grad(v))

        @LinearForm
        def initial(v, w):  # rho c theta_0 2 pi r, theta_0 = t_inner - t_outer inside
            return two_pi * w.x[0] * w.rc * w.ins * (cy.t_inner - cy.t_outer) * v

        M = asm(mass, self.basis, rc=self.rho_c)
        K = asm(stiffness, self.basis, kk=self.k)
        b = asm(initial, self.basis, rc=self.rho_c, ins=self.phase_inner)
        self._install(M, K, b, cy.radius)  # heat_capacity = int rho c 2 pi r dr [J/(m K)]

    def energy(self, theta: np.ndarray) -> float:
        """int rho c T 2 pi r dr [J/m] of the discrete field."""
        return float(np.sum(self.M @ theta)) + self.case.t_outer * self.heat_capacity

    def temperature(self, theta: np.ndarray, r) -> np.ndarray:
        return self.case.t_outer + self.probe(np.asarray(r, dtype=float)) @ theta


def solve(cy: Cylinder, p: Params, on_step=None):
    """(fem, times, {t_out: theta}) at every output time."""
    fem = CylinderFEM(cy, p)
    times = time_grid(cy, p)
    idx = {int(np.flatnonzero(times == t)[0]): t for t in cy.outputs}
    res = fem.run(times, set(idx), on_step=on_step)
    return fem, times, {idx[i]: th for i, th in res.items()}


def table_radii(cy: Cylinder) -> np.ndarray:
    """0..r_table every 0.5 mm, plus every 0.1 mm within 2 cm of R (R itself included)."""
    coarse = np.arange(0, round(cy.r_table * 2000) + 1) / 2000.0
    lo, hi = round((cy.radius - 0.02) * 10000), round((cy.radius + 0.02) * 10000)
    fine = np.arange(lo, hi + 1) / 10000.0
    r = np.unique(np.round(np.concatenate([coarse, fine]), 12))
    assert cy.radius in r
    return r


def exact_uniform(r, t: float, alpha: float, radius: float, d_t: float) -> np.ndarray:
    """T - T_outer for one material everywhere (a column of excess temperature d_t, radius R,
    in an infinite medium), the classical axisymmetric Green's-function solution:

        T - T_o = d_t int_0^R (s/(2 a t)) exp(-(r^2 + s^2)/(4 a t)) I_0(r s/(2 a t)) ds,

    evaluated with the scaled Bessel function (I_0(z) e^-z) and adaptive quadrature. Used to
    check the r-weighted assembly independently of the two-phase case.
    """
    from scipy.integrate import quad
    from scipy.special import i0e

    q = 4.0 * alpha * t
    out = []
    for ri in np.atleast_1d(np.asarray(r, dtype=float)):
        f = lambda s: (2.0 * s / q) * np.exp(-((ri - s) ** 2) / q) * i0e(2.0 * ri * s / q)  # noqa: E731
        pts = [ri] if 0.0 < ri < radius else None
        val, _ = quad(f, 0.0, radius, points=pts, limit=400, epsabs=1e-15, epsrel=1e-13)
        out.append(d_t * val)
    return np.array(out)


def interpolation_error(fem: CylinderFEM, theta: np.ndarray, r: np.ndarray) -> float:
    """max |linear interpolation of the table - FEM| at the midpoints and quarter points."""
    T = fem.temperature(theta, r)
    worst = 0.0
    for s in (0.25, 0.5, 0.75):
        rm = r[:-1] + s * np.diff(r)
        lin = (1 - s) * T[:-1] + s * T[1:]
        worst = max(worst, float(np.max(np.abs(lin - fem.temperature(theta, rm)))))
    return worst


def versions() -> str:
    return fem_slab.versions()


def rows(cy: Cylinder, fem: CylinderFEM, sol) -> list[tuple]:
    r = table_radii(cy)
    out = []
    for t in cy.outputs:
        T = fem.temperature(sol[t], r)
        out.extend((cy.variant, t, ri, Ti) for ri, Ti in zip(r, T))
    return out


def write_csv(path: Path, p: Params, results) -> None:
    """results: {variant: (cy, fem, sol)}"""
    cy0 = next(iter(results.values()))[0]
    L = cy0.length
    mats = {m.name: m for cy, _, _ in results.values() for m in (cy.inner, cy.outer)}
    lines = [
        "# reference/fem_cylinder.py: axisymmetric finite-element reference of a cylinder of one"
        " phase in the other (curved interface)",
        f"# regenerate: python reference/fem_cylinder.py --level {p.level}"
        " (checks: --check-convergence, --check-edge; see reference/README.md)",
        f"# case: R = {cy0.radius} m (the Rust box: {L:g} m x {L:g} m periodic,"
        f" centre ({L / 2:g}, {L / 2:g})); FEM on 0 <= r <= r_max = {cy0.r_max} m, adiabatic at"
        f" r_max; T = {cy0.t_inner} K inside, {cy0.t_outer} K outside at t = 0",
        "#   " + "; ".join(
            f"{m.name} rho = {m.rho} kg/m^3, k = {m.k} W/(m K), c = {m.c} J/(kg K)" if i == 0
            else f"{m.name} rho = {m.rho}, k = {m.k}, c = {m.c}"
            for i, m in enumerate(sorted(mats.values(), key=lambda m: m.name))),
        "#   variants: " + "; ".join(
            f"{v} = {cy.inner.name} inside ({'warm' if cy.t_inner > cy.t_outer else 'cool'}),"
            f" {cy.outer.name} outside" for v, (cy, _, _) in results.items()),
        f"# discretisation: {p.describe()}; BDF2 lands on t = {list(cy0.outputs)} s",
    ]
    for v, (cy, fem, sol) in results.items():
        lines.append(f"#   {v}: {fem.mesh.nelements} elements, {fem.basis.N} dofs")
    lines += [
        f"# libraries: {versions()}; Python {sys.version.split()[0]}",
        "# columns: variant; time_s = t [s]; r_m = distance from the cylinder axis [m];"
        " t_K = FEM temperature [K]",
        f"# radii: 0 to {cy0.r_table} m every 0.5 mm, and every 0.1 mm within 2 cm of R (r = R included);"
        " T is continuous with a kink at r = R, so interpolate linearly between neighbouring rows",
        "# linear-interpolation error of this table (max |lin - FEM| at 1/4, 1/2, 3/4 of every"
        " interval), and T(R) against the planar contact temperature T_c:",
    ]
    for v, (cy, fem, sol) in results.items():
        r = table_radii(cy)
        for t in cy.outputs:
            ie = interpolation_error(fem, sol[t], r)
            ti = cy.t_outer + sol[t][fem.i_interface]
            lines.append(
                f"#   {v} t = {t:g} s: interpolation {ie:.1e} K; T(R) = {ti:.6f} K,"
                f" T_c = {cy.contact_temperature:.6f} K, T(R) - T_c = {ti - cy.contact_temperature:+.2e} K"
            )
    lines += header_lines({v: cy for v, (cy, _, _) in results.items()})
    lines.append("variant,time_s,r_m,t_K")
    for v, (cy, fem, sol) in results.items():
        for var, t, r, T in rows(cy, fem, sol):
            lines.append(f"{var},{t:g},{float(r)!r},{float(T)!r}")
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")


def read_csv(path: Path = DATA) -> list[tuple]:
    out = []
    with open(path, encoding="utf-8") as f:
        for line in f:
            if line.startswith("#") or line.startswith("variant"):
                continue
            a = line.strip().split(",")
            out.append((a[0], float(a[1]), float(a[2]), float(a[3])))
    return out


def check_convergence(p: Params, variants=tuple(VARIANTS)) -> float:
    """Level L against level L+1 (h and dt halved) at the table radii and the level-L dofs."""
    worst = 0.0
    print("max over r of |T(level L) - T(level L+1)| at the table radii and at the level-L dofs;"
          " T(R) at level L and L+1 against the planar T_c")
    for v in variants:
        cy = VARIANTS[v]
        t0 = _time.perf_counter()
        fa, _, sa = solve(cy, p)
        t1 = _time.perf_counter()
        fb, _, sb = solve(cy, replace(p, level=p.level + 1))
        t2 = _time.perf_counter()
        print(f"{v}: level {p.level} {fa.basis.N} dofs {t1 - t0:.1f} s; level {p.level + 1}"
              f" {fb.basis.N} dofs {t2 - t1:.1f} s")
        r = table_radii(cy)
        Pa, Pb, Pn = fa.probe(r), fb.probe(r), fb.probe(fa.x)
        print(f"  {'t_s':>5} {'|dT| table':>10} {'|dT| dofs':>10} {'T(R) L':>12} {'T(R) L+1':>12}"
              f" {'T_c':>12} {'T(R)-T_c':>10}")
        for t in cy.outputs:
            dp = float(np.max(np.abs(Pa @ sa[t] - Pb @ sb[t])))
            dn = float(np.max(np.abs(sa[t] - Pn @ sb[t])))
            ta = cy.t_outer + sa[t][fa.i_interface]
            tb = cy.t_outer + sb[t][fb.i_interface]
            worst = max(worst, dp, dn)
            print(f"  {t:5g} {dp:10.2e} {dn:10.2e} {ta:12.7f} {tb:12.7f}"
                  f" {cy.contact_temperature:12.7f} {ta - cy.contact_temperature:+10.2e}")
    ok = worst < 1e-6
    print(f"max change on halving h and dt: {worst:.2e} K ({'<' if ok else '>='} 1e-6 K required)")
    check_uniform(p)
    return worst


def uniform_error(material: Material, p: Params) -> dict[float, float]:
    """{t: max |T_fem - T_exact|} for one material inside and out (exact_uniform), at 0..0.6 m
    every 5 mm and every 0.5 mm within 2 cm of R."""
    cy = replace(next(iter(VARIANTS.values())), variant=f"{material.name}-in-{material.name}",
                 inner=material, outer=material, params=())
    fem, _, sol = solve(cy, p)
    r = np.unique(np.concatenate([np.arange(121) / 200.0, (260 + np.arange(81)) / 2000.0]))
    P = fem.probe(r)
    return {t: float(np.max(np.abs(P @ sol[t] - exact_uniform(r, t, material.alpha, cy.radius,
                                                               cy.t_inner - cy.t_outer))))
            for t in cy.outputs}


def check_uniform(p: Params) -> None:
    print("one material inside and out, against the exact axisymmetric solution:")
    for m in (AIR, WATER):
        e = uniform_error(m, p)
        print("  " + m.name + "-in-" + m.name + ": "
              + ", ".join(f"t = {t:g} s {d:.1e} K" for t, d in e.items()))


def edge_effect(variant: str, p: Params, r_max: float | None = None, factor: float = 2.0):
    """|T(r_max) - T(factor r_max)| at the table radii (up to min(r_table, r_max)), per
    output time: (r, {t: array})."""
    cy = VARIANTS[variant]
    if r_max is not None:
        cy = replace(cy, r_max=r_max, r_table=min(cy.r_table, r_max))
    fa, _, sa = solve(cy, p)
    fb, _, sb = solve(replace(cy, r_max=factor * cy.r_max), p)
    r = table_radii(cy)
    Pa, Pb = fa.probe(r), fb.probe(r)
    return r, {t: np.abs(Pa @ sa[t] - Pb @ sb[t]) for t in cy.outputs}


def check_edge(p: Params) -> float:
    """The committed r_max against 2 r_max (must be < 1e-7 K), and, for the record, the box
    half-width 0.6 m against 1.2 m."""
    worst = 0.0
    for rm in (None, 0.6):
        for v in VARIANTS:
            r, d = edge_effect(v, p, r_max=rm)
            a = VARIANTS[v].r_max if rm is None else rm
            for t, dt in d.items():
                if rm is None:
                    worst = max(worst, float(dt.max()))
                inner = float(dt[r <= 0.45].max())
                print(f"{v} t = {t:g} s: max |T(r_max = {a:g}) - T(r_max = {2 * a:g})| over"
                      f" r <= {r[-1]:g}: {dt.max():.2e} K (at r = {r[np.argmax(dt)]:.4f} m);"
                      f" over r <= 0.45: {inner:.2e} K")
    print(f"edge effect of r_max = {VARIANTS['water-in-air'].r_max} m: {worst:.2e} K"
          f" ({'<' if worst < 1e-7 else '>='} 1e-7 K required)")
    return worst


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--case", default=str(CASE_FILE), help="cylinder case file")
    ap.add_argument("--out", default=str(DATA), help="CSV to write")
    ap.add_argument("--level", type=int, default=0, help="halvings of h and dt")
    ap.add_argument("--check-convergence", action="store_true",
                    help="compare with h and dt halved; exit 1 unless the change < 1e-6 K")
    ap.add_argument("--check-edge", action="store_true",
                    help="compare r_max with 2 r_max; exit 1 unless the change < 1e-7 K")
    a = ap.parse_args(argv)
    global VARIANTS
    VARIANTS = load(a.case)
    p = Params(level=a.level)
    if a.check_convergence:
        return 0 if check_convergence(p, tuple(VARIANTS)) < 1e-6 else 1
    if a.check_edge:
        return 0 if check_edge(p) < 1e-7 else 1
    t0 = _time.perf_counter()
    results = {}
    for v, cy in VARIANTS.items():
        fem, times, sol = solve(cy, p)
        results[v] = (cy, fem, sol)
    el = _time.perf_counter() - t0
    write_csv(Path(a.out), p, results)
    print(f"wrote {a.out}: {len(times) - 1} steps per variant, {el:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
