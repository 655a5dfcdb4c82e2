"""The depth of a particle inside its phase from its own-phase kernel fraction, and the series
pair conductivity across an interface: the definitions `elpmp-series` uses (the project's
`schemes/src/phase_interface.rs` and `pair_conductivity.rs` module docs), written again for the
second implementations of the particle schemes.

Next to a plane interface at depth s inside a particle's phase, the fraction of the M4 kernel's
volume on its own side is Phi(s/h) = 1/2 + int_0^{s/h} w1(x) dx, with
w1(x) = 2 int_x^2 f(q) q dq the kernel integrated over a plane (f the M4 shape, W = f/(pi h^3)).
The scheme tabulates Phi at 4096 points on [0, 2] and inverts the linearly interpolated table;
a fraction at most Phi(1e-3) gives the least depth 1e-3 h, a fraction at or above the table's
last value the kernel's reach 2h. A pair across the interface then has the conductivity
K = 2 (d_i + d_j) / (d_i / k_i + d_j / k_j) (the two sides in series; K = 2 k inside a phase).
"""

from __future__ import annotations

import numpy as np
from numpy.polynomial import polynomial as P

TABLE = 4096
MIN_DEPTH = 1e-3


def _phi(sigma: np.ndarray) -> np.ndarray:
    """Phi(sigma) exactly: w1 is a polynomial on [0, 1] and on [1, 2], integrated in closed form."""
    # f(q) q on the two pieces, as polynomial coefficients in q (lowest first)
    outer = P.polymul([0.0, 1.0], 0.25 * P.polypow([2.0, -1.0], 3))  # (2-q)^3 q / 4
    inner = P.polysub(outer, P.polymul([0.0, 1.0], P.polypow([1.0, -1.0], 3)))  # minus (1-q)^3 q
    F_out, F_in = P.polyint(outer), P.polyint(inner)
    # F(q) = int_0^q f(x) x dx, continuous at 1
    F1 = P.polyval(1.0, F_in)

    def F(q):
        return np.where(q < 1.0, P.polyval(q, F_in), F1 + P.polyval(q, F_out) - P.polyval(1.0, F_out))

    top = F1 + P.polyval(2.0, F_out) - P.polyval(1.0, F_out)
    # w1(x) = 2 (top - F(x)); its integral from 0 to s, piece by piece
    W_in = P.polyint(P.polysub([2.0 * top], 2.0 * F_in))
    W_out = P.polyint(P.polysub([2.0 * (top - F1 + P.polyval(1.0, F_out))], 2.0 * F_out))
    s = np.clip(sigma, 0.0, 2.0)
    lower = P.polyval(np.minimum(s, 1.0), W_in)
    upper = np.where(s > 1.0, P.polyval(s, W_out) - P.polyval(1.0, W_out), 0.0)
    return 0.5 + lower + upper


PHI = _phi(2.0 * np.arange(TABLE) / (TABLE - 1))


def fraction(sigma: float) -> float:
    """Phi(sigma) by linear interpolation of the table (sigma clamped to [0, 2])."""
    u = (min(max(sigma, 0.0), 2.0) / 2.0) * (TABLE - 1)
    k = min(int(np.floor(u)), TABLE - 2)
    w = u - k
    return PHI[k] + w * (PHI[k + 1] - PHI[k])


def depth(chi: np.ndarray) -> np.ndarray:
    """The depth sigma (in smoothing lengths) whose tabulated fraction is chi."""
    chi = np.asarray(chi, dtype=float)
    k = np.maximum(np.searchsorted(PHI, chi, side="left"), 1)
    k = np.minimum(k, TABLE - 1)
    lo, hi = PHI[k - 1], PHI[k]
    w = np.where(hi > lo, (chi - lo) / np.where(hi > lo, hi - lo, 1.0), 0.0)
    sigma = np.maximum(2.0 * ((k - 1) + w) / (TABLE - 1), MIN_DEPTH)
    sigma = np.where(chi >= PHI[-1], 2.0, sigma)
    return np.where(np.isnan(chi) | (chi <= fraction(MIN_DEPTH)), MIN_DEPTH, sigma)


def series_conductivity(ki, kj, di, dj):
    """2 (d_i + d_j) / (d_i / k_i + d_j / k_j) [W/(m K)]; zero where a phase does not conduct."""
    ki, kj = np.asarray(ki, dtype=float), np.asarray(kj, dtype=float)
    ok = (ki != 0.0) & (kj != 0.0)
    return np.where(ok, 2.0 * (di + dj) / (di / np.where(ok, ki, 1.0) + dj / np.where(ok, kj, 1.0)), 0.0)
