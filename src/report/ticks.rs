//! Axis ticks and their labels, written as people write numbers: `0.98`, `0.20`, `300.5`,
//! `2.5e-13` on linear axes (every label of an axis with the same decimals, from the tick
//! step), `0.01`, `1`, `1000`, `1e-3`, `1e4` at the decades of a log axis; never `1.000e0`.

/// Where an axis runs, its labelled ticks, its unlabelled minor ticks, and how it labels them.
#[derive(Clone, Debug)]
pub struct Axis {
    pub lo: f64,
    pub hi: f64,
    pub ticks: Vec<f64>,
    pub minor: Vec<f64>,
    /// The step of linear ticks (None: labels at decades, or at 1-2-5 within them).
    step: Option<f64>,
}

/// The nice step (1, 2 or 5 times a power of ten) nearest above `span / n`.
fn nice_step(span: f64, n: usize) -> f64 {
    let raw = span / n.max(1) as f64;
    let p = 10f64.powf(raw.log10().floor());
    let m = raw / p;
    let nice = if m <= 1.0 + 1e-9 {
        1.0
    } else if m <= 2.0 + 1e-9 {
        2.0
    } else if m <= 5.0 + 1e-9 {
        5.0
    } else {
        10.0
    };
    nice * p
}

/// The exponent of the decade of `v > 0`, rounded where `v` is a decade to within rounding.
fn decade_of(v: f64) -> i32 {
    let e = v.log10();
    if (e - e.round()).abs() < 1e-9 {
        e.round() as i32
    } else {
        e.floor() as i32
    }
}

impl Axis {
    /// A linear axis over `[lo, hi]` with about `n` ticks at a 1-2-5 step.
    pub fn linear(lo: f64, hi: f64, n: usize) -> Self {
        let (lo, hi) = if hi > lo { (lo, hi) } else { (lo - 0.5 * lo.abs().max(1.0), hi + 0.5 * hi.abs().max(1.0)) };
        let step = nice_step(hi - lo, n);
        let first = (lo / step - 1e-9).ceil() as i64;
        let last = (hi / step + 1e-9).floor() as i64;
        let ticks = (first..=last).map(|k| k as f64 * step).collect();
        Axis { lo, hi, ticks, minor: Vec::new(), step: Some(step) }
    }

    /// A log axis over `[lo, hi]` (both positive): labelled at the decades when it holds at
    /// least two, at 1, 2 and 5 times them when that gives at least three ticks, and otherwise
    /// at linear 1-2-5 steps (an axis narrower than a factor of about 2.5).
    pub fn log(lo: f64, hi: f64) -> Self {
        let decades: Vec<f64> = (decade_of(lo)..=decade_of(hi) + 1).map(|e| 10f64.powi(e)).collect();
        let within = |v: &f64| *v >= lo * (1.0 - 1e-9) && *v <= hi * (1.0 + 1e-9);
        let minor: Vec<f64> =
            decades.iter().flat_map(|d| (2..10).map(move |m| m as f64 * d)).filter(|v| within(v)).collect();
        let labelled: Vec<f64> = decades.iter().copied().filter(within).collect();
        if labelled.len() >= 2 {
            return Axis { lo, hi, ticks: labelled, minor, step: None };
        }
        let one_two_five: Vec<f64> =
            decades.iter().flat_map(|d| [1.0, 2.0, 5.0].map(|m| m * d)).filter(within).collect();
        if one_two_five.len() >= 3 {
            return Axis { lo, hi, ticks: one_two_five, minor, step: None };
        }
        let linear = Axis::linear(lo, hi, 5);
        Axis { lo, hi, ticks: linear.ticks, minor: Vec::new(), step: linear.step }
    }

    /// A log axis widened to the decades that enclose `[lo, hi]`, labelled at the decades only
    /// (the convergence figure).
    pub fn log_decades(lo: f64, hi: f64) -> Self {
        let (a, mut b) = (decade_of(lo), decade_of(hi));
        if 10f64.powi(b) < hi * (1.0 - 1e-9) {
            b += 1;
        }
        let b = b.max(a + 1);
        let (lo, hi) = (10f64.powi(a), 10f64.powi(b));
        let ticks = (a..=b).map(|e| 10f64.powi(e)).collect();
        let minor = (a..b).flat_map(|e| (2..10).map(move |m| m as f64 * 10f64.powi(e))).collect();
        Axis { lo, hi, ticks, minor, step: None }
    }

    /// The label of tick `v`.
    pub fn label(&self, v: f64) -> String {
        match self.step {
            Some(step) => linear_label(v, step),
            None => log_label(v),
        }
    }
}

/// A tick of a linear axis whose ticks are `step` apart: fixed decimals from the step, or, for
/// an axis of very small or very large numbers, a short mantissa and an exponent.
pub fn linear_label(v: f64, step: f64) -> String {
    let v = if v.abs() < 1e-9 * step { 0.0 } else { v };
    let big = v.abs().max(step);
    if step >= 1e-3 && big < 1e5 {
        let decimals = (-(step.log10() + 1e-9).floor()).max(0.0) as usize;
        return format!("{v:.decimals$}");
    }
    if v == 0.0 {
        return "0".into();
    }
    let e = decade_of(v.abs());
    let digits = (e - decade_of(step)).max(0) as usize;
    mantissa_exponent(v, e, digits)
}

