#!/usr/bin/env python3
"""A second, independent reference for the cylinder (studies/cylinder.toml): the exact solution
of two-phase radial conduction in the Laplace domain, inverted numerically in time.

It shares no discretisation with fem_cylinder.py: no mesh, no time steps, no projection of the
initial step. Only the case (radius, materials, temperatures, outputs) is read the same way.

The problem (Carslaw & Jaeger 1959, "Conduction of Heat in Solids", 2nd ed., Ch. XII, the
composite infinite cylinder): with u = T - T_outer, alpha = k/(rho c) per phase,

    du/dt = alpha_i (1/r)(r u')'   (r < R),   u(r, 0) = d = T_inner - T_outer,
    du/dt = alpha_o (1/r)(r u')'   (r > R),   u(r, 0) = 0,
    u and k u' continuous at r = R, u bounded at r = 0 and as r -> infinity.

Laplace transform in t (s the transform variable, q = sqrt(s/alpha)): the bounded solutions
are  U = d/s + A I0(q_i r)  inside and  U = B K0(q_o r)  outside; the two interface
conditions give, with x = q_i R, y = q_o R, beta = k_i q_i / (k_o q_o),

    D = I0(x) + beta I1(x) K0(y)/K1(y),
    U_in(r)  = (d/s) [1 - I0(q_i r)/D],
    U_out(r) = (d/s) beta (I1(x)/D) K0(q_o r)/K1(y).

They are evaluated with the exponentially scaled Bessel functions (scipy's ive, kve), whose
exponential factors cancel in the ratios, so nothing overflows at large |q R|.

Inversion: the fixed Talbot contour of Abate & Valko (2004, Int. J. Numer. Meth. Eng. 60,
979-993, Eq. 38-40), M nodes, s(phi) = r phi (cot phi + i), r = 2 M/(5 t):

    u(t) ~ (r/M) [ U(r) e^{r t}/2 + sum_{k=1}^{M-1} Re( e^{t s(phi_k)} U(s(phi_k)) (1 + i sigma(phi_k)) ) ],
    phi_k = k pi/M,  sigma(phi) = phi + (phi cot phi - 1) cot phi.

Its error falls like 10^(-0.6 M) until the double precision's round-off, amplified by e^{r t}
= e^{0.4 M}, takes over; M = 24 balances the two (checks below).

The domain is infinite, the FEM's is adiabatic at r_max = 1.2 m; fem_cylinder.py --check-edge
finds that edge without effect at the tabulated radii (1e-7 K), and this comparison repeats
that from the other side.

Usage:
  python reference/laplace_cylinder.py            # max |Laplace - FEM table| per variant and time
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
from scipy.special import ive, kve

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import fem_cylinder  # noqa: E402  (the case as the case file sets it; its FEM is not used)

M_NODES = 24


def transform(cy: fem_cylinder.Cylinder, r: np.ndarray, s: np.ndarray) -> np.ndarray:
    """U(r, s), the Laplace transform of T - T_outer, for radii r [m] (rows) and transform
    variables s [1/s] (columns, complex, Re sqrt(s) >= 0)."""
    ai = cy.inner.k / (cy.inner.rho * cy.inner.c)
    ao = cy.outer.k / (cy.outer.rho * cy.outer.c)
    d = cy.t_inner - cy.t_outer
    R = cy.radius
    r = np.asarray(r, dtype=float)[:, None]
    s = np.asarray(s, dtype=complex)[None, :]
    qi, qo = np.sqrt(s / ai), np.sqrt(s / ao)
    x, y = qi * R, qo * R
    beta = cy.inner.k * qi / (cy.outer.k * qo)
    k_ratio = kve(0, y) / kve(1, y)  # K0(y)/K1(y): the scalings are the same
    dd = ive(0, x) + beta * ive(1, x) * k_ratio  # D e^{-Re x}
    inside = r <= R
    rin = np.where(inside, r, 0.0)
    rout = np.where(inside, R, r)
    # I0(q_i r)/D = ive(0, q_i r) e^{Re(q_i)(r - R)} / (D e^{-Re x})
    u_in = (d / s) * (1.0 - ive(0, qi * rin) * np.exp(qi.real * (rin - R)) / dd)
    # K0(q_o r)/K1(y) = kve(0, q_o r)/kve(1, y) e^{-q_o (r - R)}
    u_out = (d / s) * beta * (ive(1, x) / dd) * kve(0, qo * rout) / kve(1, y) * np.exp(-qo * (rout - R))
    return np.where(inside, u_in, u_out)


def talbot(fn, t: float, m: int = M_NODES) -> np.ndarray:
    """The inverse Laplace transform at time t [s] of fn(s) -> array (rows, len(s)), by the
    fixed Talbot rule with m nodes (module doc)."""
    rr = 2.0 * m / (5.0 * t)
    phi = np.arange(1, m) * np.pi / m
    cot = 1.0 / np.tan(phi)
    s = np.concatenate([[rr + 0j], rr * phi * (cot + 1j)])
    sigma = phi + (phi * cot - 1.0) * cot
    w = np.concatenate([[0.5 + 0j], 1.0 + 1j * sigma])
    vals = fn(s)
    return (rr / m) * np.real(vals * (np.exp(t * s) * w)[None, :]).sum(axis=1)


def temperature(cy: fem_cylinder.Cylinder, r, t: float, m: int = M_NODES) -> np.ndarray:
    """T(r, t) [K] at radii r [m]."""
    return cy.t_outer + talbot(lambda s: transform(cy, r, s), t, m)


def compare_with_table(path: Path = fem_cylinder.DATA, m: int = M_NODES) -> dict:
    """{(variant, t): max |Laplace - FEM| [K] over the table's radii}."""
    rows = fem_cylinder.read_csv(path)
    out = {}
    for v, cy in fem_cylinder.VARIANTS.items():
        for t in cy.outputs:
            sel = [(r, T) for (vv, tt, r, T) in rows if vv == v and tt == t]
            r = np.array([a for a, _ in sel])
            fem = np.array([b for _, b in sel])
            out[(v, t)] = float(np.max(np.abs(temperature(cy, r, t, m) - fem)))
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--nodes", type=int, default=M_NODES, help="Talbot nodes M")
    a = ap.parse_args(argv)
    for (v, t), e in compare_with_table(m=a.nodes).items():
        print(f"{v:14s} t = {t:6g} s: max |Laplace - FEM table| = {e:.2e} K")
    return 0


if __name__ == "__main__":
    sys.exit(main())
