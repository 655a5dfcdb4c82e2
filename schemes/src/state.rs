//! A scheme's state between steps, as plain named arrays, for a checkpoint of a run that is to
//! go on later ([`crate::Transport::state`], [`crate::Transport::restore`]).
//!
//! A state holds everything a scheme keeps from one step to the next that its later steps
//! read: the samples' positions and temperatures in their order, what it carries (a residual
//! velocity, a normalisation, a stable step), the counts of its last step. What a scheme
//! builds anew from its problem and parameters (kernels, tables) or from the samples at every
//! step (neighbour lists, sorted copies) is not in it: a scheme built again from the same
//! problem and parameters and given the state takes the steps it would have taken, bit for bit.
//! Floats are kept as their bits; a state refuses, naming the array, to restore one of another
//! scheme or of another size.

use crate::SchemeError;
use std::collections::BTreeMap;

/// Named arrays of reals, counts and bytes, and the scheme they belong to.
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct State {
    /// The scheme that made it ([`crate::Transport::name`]).
    pub scheme: String,
    pub reals: BTreeMap<String, Vec<f64>>,
    pub counts: BTreeMap<String, Vec<u64>>,
    pub bytes: BTreeMap<String, Vec<u8>>,
}

impl State {
    /// An empty state of `scheme`.
    pub fn new(scheme: &str) -> Self {
        State { scheme: scheme.to_string(), ..Default::default() }
    }

    /// With the reals `v` as `name`.
    pub fn real(mut self, name: &str, v: impl Into<Vec<f64>>) -> Self {
        self.reals.insert(name.to_string(), v.into());
        self
    }

    /// With the counts `v` as `name`.
    pub fn count(mut self, name: &str, v: impl Into<Vec<u64>>) -> Self {
        self.counts.insert(name.to_string(), v.into());
        self
    }

    /// With the bytes `v` as `name`.
    pub fn byte(mut self, name: &str, v: impl Into<Vec<u8>>) -> Self {
        self.bytes.insert(name.to_string(), v.into());
        self
    }

    /// Refuse a state of another scheme than `scheme`.
    pub fn expect(&self, scheme: &str) -> Result<(), SchemeError> {
        if self.scheme != scheme {
            return Err(SchemeError::Setup(format!("a state of scheme `{}` cannot restore `{scheme}`", self.scheme)));
        }
        Ok(())
    }

    /// Take the reals `name`, which must hold `len` values (any number with `None`).
    pub fn take_reals(&mut self, name: &str, len: Option<usize>) -> Result<Vec<f64>, SchemeError> {
        let v = self.reals.remove(name).ok_or_else(|| missing(&self.scheme, name))?;
        sized(&self.scheme, name, v, len)
    }

    /// Take the one real `name`.
    pub fn take_real(&mut self, name: &str) -> Result<f64, SchemeError> {
        Ok(self.take_reals(name, Some(1))?[0])
    }

    /// Take the counts `name`, which must hold `len` values (any number with `None`).
    pub fn take_counts(&mut self, name: &str, len: Option<usize>) -> Result<Vec<u64>, SchemeError> {
        let v = self.counts.remove(name).ok_or_else(|| missing(&self.scheme, name))?;
        sized(&self.scheme, name, v, len)
    }

    /// Take the bytes `name`, which must hold `len` values (any number with `None`).
    pub fn take_bytes(&mut self, name: &str, len: Option<usize>) -> Result<Vec<u8>, SchemeError> {
        let v = self.bytes.remove(name).ok_or_else(|| missing(&self.scheme, name))?;
        sized(&self.scheme, name, v, len)
    }
}

fn missing(scheme: &str, name: &str) -> SchemeError {
    SchemeError::Setup(format!("state of scheme `{scheme}`: no array `{name}`"))
}

fn sized<T>(scheme: &str, name: &str, v: Vec<T>, len: Option<usize>) -> Result<Vec<T>, SchemeError> {
    match len {
        Some(n) if v.len() != n => Err(SchemeError::Setup(format!(
            "state of scheme `{scheme}`: array `{name}` holds {} values, the scheme has {n}",
            v.len()
        ))),
        _ => Ok(v),
    }
}

/// A particle scheme's `[x, y, z]` per particle as one flat array, and back.
pub fn flatten3(v: &[[f64; 3]]) -> Vec<f64> {
    v.iter().flatten().copied().collect()
}

pub fn unflatten3(v: &[f64]) -> Vec<[f64; 3]> {
    v.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A state gives back what it was given; a missing array, a wrong size or another scheme
    /// is refused naming it.
    #[test]
    fn a_state_checks_what_it_restores() {
        let mut s = State::new("elpmp").real("t", vec![1.0, f64::NAN]).count("work", vec![3]).byte("phase", vec![0, 1]);
        s.expect("elpmp").unwrap();
        assert!(s.expect("sph").unwrap_err().to_string().contains("`elpmp` cannot restore `sph`"));
        let t = s.take_reals("t", Some(2)).unwrap();
        assert!(t[0] == 1.0 && t[1].is_nan());
        assert!(s.take_reals("t", Some(2)).unwrap_err().to_string().contains("no array `t`"));
        assert!(s.take_bytes("phase", Some(3)).unwrap_err().to_string().contains("array `phase` holds 2 values"));
        assert_eq!(s.take_counts("work", None).unwrap(), vec![3]);
        assert_eq!(unflatten3(&flatten3(&[[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]])), vec![[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]]);
    }
}
