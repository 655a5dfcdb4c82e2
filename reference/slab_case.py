"""The slab case (paper Sec. 3.1) as the Rust side defines it: parameters, output times, analytic
reference.

Parameters are read from ``studies/slab.toml`` so that the reference follows the case file. The
analytic reference is the same formula as ``src/cases/slab.rs`` (docs/paper-notes.md §8): two
semi-infinite media in contact, plus the images of the adiabatic walls at x = 0 and x = L.
``Slab.params`` lists the case-file parameters that determine the FEM data, written into the
header of ``reference/data/slab_fem.csv`` as ``# param`` lines (see ``case_file.py``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.special import erf, erfc

import case_file

REPO = Path(__file__).resolve().parent.parent
CASE_FILE = REPO / "studies" / "slab.toml"


@dataclass(frozen=True)
class Material:
    name: str
    rho: float  # kg/m^3
    k: float  # W/(m K)
    c: float  # J/(kg K)

    @property
    def alpha(self) -> float:
        """Thermal diffusivity k/(rho c) [m^2/s], evaluated as the Rust side does."""
        return self.k / (self.rho * self.c)

    @property
    def effusivity(self) -> float:
        """sqrt(k rho c) [J/(m^2 K s^0.5)]."""
        return math.sqrt(self.k * self.rho * self.c)


@dataclass(frozen=True)
class Slab:
    length: float  # m
    x_i: float  # m, interface
    gas: Material
    liquid: Material
    t_gas: float  # K
    t_liquid: float  # K
    factor: float  # dt = factor dx^2 / alpha_max
    outputs: tuple[float, ...]  # s, nominal output times
    resolutions: tuple[int, ...]  # Nx
    # (dotted key, value) of every scalar case-file parameter the FEM data depends on; the
    # arrays time.outputs and study.resolutions are in the data's own columns
    params: tuple[tuple[str, object], ...] = ()

    def param_lines(self) -> list[str]:
        """The `# param` header lines of the FEM data file."""
        return [case_file.param_line(k, v) for k, v in self.params]

    @property
    def alpha_max(self) -> float:
        return max(self.gas.alpha, self.liquid.alpha)

    def dx(self, nx: int) -> float:
        return self.length / nx

    def dt(self, nx: int) -> float:
        """dt = factor dx^2 / alpha_max (Eq. 12 with docs/paper-notes.md §1), in the Rust evaluation order."""
        dx = self.dx(nx)
        return self.factor * dx * dx / self.alpha_max

    def output_steps(self, nx: int) -> list[int]:
        """n = round(t_out / dt), at least 1 (as src/study.rs)."""
        dt = self.dt(nx)
        return [max(1, int(round(t / dt))) for t in self.outputs]

    def output_times(self, nx: int) -> list[float]:
        """The times the run at Nx actually reaches, n dt (docs/paper-notes.md §4)."""
        dt = self.dt(nx)
        return [n * dt for n in self.output_steps(nx)]

    def all_output_times(self) -> list[float]:
        """Every distinct time any resolution of the study reaches, sorted."""
        ts = sorted({t for nx in self.resolutions for t in self.output_times(nx)})
        out: list[float] = []
        for t in ts:  # Nx = 60 and 120 reach the same times up to round-off
            if out and abs(t - out[-1]) <= 1e-9 * t:
                continue
            out.append(t)
        return out

    def particle_x(self, nx: int) -> np.ndarray:
        """Cell centres (i + 1/2) dx, i = 0..Nx-1: the particles' x for N_pc = 1 [m]."""
        return (np.arange(nx) + 0.5) * self.dx(nx)

    @property
    def contact_temperature(self) -> float:
        """T_c = (e_g T_g + e_l T_l)/(e_g + e_l), e = sqrt(k rho c) (docs/paper-notes.md §7) [K]."""
        eg, el = self.gas.effusivity, self.liquid.effusivity
        return (eg * self.t_gas + el * self.t_liquid) / (eg + el)

    def exact(self, x, t: float) -> np.ndarray:
        """Analytic reference T(x, t) [K] (docs/paper-notes.md §8; same formula as src/cases/slab.rs)."""
        x = np.asarray(x, dtype=float)
        if t <= 0.0:
            return np.where(x < self.x_i, self.t_gas, self.t_liquid)
        tc = self.contact_temperature
        sg = 2.0 * math.sqrt(self.gas.alpha * t)
        sl = 2.0 * math.sqrt(self.liquid.alpha * t)
        gas = tc + (self.t_gas - tc) * (erf((self.x_i - x) / sg) - erfc((self.x_i + x) / sg))
        liq = tc + (self.t_liquid - tc) * (
            erf((x - self.x_i) / sl) - erfc((2.0 * self.length - self.x_i - x) / sl)
        )
        return np.where(x < self.x_i, gas, liq)


# the scalar parameters of studies/slab.toml that determine the FEM solution, in the file's
# order (the materials of setup.gas and setup.liquid follow the setup keys)
SETUP_KEYS = ("setup.length_x", "setup.interface_x", "setup.gas", "setup.liquid", "setup.t_gas",
              "setup.t_liquid")
TIME_KEYS = ("time.rule", "time.factor")


def load(path: Path | str = CASE_FILE) -> Slab:
    """Read the slab case file (studies/slab.toml)."""
    path = Path(path)
    d = case_file.load(path)
    s = d["setup"]
    mats = d["materials"]

    def mat(name: str) -> Material:
        m = mats[name]
        return Material(name, float(m["rho"]), float(m["k"]), float(m["c"]))

    if d["time"]["rule"] != "diffusive":
        raise ValueError(f"{path}: time.rule must be \"diffusive\" for the slab")
    return Slab(
        length=float(s["length_x"]),
        x_i=float(s["interface_x"]),
        gas=mat(s["gas"]),
        liquid=mat(s["liquid"]),
        t_gas=float(s["t_gas"]),
        t_liquid=float(s["t_liquid"]),
        factor=float(d["time"]["factor"]),
        outputs=tuple(float(t) for t in d["time"]["outputs"]),
        resolutions=tuple(int(n) for n in d["study"]["resolutions"]),
        params=tuple(
            (k, case_file.get(d, k))
            for k in (*SETUP_KEYS, *case_file.material_keys(d, (s["gas"], s["liquid"])), *TIME_KEYS)
        ),
    )
