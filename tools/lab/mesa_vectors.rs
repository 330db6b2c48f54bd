//! The Mesa test vectors (`tests/data/external/mesa-vectors`, or
//! `$DEFERLIGHT_SHARED_DIR/mesa-vectors`) as lighting inputs: the library's
//! tests' loader, shared so that `deferlight stability --portable` reports
//! the same cases the tests check.
#![allow(missing_docs)]
use std::path::{Path, PathBuf};

#[path = "../../tests/common/mesa.rs"]
mod cases;

pub use cases::{try_load_all, MesaCase};

/// The external reference data: `$DEFERLIGHT_SHARED_DIR`, by default the
/// source tree's vendored `tests/data/external`.
pub fn shared_dir() -> PathBuf {
    std::env::var_os("DEFERLIGHT_SHARED_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/data/external"))
}

/// The vector folder.
pub fn vectors_dir() -> PathBuf {
    cases::vectors_dir()
}
