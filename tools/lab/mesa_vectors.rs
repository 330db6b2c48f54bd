//! Where the lab finds the Mesa test vectors (`tests/data/external/mesa-vectors`,
//! or `$DEFERLIGHT_SHARED_DIR/mesa-vectors`), so that `deferlight stability
//! --portable` reports the cases the tests check, with the verification
//! crate's loader ([`deferlight_verify::mesa`]).
use std::path::{Path, PathBuf};

pub use deferlight_verify::mesa::{try_load_all, MesaCase};

/// The external reference data: `$DEFERLIGHT_SHARED_DIR`, by default the
/// source tree's vendored `tests/data/external`.
pub fn shared_dir() -> PathBuf {
    std::env::var_os("DEFERLIGHT_SHARED_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/data/external"))
}

/// The vector folder.
pub fn vectors_dir() -> PathBuf {
    shared_dir().join("mesa-vectors")
}
