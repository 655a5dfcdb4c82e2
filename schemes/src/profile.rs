//! Where a particle step's time goes, phase by phase (`elpmp-bench bench` prints it).
//!
//! A step of a particle scheme is its motion, then pair passes (each a binning of the
//! particles into the cell list, a neighbour-list build, and the pair evaluation over the
//! lists), then the update of the temperatures. A [`Profile`] keeps, for every phase and part
//! of a pass, the seconds spent and the pairs evaluated since [`Profile::start`]. It is off
//! until started and then costs a clock reading per part per cell slab; the numbers it times
//! are computed the same way whether it is on or off (the same bits).
//!
//! Every row is wall seconds. The list build and the pair evaluation of a pass run together,
//! block by block, on the thread pool: the pass loop's wall time is split between them in the
//! ratio of the seconds the threads spent in each (on one thread, what each took, the loop's
//! own bookkeeping shared between them in that ratio).

use std::time::Instant;

/// What part of a phase a row times.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Part {
    /// The whole phase (motion, closure moves, update).
    Whole,
    /// A pass's binning: the cell list, the particles copied into cell order and the sums
    /// copied back.
    Bin,
    /// A pass's neighbour lists.
    Lists,
    /// A pass's evaluation of its pairs over the lists.
    Pairs,
}

impl Part {
    pub fn name(self) -> &'static str {
        match self {
            Part::Whole => "",
            Part::Bin => "bin",
            Part::Lists => "lists",
            Part::Pairs => "pairs",
        }
    }
}

/// Seconds and pairs of one phase's part.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Row {
    /// The phase, named where it is run (`motion`, `exchange`, `second moment`, ...).
    pub phase: &'static str,
    pub part: Part,
    /// Wall seconds [s] (see the module doc for [`Part::Lists`] and [`Part::Pairs`]).
    pub secs: f64,
    /// Pairs evaluated ([`Part::Pairs`] only; zero otherwise).
    pub pairs: u64,
}

impl Row {
    /// `phase` or `phase: part`.
    pub fn label(&self) -> String {
        match self.part {
            Part::Whole => self.phase.to_string(),
            p => format!("{}: {}", self.phase, p.name()),
        }
    }
}

/// The phases timed since [`Self::start`], in the order first met.
#[derive(Clone, Debug, Default)]
pub struct Profile {
    on: bool,
    rows: Vec<Row>,
}

/// A clock reading if the profile is on (see [`Profile::stamp`]).
#[derive(Clone, Copy, Debug)]
pub struct Stamp(Option<Instant>);

impl Stamp {
    /// The seconds since the stamp, `None` if it was taken with the profile off.
    pub fn elapsed(self) -> Option<f64> {
        self.0.map(|t| t.elapsed().as_secs_f64())
    }
}

impl Profile {
    /// Forget what was timed and time from now on.
    pub fn start(&mut self) {
        self.on = true;
        self.rows.clear();
    }

    /// Stop timing (what was timed stays).
    pub fn stop(&mut self) {
        self.on = false;
    }

    pub fn is_on(&self) -> bool {
        self.on
    }

    /// A clock reading to pass to [`Self::since`] (none while off).
    pub fn stamp(&self) -> Stamp {
        Stamp(self.on.then(Instant::now))
    }

    /// Add the seconds since `s` to `phase`'s `part`.
    pub fn since(&mut self, phase: &'static str, part: Part, s: Stamp) {
        if let Some(secs) = s.elapsed() {
            self.add(phase, part, secs, 0);
        }
    }

    /// Add `secs` and `pairs` to `phase`'s `part` (nothing while off).
    pub fn add(&mut self, phase: &'static str, part: Part, secs: f64, pairs: u64) {
        if !self.on {
            return;
        }
        match self.rows.iter_mut().find(|r| r.phase == phase && r.part == part) {
            Some(r) => {
                r.secs += secs;
                r.pairs += pairs;
            }
            None => self.rows.push(Row { phase, part, secs, pairs }),
        }
    }

    /// The rows, in the order their phases were first met.
    pub fn rows(&self) -> &[Row] {
        &self.rows
    }

    /// The seconds of every row.
    pub fn total(&self) -> f64 {
        self.rows.iter().map(|r| r.secs).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn adds_to_the_phase_it_names_and_nothing_while_off() {
        let mut p = Profile::default();
        p.add("exchange", Part::Pairs, 1.0, 10);
        assert!(p.rows().is_empty(), "an unstarted profile times nothing");
        p.start();
        p.add("exchange", Part::Pairs, 1.0, 10);
        p.add("motion", Part::Whole, 0.5, 0);
        p.add("exchange", Part::Pairs, 2.0, 5);
        p.add("exchange", Part::Lists, 0.25, 0);
        let labels: Vec<String> = p.rows().iter().map(Row::label).collect();
        assert_eq!(labels, ["exchange: pairs", "motion", "exchange: lists"]);
        assert_eq!((p.rows()[0].secs, p.rows()[0].pairs), (3.0, 15));
        assert_eq!(p.total(), 3.75);
        p.stop();
        p.add("motion", Part::Whole, 9.0, 0);
        assert!(p.stamp().elapsed().is_none());
        assert_eq!(p.total(), 3.75, "a stopped profile keeps what it timed and adds nothing");
        p.start();
        assert!(p.rows().is_empty(), "start forgets the last profile");
    }
}
