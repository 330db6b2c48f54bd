//! Link-only crate: see `build.rs`. Depend on it next to `shaderc`.
#![no_std]
