"""The `verify` thresholds that the second implementations of the schemes (fv_*.py, particles_*.py)
print with `--toml`, and the comparison of a case file's thresholds with what a script computes.

Two implementations of one discrete scheme agree to round-off or not at all, so every bound is
the script's value -+ TOL_PCT (in % of the case's temperature difference or amplitude), fixed
from that and not from a measurement.
"""

from __future__ import annotations

import math

import numpy as np

TOL_PCT = 1e-6
# the summary's metric and the key of norms() that holds it
METRICS = (("linf_final_pct", "linf_pct"), ("l2_final_pct", "l2_pct"))


def norms(err: np.ndarray, scale: float) -> dict:
    """L_inf and L_2 (the root mean square over the samples) of |T - T_ref| `err`, in % of
    `scale` [K], as the study's summary gives them."""
    return {
        "linf_pct": 100.0 * float(np.max(err)) / scale,
        "l2_pct": 100.0 * math.sqrt(float(np.mean(err * err))) / scale,
    }


def blocks(table: str, scheme: str, n: int, values: list[tuple[str, float]], script: str) -> str:
    """One `[[<table>]]` block per (metric, value): `table` is `threshold` or
    `variants.<v>.threshold`, `script` the file named in `why`."""
    out = []
    for metric, v in values:
        out.append(
            f"[[{table}]]\nkind = \"verify\"\nscheme = \"{scheme}\"\nresolution = {n}\n"
            f"metric = \"{metric}\"\nmin = {v - TOL_PCT:.9f}\nmax = {v + TOL_PCT:.9f}\n"
            f"why = \"an independent implementation of the scheme ({script}) gives {v:.9f} %; the two"
            f" agree to round-off or not at all: +-{TOL_PCT:g} %\"\n"
        )
    return "\n".join(out)


def mismatches(thresholds: list[dict], expected: dict[tuple[str, int, str], float]) -> list[str]:
    """What keeps `thresholds` (a case file's list, any kinds) from holding exactly one `verify`
    threshold per (scheme, resolution, metric) of `expected`, with the bounds the script's value
    -+ TOL_PCT as written (9 decimals): missing keys, extra or doubled ones, other bounds. The
    `verify` thresholds of schemes or metrics `expected` does not name are not this script's."""
    schemes = {k[0] for k in expected}
    metrics = {k[2] for k in expected}
    found: dict[tuple[str, int, str], tuple[float, float]] = {}
    problems = []
    for th in thresholds:
        if th.get("kind") != "verify" or th.get("scheme") not in schemes or th.get("metric") not in metrics:
            continue
        key = (th["scheme"], th.get("resolution"), th["metric"])
        if key in found:
            problems.append(f"two verify thresholds for {key}")
        found[key] = (th.get("min"), th.get("max"))
    for key in sorted(set(expected) - set(found), key=str):
        problems.append(f"no verify threshold for {key}")
    for key in sorted(set(found) - set(expected), key=str):
        problems.append(f"a verify threshold for {key}, which the script does not compute")
    for key, (lo, hi) in found.items():
        if key in expected:
            v = expected[key]
            if lo is None or hi is None or abs(lo - (v - TOL_PCT)) >= 1e-9 or abs(hi - (v + TOL_PCT)) >= 1e-9:
                problems.append(f"{key}: bounds [{lo}, {hi}], the script gives {v}")
    return problems
