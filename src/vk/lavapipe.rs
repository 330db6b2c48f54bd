//! Lavapipe's shader cache and `LP_NATIVE_VECTOR_WIDTH`.
//!
//! llvmpipe (Mesa 22.3) keys its on-disk shader cache by the driver's build,
//! LLVM's and the CPU's features, but not by the vector width that
//! `LP_NATIVE_VECTOR_WIDTH` sets. Code compiled at one width is loaded at
//! another: a vertex shader built eight lanes wide at 256 bits then runs at
//! 128 bits, where the draw module sized its vertex buffer for four, and
//! writes up to four vertices past the end of the heap block (the heap
//! corruption of `docs/lavapipe.md`). The remedy is a cache folder per width.
//!
//! Setting an environment variable is only sound while no other thread reads
//! the environment, so the library does not do it: [`cache_for_width`] says
//! what to set and [`use_cache_for_width`] sets it, which a program calls
//! at its start (the command-line program and the test harness do), and [`super::Context::new`] refuses a
//! lavapipe device whose width shares the default cache (a clear error
//! instead of a corrupted heap).
use std::ffi::OsString;
use std::path::PathBuf;

/// llvmpipe's vector width setting.
pub const ENV_VECTOR_WIDTH: &str = "LP_NATIVE_VECTOR_WIDTH";
/// Mesa's shader cache folder.
pub const ENV_CACHE_DIR: &str = "MESA_SHADER_CACHE_DIR";
/// Mesa's switch that turns the shader cache off.
pub const ENV_CACHE_DISABLE: &str = "MESA_SHADER_CACHE_DISABLE";

/// The width `LP_NATIVE_VECTOR_WIDTH` asks for, when it is set and the
/// shader cache is on in Mesa's default folder, which code of every width
/// shares. `None` when the variable is unset (the default width, which the
/// default folder is for), when the cache is off, or when the user chose
/// the cache folder.
pub fn shared_cache_width() -> Option<String> {
    let width = std::env::var(ENV_VECTOR_WIDTH).ok()?;
    let width = width.trim().to_string();
    if width.is_empty() || cache_disabled() {
        return None;
    }
    // The older name Mesa also reads.
    if [ENV_CACHE_DIR, "MESA_GLSL_CACHE_DIR"]
        .iter()
        .any(|v| std::env::var_os(v).is_some_and(|s| !s.is_empty()))
    {
        return None;
    }
    Some(width)
}

fn cache_disabled() -> bool {
    [ENV_CACHE_DISABLE, "MESA_GLSL_CACHE_DISABLE"]
        .iter()
        .any(|v| {
            std::env::var(v).is_ok_and(|s| {
                matches!(
                    s.trim().to_ascii_lowercase().as_str(),
                    "1" | "true" | "y" | "yes"
                )
            })
        })
}

/// The environment variable and value that give the current
/// `LP_NATIVE_VECTOR_WIDTH` a shader cache of its own
/// (`$XDG_CACHE_HOME/deferlight/lavapipe-<W>-bits`, else under
/// `$HOME/.cache`; the cache off where neither is set), or `None` when no
/// change is needed ([`shared_cache_width`]).
///
/// [`use_cache_for_width`] applies it.
pub fn cache_for_width() -> Option<(&'static str, OsString)> {
    let width = shared_cache_width()?;
    let base = std::env::var_os("XDG_CACHE_HOME")
        .filter(|s| !s.is_empty())
        .map(PathBuf::from)
        .or_else(|| {
            std::env::var_os("HOME")
                .filter(|s| !s.is_empty())
                .map(|h| PathBuf::from(h).join(".cache"))
        });
    let safe: String = width
        .chars()
        .filter(|c| c.is_ascii_alphanumeric())
        .collect();
    match base {
        Some(base) => Some((
            ENV_CACHE_DIR,
            base.join("deferlight")
                .join(format!("lavapipe-{safe}-bits"))
                .into_os_string(),
        )),
        None => Some((ENV_CACHE_DISABLE, OsString::from("true"))),
    }
}

/// Sets [`cache_for_width`]'s variable, if any, and returns it (the folder
/// created; the cache off where it cannot be): a program
/// calls this at its start, before it loads Vulkan.
///
/// # Safety
///
/// No other thread may read or write the environment meanwhile (C's
/// `getenv` included: a Vulkan driver's threads read it), as for
/// [`std::env::set_var`].
pub unsafe fn use_cache_for_width() -> Option<(&'static str, OsString)> {
    let mut change = cache_for_width()?;
    // Mesa creates the cache folder's last component only.
    if change.0 == ENV_CACHE_DIR && std::fs::create_dir_all(&change.1).is_err() {
        change = (ENV_CACHE_DISABLE, OsString::from("true"));
    }
    std::env::set_var(change.0, &change.1);
    Some(change)
}

/// The error [`super::Context::new`] returns for a lavapipe device whose
/// width shares the default shader cache.
pub(crate) fn shared_cache_error(width: &str) -> String {
    format!(
        "lavapipe with {ENV_VECTOR_WIDTH}={width} shares Mesa's default shader cache with \
         other widths, and Mesa 22.3 reuses code compiled for another width, which corrupts \
         the heap: set {ENV_CACHE_DIR} to a folder for this width, or \
         {ENV_CACHE_DISABLE}=true (the deferlight program and its tests do this themselves; \
         docs/lavapipe.md)"
    )
}
