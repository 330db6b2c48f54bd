//! Where the lab finds the Mesa test vectors, so that `deferlight stability
//! --portable` reports the cases the tests check: the verification crate's
//! folder ([`deferlight_verify::mesa::vectors_dir`], which honours
//! `$DEFERLIGHT_SHARED_DIR`) and loader.
pub use deferlight_verify::mesa::{shared_dir, try_load_all, vectors_dir, MesaCase};
