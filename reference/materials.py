#!/usr/bin/env python3
"""Material properties from cantera's own data files, written as TOML for the Rust side.

Fluids, at one state (T, p; default 300 K, 101325 Pa):
- air: air.yaml, phase "air" (ideal gas, X = O2 0.21, N2 0.78, AR 0.01), mixture-averaged
  transport;
- water (liquid): liquidvapor.yaml, phase "liquid-water-IAPWS95" (IAPWS-95 equation of state)
  with cantera's water transport (Sengers & Watson 1986), as ``cantera.Water("IAPWS95")``;
- n-heptane vapour: nasa_gas.yaml, species "C7H16,n-heptane" (NASA7 polynomials, 200-1000 K)
  as an ideal gas. Cantera ships no transport parameters for n-heptane, so k and mu are not
  given (see the file's comments and reference/README.md). Below its saturation pressure the
  state is real vapour; above it (as at 300 K, 1 atm) it is a hypothetical ideal-gas state.

Usage:
  python reference/materials.py [--T 300] [--p 101325] [--out reference/data/materials.toml]
"""

from __future__ import annotations

import argparse
import math
import sys
import warnings
from pathlib import Path

import cantera as ct

HERE = Path(__file__).resolve().parent
DATA = HERE / "data" / "materials.toml"

KEYS = [  # key, unit, meaning
    ("rho", "kg/m^3", "density"),
    ("c_p", "J/(kg K)", "specific heat at constant pressure"),
    ("c_v", "J/(kg K)", "specific heat at constant volume"),
    ("k", "W/(m K)", "thermal conductivity"),
    ("mu", "Pa s", "dynamic viscosity"),
]

AIR_X = "O2:0.21, N2:0.78, AR:0.01"
HEPTANE = "C7H16,n-heptane"


def air(T: float, p: float) -> tuple[dict, list[str]]:
    g = ct.Solution("air.yaml", "air", transport_model="mixture-averaged")
    g.TPX = T, p, AIR_X
    props = dict(rho=g.density, c_p=g.cp_mass, c_v=g.cv_mass, k=g.thermal_conductivity,
                 mu=g.viscosity)
    notes = [
        'source: air.yaml, phase "air" (ideal gas, NASA7 thermo), '
        f"X = {AIR_X}; transport: mixture-averaged",
    ]
    return props, notes


def water(T: float, p: float) -> tuple[dict, list[str]]:
    w = ct.Water("IAPWS95")
    w.TP = T, p
    props = dict(rho=w.density, c_p=w.cp_mass, c_v=w.cv_mass, k=w.thermal_conductivity,
                 mu=w.viscosity)
    r = ct.Water("Reynolds")
    r.TP = T, p
    notes = [
        'source: liquidvapor.yaml, phase "liquid-water-IAPWS95" (IAPWS-95 equation of state),',
        "  transport: cantera's water model (Sengers & Watson 1986), i.e. cantera.Water(\"IAPWS95\")",
        f"  cross-check, liquidvapor.yaml phase \"water\" (Reynolds 1979): rho = {r.density:.6g},"
        f" c_p = {r.cp_mass:.6g}, c_v = {r.cv_mass:.6g}, k = {r.thermal_conductivity:.6g},"
        f" mu = {r.viscosity:.6g}",
    ]
    if w.phase_of_matter != "liquid":
        notes.append(f"  WARNING: the state is {w.phase_of_matter}, not liquid")
    return props, notes


def heptane(T: float, p: float) -> tuple[dict, list[str]]:
    sp = [s for s in ct.Species.list_from_file("nasa_gas.yaml") if s.name == HEPTANE]
    g = ct.ThermoPhase(thermo="ideal-gas", species=sp)
    g.TPX = T, p, {HEPTANE: 1.0}
    props = dict(rho=g.density, c_p=g.cp_mass, c_v=g.cv_mass)
    notes = [
        f'source: nasa_gas.yaml, species "{HEPTANE}" (NASA7, valid 200-1000 K), ideal gas',
        "k, mu: NOT AVAILABLE from cantera: none of its shipped data files has transport",
        "  (Lennard-Jones) parameters for n-heptane; the keys are left out on purpose",
    ]
    with warnings.catch_warnings():  # the mechanism's own NASA7 fits warn about other species
        warnings.simplefilter("ignore")
        m = ct.ThermoPhase("example_data/n-hexane-NUIG-2015.yaml", "gas")
    m.TPX = T, p, "NC7H16:1"
    notes.append(
        "  cross-check, example_data/n-hexane-NUIG-2015.yaml species NC7H16 (NASA7 from 300 K):"
        f" c_p = {m.cp_mass:.6g}, c_v = {m.cv_mass:.6g}"
    )
    f = ct.PureFluid("liquidvapor.yaml", "heptane")
    tc = f.critical_temperature
    if T < tc:
        f.TQ = T, 1.0
        psat = f.P
        notes.append(
            f'saturation pressure at {T:g} K: {psat:.6g} Pa (liquidvapor.yaml, pure fluid "heptane");'
        )
        if p > psat:
            notes.append(
                f"  p = {p:g} Pa is above it: real n-heptane is liquid here, and these values are"
                " those of the hypothetical ideal-gas vapour at (T, p)"
            )
        else:
            notes.append("  p is below it: the state is real vapour (treated as an ideal gas)")
    return props, notes


def fmt(v: float) -> str:
    if not math.isfinite(v):
        raise ValueError(f"non-finite property {v}")
    return repr(float(v))


def write(path: Path, T: float, p: float) -> str:
    lines = [
        "# Material properties from cantera's own data files.",
        f"# Written by reference/materials.py --T {T:g} --p {p:g} (cantera {ct.__version__}).",
        f"# State: T = {T:g} K, p = {p:g} Pa.",
        "# Keys: " + "; ".join(f"{k} [{u}] {m}" for k, u, m in KEYS) + ".",
        "# A key that cantera cannot provide for a fluid is left out, and a comment says so.",
    ]
    for table, fn in (("air", air), ("water", water), ("n-heptane", heptane)):
        props, notes = fn(T, p)
        lines.append("")
        lines.append(f"[{table}]")
        lines.extend(f"# {n}" for n in notes)
        for k, u, _ in KEYS:
            if k in props:
                lines.append(f"{k} = {fmt(props[k])}  # {u}")
    text = "\n".join(lines) + "\n"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return text


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--T", type=float, default=300.0, help="temperature [K]")
    ap.add_argument("--p", type=float, default=101325.0, help="pressure [Pa]")
    ap.add_argument("--out", default=str(DATA), help="TOML file to write")
    a = ap.parse_args(argv)
    sys.stdout.write(write(Path(a.out), a.T, a.p))
    return 0


if __name__ == "__main__":
    sys.exit(main())
