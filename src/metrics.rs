//! Every metric, computed from a scheme's [`Samples`] by the same code for every scheme.
//!
//! - accuracy: `L_inf = max_i |T_i - T(x_i, t)|` and `L_2 = sqrt(mean_i (T_i - T(x_i, t))^2)`
//!   over the sample points, in % of the case's temperature difference (Eq. 14), also per phase;
//! - boundedness: `overshoot = max(0, max T - T_max, T_min - min T)` against the physical bounds;
//! - conservation: `|E - E_0| / |E_0|` with `E = sum_i w_i T_i` (compensated sum);
//! - dissipation: the heat-capacity-weighted variance `sum w (T - mean)^2 / sum w`, against the
//!   same of the reference at the same points.

use schemes::{compensated_sum, Samples};

/// Metric names a threshold may use (one registry, read by the case-file check and `check`).
pub const SUMMARY_METRICS: &[&str] = &[
    "linf_final_pct",
    "l2_final_pct",
    "energy_drift_max",
    "overshoot_max_k",
    "order_linf",
    "variance_ratio_final",
    "consistency_max",
    "linf_second_final_pct",
    "linf_interface_final_pct",
    "flow_divergence_max",
];

/// Error norms at one time.
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct Norms {
    /// [% of delta T]
    pub linf_pct: f64,
    /// [% of delta T]
    pub l2_pct: f64,
    /// L_inf per phase [% of delta T] (NaN for a phase with no sample).
    pub linf_phase_pct: Vec<f64>,
    /// Weighted variance of the samples [K^2].
    pub variance: f64,
    /// Weighted variance of the reference at the same points [K^2].
    pub variance_exact: f64,
    /// L_inf over the samples near the interface [% of delta T] (NaN when not measured).
    pub linf_interface_pct: f64,
}

/// Total heat content `sum w T` [J] (relative to 0 K).
pub fn energy(s: &Samples) -> f64 {
    compensated_sum(s.w.iter().zip(s.t).map(|(w, t)| w * t))
}

pub fn min_max(t: &[f64]) -> (f64, f64) {
    t.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)))
}

/// Overshoot beyond the bounds [K] (0 inside).
pub fn overshoot(min: f64, max: f64, bounds: (f64, f64)) -> f64 {
    (max - bounds.1).max(bounds.0 - min).max(0.0)
}

/// Heat-capacity-weighted variance `sum w (T - mean)^2 / sum w` [K^2].
pub fn weighted_variance(w: &[f64], t: &[f64]) -> f64 {
    let sw = compensated_sum(w.iter().cloned());
    let mean = compensated_sum(w.iter().zip(t).map(|(a, b)| a * b)) / sw;
    compensated_sum(w.iter().zip(t).map(|(a, b)| a * (b - mean) * (b - mean))) / sw
}

/// Heat-capacity fraction of the mixed fluid, `0.05 < Z < 0.95` with `Z = (T - T_min) /
/// (T_max - T_min)` scaled to the physical bounds.
pub fn mixed_fraction(s: &Samples, bounds: (f64, f64)) -> f64 {
    let span = bounds.1 - bounds.0;
    if span <= 0.0 {
        return f64::NAN;
    }
    let mixed = compensated_sum(s.w.iter().zip(s.t).filter_map(|(w, t)| {
        let z = (t - bounds.0) / span;
        (z > 0.05 && z < 0.95).then_some(*w)
    }));
    mixed / compensated_sum(s.w.iter().cloned())
}

impl Norms {
    /// For a case without a reference: no error norms, and the variance `variance` [K^2]
    /// compared with the initial one `variance0`.
    pub fn unreferenced(variance: f64, variance0: f64, n_phase: usize) -> Self {
        Norms {
            linf_pct: f64::NAN,
            l2_pct: f64::NAN,
            linf_phase_pct: vec![f64::NAN; n_phase],
            variance,
            variance_exact: variance0,
            linf_interface_pct: f64::NAN,
        }
    }
}

/// L_inf and L_2 only (every step).
pub fn error_pct(s: &Samples, exact: &[f64], delta_t: f64) -> (f64, f64) {
    let mut linf = 0.0f64;
    let mut sq = 0.0;
    for (t, e) in s.t.iter().zip(exact) {
        let d = (t - e).abs();
        linf = linf.max(d);
        sq += d * d;
    }
    let l2 = (sq / s.len().max(1) as f64).sqrt();
    (100.0 * linf / delta_t, 100.0 * l2 / delta_t)
}

/// All norms (at output times); `near` marks the samples near an interface, if any.
pub fn norms(s: &Samples, exact: &[f64], delta_t: f64, n_phase: usize, near: Option<&[bool]>) -> Norms {
    let (linf_pct, l2_pct) = error_pct(s, exact, delta_t);
    let mut per = vec![f64::NAN; n_phase];
    for i in 0..s.len() {
        let p = s.phase[i] as usize;
        let d = 100.0 * (s.t[i] - exact[i]).abs() / delta_t;
        per[p] = if per[p].is_nan() { d } else { per[p].max(d) };
    }
    Norms {
        linf_pct,
        l2_pct,
        linf_phase_pct: per,
        variance: weighted_variance(s.w, s.t),
        variance_exact: weighted_variance(s.w, exact),
        linf_interface_pct: near.map_or(f64::NAN, |m| {
            (0..s.len()).filter(|&i| m[i]).map(|i| 100.0 * (s.t[i] - exact[i]).abs() / delta_t).fold(f64::NAN, f64::max)
        }),
    }
}

/// Observed order between two resolutions: `log(e_coarse / e_fine) / log(dx_coarse / dx_fine)`.
pub fn observed_order(e_coarse: f64, e_fine: f64, dx_coarse: f64, dx_fine: f64) -> f64 {
    (e_coarse / e_fine).ln() / (dx_coarse / dx_fine).ln()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn samples<'a>(t: &'a [f64], w: &'a [f64], ph: &'a [u8]) -> Samples<'a> {
        Samples { x: t, y: t, z: t, t, w, phase: ph }
    }

    #[test]
    fn norms_of_a_known_error() {
        let t = [1.0, 2.0, 3.0, 4.0];
        let e = [1.0, 2.5, 3.0, 3.0];
        let w = [1.0; 4];
        let ph = [0, 0, 1, 1];
        let n = norms(&samples(&t, &w, &ph), &e, 2.0, 2, Some(&[false, true, false, false]));
        assert!((n.linf_pct - 50.0).abs() < 1e-12);
        assert!((n.l2_pct - 100.0 * (1.25f64 / 4.0).sqrt() / 2.0).abs() < 1e-12);
        assert!((n.linf_phase_pct[0] - 25.0).abs() < 1e-12);
        assert!((n.linf_phase_pct[1] - 50.0).abs() < 1e-12);
        assert!((n.variance - 1.25).abs() < 1e-12);
        assert!((n.linf_interface_pct - 25.0).abs() < 1e-12);
    }

    #[test]
    fn overshoot_and_order() {
        assert_eq!(overshoot(300.0, 301.0, (300.0, 301.0)), 0.0);
        assert!((overshoot(299.5, 301.0, (300.0, 301.0)) - 0.5).abs() < 1e-12);
        assert!((overshoot(300.0, 301.25, (300.0, 301.0)) - 0.25).abs() < 1e-12);
        assert!((observed_order(4.0, 1.0, 2.0, 1.0) - 2.0).abs() < 1e-12);
    }
}
