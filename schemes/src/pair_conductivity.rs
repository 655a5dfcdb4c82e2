//! The series conductance of a pair of particles across a phase interface (Patankar 1980,
//! Sec. 4.2-3; the jump coefficient of the ghost-fluid method, Liu, Fedkiw & Kang 2000,
//! J. Comput. Phys. 160:151). Where the interface cuts the pair, from the particles' own
//! phases, is [`crate::phase_interface`]'s.
//!
//! A pair of particles of different phases `i` (conductivity `k_i`) and `j` (`k_j`) at distance
//! `r` is cut by the interface into `d_i` on `i`'s side and `d_j` on `j`'s. Heat crossing it
//! meets the two resistances in series, so the pair's conductivity is
//!
//! ```text
//! K_ij = 2 (d_i + d_j) / (d_i / k_i + d_j / k_j)        [W/(m K)]
//! ```
//!
//! in the Cleary–Monaghan scaling (`K = 2 k` inside one phase). At the midpoint
//! (`d_i = d_j`) it is the harmonic form `4 k_i k_j / (k_i + k_j)`; off it, the harmonic form
//! is wrong by a factor of order one, in a layer one support wide: for air against water it is
//! 0.54 of the series value for a pair cut a quarter of the way from its air particle, and
//! 1.46 times it for one cut three quarters of the way. Written this way the two sides compute
//! the same bits (sums and products of the same operands in the same order), so pair
//! exchanges stay exactly antisymmetric.

/// The series pair conductivity `2 (d_i + d_j) / (d_i / k_i + d_j / k_j)` [W/(m K)] (module
/// doc); the same bits whichever side evaluates it. Zero when either phase does not conduct.
#[inline(always)]
pub fn series_conductivity(ki: f64, kj: f64, di: f64, dj: f64) -> f64 {
    if ki == 0.0 || kj == 0.0 {
        return 0.0;
    }
    2.0 * (di + dj) / (di / ki + dj / kj)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Series conductivity: the harmonic form at the midpoint, one phase's `2 k` when the other
    /// side's share vanishes, and the same bits from both sides.
    #[test]
    fn series_conductivity_limits_and_symmetry() {
        let (ka, kb) = (0.02587, 0.598);
        let mid = series_conductivity(ka, kb, 0.3, 0.3);
        assert!((mid - 4.0 * ka * kb / (ka + kb)).abs() < 1e-15);
        assert!((series_conductivity(ka, kb, 1e-12, 1.0) - 2.0 * kb).abs() < 1e-9);
        for (di, dj) in [(0.1, 0.7), (0.013, 2.2), (1.0, 1e-3)] {
            assert_eq!(series_conductivity(ka, kb, di, dj).to_bits(), series_conductivity(kb, ka, dj, di).to_bits());
        }
        assert_eq!(series_conductivity(0.0, kb, 0.5, 0.5), 0.0);
    }
}
