"""The cylinder's second reference (reference/laplace_cylinder.py: the exact Laplace-domain
solution, inverted on a Talbot contour) against itself, against a classical closed form, and
against the committed FEM table (reference/data/cylinder_fem.csv), which it confirms by a
method that shares no discretisation with it."""

from dataclasses import replace

import numpy as np
import pytest

import fem_cylinder as fc
import laplace_cylinder as lc


@pytest.mark.parametrize("variant", list(fc.VARIANTS))
def test_inversion_converged_in_its_nodes(variant):
    """M = 24 against M = 32 Talbot nodes at every table radius and output time: below 1e-10 K
    (measured 2.0e-11 K), so the inversion adds nothing visible beside the FEM's 1e-7 K."""
    cy = fc.VARIANTS[variant]
    r = fc.table_radii(cy)
    for t in cy.outputs:
        d = np.max(np.abs(lc.temperature(cy, r, t, 24) - lc.temperature(cy, r, t, 32)))
        assert d < 1e-10, (t, d)


@pytest.mark.parametrize("material", [fc.AIR, fc.WATER], ids=["air", "water"])
def test_one_material_is_the_greens_function_solution(material):
    """With one material on both sides the transform must give the classical solution of a warm
    column in an infinite medium (fem_cylinder.exact_uniform, by quadrature of the Green's
    function): within 1e-11 K (measured 7e-13 K) from r = 0 to 0.6 m at 20 and 180 s."""
    cy = replace(fc.VARIANTS["water-in-air"], inner=material, outer=material)
    alpha = material.k / (material.rho * material.c)
    r = np.linspace(0.0, 0.6, 61)
    for t in (20.0, 180.0):
        exact = cy.t_outer + fc.exact_uniform(r, t, alpha, cy.radius, cy.t_inner - cy.t_outer)
        assert np.max(np.abs(lc.temperature(cy, r, t) - exact)) < 1e-11


def test_fem_table_agrees_with_the_laplace_solution():
    """Every row of the committed FEM table against the Laplace solution at its radius and time.

    The bound is the accuracy the FEM reference is required to have (1e-6 K, 1e-4 % of the 1 K
    difference, reference/README.md), fixed before this comparison existed. Measured: 9.2e-8,
    8.7e-8, 6.0e-8 K (water in air) and 1.1e-7, 1.1e-7, 7.3e-8 K (air in water) at 20, 60,
    180 s; the FEM with h and dt halved (level 1) comes 4 to 7 times closer (1.1e-8 to 2.4e-8 K),
    so what is left is the FEM's discretisation error, not a difference between the problems
    (the FEM's adiabatic edge at 1.2 m against the infinite medium here)."""
    worst = lc.compare_with_table()
    assert set(worst) == {(v, t) for v, cy in fc.VARIANTS.items() for t in cy.outputs}
    bad = {k: e for k, e in worst.items() if not e < 1e-6}
    assert not bad, bad
    # the comparison is not empty: the table holds every radius for every (variant, time)
    rows = fc.read_csv()
    for v, cy in fc.VARIANTS.items():
        n = sum(1 for row in rows if row[0] == v and row[1] == cy.outputs[0])
        assert n == len(fc.table_radii(cy))
