//! A part file: the raw results of one job of a split study ([`crate::plan`]), enough for
//! `merge` to rebuild every file of the study as one process writes it.
//!
//! The format is CBOR (RFC 8949) of [`Part`]: binary, and a float is written at the narrowest
//! width that holds its bits unchanged, so every `f64` (NaN and its payload, -0.0) reads back
//! bit for bit. A part also records what it was made from: the build of elpmp-bench, the case
//! name, the case file's text, the study's schemes, resolutions and overrides, so that `merge`
//! can refuse parts that do not belong together.

use crate::study::Run;
use anyhow::{anyhow, bail, Context, Result};
use std::path::Path;

/// What the first field of every part file says (a part of another format is refused).
pub const FORMAT: &str = "elpmp-bench part 2";

#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Part {
    pub format: String,
    /// The build that ran the job ([`crate::build::identity`]).
    pub binary: String,
    /// The case's name (`slab`, `mixing_layer-coarse`).
    pub case: String,
    /// The case as the study was given it (`slab`, `studies/slab.toml`).
    pub case_spec: String,
    /// The case file's text when the part was made.
    pub case_text: String,
    /// The whole study's scheme labels, resolutions and `--param` overrides.
    pub schemes: Vec<String>,
    pub resolutions: Vec<usize>,
    pub params: Vec<String>,
    /// This part's job ([`crate::study::job_id`]).
    pub job: String,
    pub runs: Vec<Run>,
}

/// Write a part file atomically (creating its folder).
pub fn write(path: &Path, part: &Part) -> Result<()> {
    if let Some(dir) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    }
    let mut bytes = Vec::new();
    ciborium::into_writer(part, &mut bytes).map_err(|e| anyhow!("{}: cannot encode the part: {e}", path.display()))?;
    crate::report::write_atomic(path, &bytes)
}

/// Read a part file; an unreadable file, another format or a damaged one is refused naming it.
pub fn read(path: &Path) -> Result<Part> {
    let bytes = std::fs::read(path).with_context(|| format!("cannot read part file {}", path.display()))?;
    // the format tag first, so that a part of another version is named as such
    #[derive(serde::Deserialize)]
    struct Tag {
        format: String,
    }
    let tag: Tag = ciborium::from_reader(&bytes[..])
        .map_err(|e| anyhow!("{}: not a part file of `study --only` ({})", path.display(), cbor_error(e)))?;
    if tag.format != FORMAT {
        bail!("{}: a part file of format `{}`; this binary reads `{FORMAT}`", path.display(), tag.format);
    }
    ciborium::from_reader(&bytes[..]).map_err(|e| anyhow!("{}: damaged part file ({})", path.display(), cbor_error(e)))
}

/// A decoding error in words (the decoder's own text is its debug form).
pub fn cbor_error(e: ciborium::de::Error<std::io::Error>) -> String {
    use ciborium::de::Error;
    let at = |o: Option<usize>| o.map_or(String::new(), |o| format!(" at byte {o}"));
    match e {
        Error::Io(e) => format!("cannot be read: {e}"),
        Error::Syntax(o) => format!("not CBOR{}", at(Some(o))),
        Error::Semantic(o, msg) => format!("{msg}{}", at(o)),
        Error::RecursionLimitExceeded => "nested too deeply".into(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn part_with(runs: Vec<Run>) -> Part {
        Part {
            format: FORMAT.into(),
            binary: String::new(),
            case: "slab".into(),
            case_spec: "slab".into(),
            case_text: String::new(),
            schemes: vec!["sph".into()],
            resolutions: vec![30],
            params: Vec::new(),
            job: "sph@30".into(),
            runs,
        }
    }

    /// A real run, with awkward floats planted (NaN with a payload, -0.0, a subnormal, one
    /// that needs all 64 bits), reads back with every f64 bit for bit: compared through the
    /// bits of the whole run's debug text and of each planted value.
    #[test]
    fn a_part_round_trips_every_float_bit_for_bit() {
        let case = crate::case::load("slab").unwrap();
        let runs = case.select_schemes(Some(&["sph".to_string()])).unwrap();
        let mut run = crate::study::run_all(&case, &runs, &[30], 24.0, None).unwrap().remove(0);
        let planted = [f64::from_bits(0x7ff8_0000_dead_beef), -0.0, 5e-324, 0.1 + 0.2, 1.0 / 3.0];
        run.rows[1].linf_pct = planted[0];
        run.rows[1].l2_pct = planted[1];
        run.outputs[1].snapshot.t[0] = planted[2];
        run.consistency[0].2.max = planted[3];
        run.wall_s = planted[4];
        assert!(!run.consistency.is_empty() && run.outputs[1].field.is_none());
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("sub/sph@30.part");
        write(&path, &part_with(vec![run.clone()])).unwrap();
        let back = read(&path).unwrap().runs.remove(0);
        let got = [
            back.rows[1].linf_pct,
            back.rows[1].l2_pct,
            back.outputs[1].snapshot.t[0],
            back.consistency[0].2.max,
            back.wall_s,
        ];
        for (a, b) in planted.iter().zip(got) {
            assert_eq!(a.to_bits(), b.to_bits());
        }
        assert_eq!(format!("{run:?}"), format!("{back:?}"));
    }

    /// A mesh field (an `Array2`) survives with its shape and bits.
    #[test]
    fn a_mesh_field_round_trips() {
        let case = crate::case::load("slab").unwrap();
        let runs = case.select_schemes(Some(&["upwind".to_string()])).unwrap();
        let mut run = crate::study::run_all(&case, &runs, &[30], 24.0, None).unwrap().remove(0);
        let field =
            ndarray::Array2::from_shape_fn((3, 2), |(i, j)| if i == 1 { f64::NAN } else { (i * 2 + j) as f64 / 7.0 });
        run.outputs[0].field = Some(field.clone());
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("p.part");
        write(&path, &part_with(vec![run])).unwrap();
        let back = read(&path).unwrap().runs.remove(0).outputs.remove(0).field.unwrap();
        assert_eq!(back.dim(), (3, 2));
        assert!(back.iter().zip(&field).all(|(a, b)| a.to_bits() == b.to_bits()));
    }

    /// Not a part, another format, a truncated part: refused naming the file.
    #[test]
    fn a_bad_part_file_is_refused_naming_it() {
        let dir = tempfile::tempdir().unwrap();
        let junk = dir.path().join("junk.part");
        std::fs::write(&junk, b"hello").unwrap();
        let e = format!("{:#}", read(&junk).unwrap_err());
        assert!(e.contains("junk.part") && e.contains("not a part file"), "{e}");
        let other = dir.path().join("other.part");
        let mut p = part_with(Vec::new());
        p.format = "elpmp-bench part 0".into();
        write(&other, &p).unwrap();
        let e = format!("{:#}", read(&other).unwrap_err());
        assert!(e.contains("other.part") && e.contains("format `elpmp-bench part 0`"), "{e}");
        let cut = dir.path().join("cut.part");
        write(&cut, &part_with(Vec::new())).unwrap();
        let bytes = std::fs::read(&cut).unwrap();
        std::fs::write(&cut, &bytes[..bytes.len() - 3]).unwrap();
        let e = format!("{:#}", read(&cut).unwrap_err());
        assert!(e.contains("cut.part"), "{e}");
    }
}