/// `m e` with `digits` decimals in the mantissa, trailing zeros dropped: `2.5e-13`, `1e4`.
fn mantissa_exponent(v: f64, e: i32, digits: usize) -> String {
    let m = format!("{:.digits$}", v / 10f64.powi(e));
    let m = if m.contains('.') { m.trim_end_matches('0').trim_end_matches('.').to_string() } else { m };
    format!("{m}e{e}")
}

/// A tick of a log axis: a decade from 0.01 to 1000 as is (`0.01`, `1`, `1000`), any other as
/// `1e-3`, `1e4`; 2 and 5 times a decade alike (`0.2`, `50`, `5e-3`).
pub fn log_label(v: f64) -> String {
    if !(v > 0.0 && v.is_finite()) {
        return format!("{v}");
    }
    let e = decade_of(v);
    let m = v / 10f64.powi(e);
    let digits = if (m - m.round()).abs() < 1e-6 { 0 } else { 1 };
    if (-2..=3).contains(&e) {
        let decimals = (-e).max(0) as usize + digits;
        format!("{v:.decimals$}")
    } else {
        mantissa_exponent(v, e, digits)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn labels(a: &Axis) -> Vec<String> {
        a.ticks.iter().map(|&v| a.label(v)).collect()
    }

    #[test]
    fn linear_labels_share_the_decimals_of_their_step() {
        assert_eq!(labels(&Axis::linear(0.9, 1.0, 5)), ["0.90", "0.92", "0.94", "0.96", "0.98", "1.00"]);
        assert_eq!(labels(&Axis::linear(0.0, 1.0, 5)), ["0.0", "0.2", "0.4", "0.6", "0.8", "1.0"]);
        assert_eq!(
            labels(&Axis::linear(0.0, 0.5, 10)),
            ["0.00", "0.05", "0.10", "0.15", "0.20", "0.25", "0.30", "0.35", "0.40", "0.45", "0.50"]
        );
        assert_eq!(labels(&Axis::linear(299.95, 301.05, 5)), ["300.0", "300.5", "301.0"]);
        assert_eq!(labels(&Axis::linear(299.95, 301.05, 10)), ["300.0", "300.2", "300.4", "300.6", "300.8", "301.0"]);
        assert_eq!(labels(&Axis::linear(0.0, 700.0, 7)), ["0", "100", "200", "300", "400", "500", "600", "700"]);
        assert_eq!(labels(&Axis::linear(-0.3, 0.3, 6)), ["-0.3", "-0.2", "-0.1", "0.0", "0.1", "0.2", "0.3"]);
    }

    #[test]
    fn tiny_and_huge_linear_ticks_take_a_short_exponent() {
        assert_eq!(labels(&Axis::linear(0.0, 2e-13, 4)), ["0", "5e-14", "1e-13", "1.5e-13", "2e-13"]);
        assert_eq!(labels(&Axis::linear(0.0, 3e5, 3)), ["0", "1e5", "2e5", "3e5"]);
        assert_eq!(linear_label(2.5e-4, 5e-5), "2.5e-4");
    }

    #[test]
    fn log_axes_are_labelled_at_the_decades() {
        let a = Axis::log(2e-4, 30.0);
        assert_eq!(labels(&a), ["1e-3", "0.01", "0.1", "1", "10"]);
        assert!(a.minor.contains(&2e-4) && a.minor.iter().all(|m| (2e-4..=30.0).contains(m)));
        assert_eq!(labels(&Axis::log(5e4, 2e6)), ["1e5", "1e6"]);
        // under two decades: 1-2-5, then linear steps
        assert_eq!(labels(&Axis::log(0.15, 3.0)), ["0.2", "0.5", "1", "2"]);
        assert_eq!(labels(&Axis::log(0.85, 1.05)), ["0.85", "0.90", "0.95", "1.00", "1.05"]);
    }

    #[test]
    fn the_convergence_axes_are_whole_decades() {
        let a = Axis::log_decades(0.0125 / 1.2, 0.05 * 1.2);
        assert_eq!((a.lo, a.hi), (0.01, 0.1));
        assert_eq!(labels(&a), ["0.01", "0.1"]);
        assert_eq!(labels(&Axis::log_decades(2e-5, 3e-4)), ["1e-5", "1e-4", "1e-3"]);
        let a = Axis::log_decades(0.06, 2.4);
        assert_eq!(labels(&a), ["0.01", "0.1", "1", "10"]);
        assert_eq!(a.minor.len(), 3 * 8);
    }

    #[test]
    fn no_label_is_in_the_machine_exponent_form() {
        for a in
            [Axis::linear(0.0, 1.0, 5), Axis::log(1e-6, 1e3), Axis::log_decades(3e-3, 7.0), Axis::linear(0.0, 1e-12, 5)]
        {
            for l in labels(&a) {
                assert!(!l.contains("e0") && !l.contains(".000") && !l.contains("e+"), "{l}");
            }
        }
    }
}
