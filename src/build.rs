//! This build of elpmp-bench, by the bytes of its executable: another build (other scheme
//! code, another compiler) may give other bits, so a part file is merged and a summary is read
//! by `check CASE` only where the same build made it.

use anyhow::{Context, Result};

/// The running build: its executable's size and a hash of its bytes (read once a process).
pub fn identity() -> Result<String> {
    static ID: std::sync::OnceLock<std::result::Result<String, String>> = std::sync::OnceLock::new();
    ID.get_or_init(|| {
        use std::hash::{Hash, Hasher};
        let read = || -> Result<String> {
            let exe = std::env::current_exe().context("cannot find the running binary")?;
            let bytes = std::fs::read(&exe).with_context(|| format!("cannot read {}", exe.display()))?;
            let mut h = std::hash::DefaultHasher::new();
            bytes.hash(&mut h);
            Ok(format!("{} bytes, hash {:016x}", bytes.len(), h.finish()))
        };
        read().map_err(|e| format!("{e:#}"))
    })
    .clone()
    .map_err(anyhow::Error::msg)
}
