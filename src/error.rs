//! The crate's one error type. Variants are the things a caller can act on:
//! a bad input file (with the file and the field), no usable Vulkan device, a
//! failed Vulkan call or allocation, a shader that does not compile, an
//! argument out of range, something the renderer was not built for, a device
//! limit, I/O and image encoding. Broken internal invariants
//! are panics, not variants.
use std::path::PathBuf;

use ash::vk;

/// Result alias used across the crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Everything that can go wrong, with enough context to say where.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A scene file (or a glTF file it names) is invalid: `field` is a JSON-path
    /// like `lights[2].attenuation` or a glTF path like `meshes[0].primitives[1]`.
    #[error("{}: {field}: {reason}", file.display())]
    Scene {
        /// The file at fault.
        file: PathBuf,
        /// The field at fault.
        field: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        #[source]
        source: std::io::Error,
    },
    /// An image could not be decoded or encoded.
    #[error("{}: {reason}", path.display())]
    Image {
        /// The image file (or the glTF that embeds it).
        path: PathBuf,
        /// What failed.
        reason: String,
    },
    /// The Vulkan loader or driver is missing, or no device fits.
    #[error("no usable Vulkan device: {0}")]
    NoDevice(String),
    /// The device lacks a feature, format or limit this crate needs.
    #[error("the Vulkan device lacks {0}")]
    MissingFeature(String),
    /// A Vulkan call failed.
    #[error("Vulkan call {call} failed: {result}")]
    Vulkan {
        /// The function that failed.
        call: &'static str,
        /// Its result code.
        result: vk::Result,
    },
    /// GPU memory allocation failed (out of memory, or no memory type fits).
    #[error("GPU memory allocation failed: {what}: {reason}")]
    Allocation {
        /// What was being allocated (the object's debug name).
        what: String,
        /// The allocator's reason.
        reason: String,
    },
    /// A shader variant failed to compile at run time.
    #[error("compiling glsl/{file}: {log}")]
    ShaderCompile {
        /// The shader, under `glsl/`.
        file: String,
        /// shaderc's log (file, line and message).
        log: String,
    },
    /// An argument the caller passed is out of range or does not match what
    /// it goes with: `argument` names it (`epsilon`, `inputs.slot`,
    /// `lighting.lights[2].position`, ...), `reason` says what is wrong.
    #[error("{argument}: {reason}")]
    InvalidArgument {
        /// The argument at fault, as the function's signature names it.
        argument: String,
        /// What is wrong with it.
        reason: String,
    },
    /// The renderer (or pass) was built without what this asks for:
    /// lighting that a specialized pipeline compiled out, a float32 read of
    /// a packed G-buffer, many-light settings in GL mode, more lights than
    /// the pass holds. Build one that has it.
    #[error("{0}")]
    Unsupported(String),
    /// A size beyond what the device allows (an image side above its
    /// limit).
    #[error("{what} exceeds the limit {limit} of {device}")]
    DeviceLimit {
        /// What was asked for (`resolution 40000x100`).
        what: String,
        /// The device's limit.
        limit: String,
        /// The device's name.
        device: String,
    },
}

impl Error {
    /// Shorthand for a [`Error::Scene`].
    pub fn scene(
        file: impl Into<PathBuf>,
        field: impl Into<String>,
        reason: impl Into<String>,
    ) -> Self {
        Error::Scene {
            file: file.into(),
            field: field.into(),
            reason: reason.into(),
        }
    }

    /// Shorthand for an [`Error::InvalidArgument`].
    pub fn invalid(argument: impl Into<String>, reason: impl Into<String>) -> Self {
        Error::InvalidArgument {
            argument: argument.into(),
            reason: reason.into(),
        }
    }
}

/// Maps a raw `vk::Result` error to [`Error::Vulkan`] naming the call.
pub(crate) trait VkContext<T> {
    fn vk(self, call: &'static str) -> Result<T>;
}

impl<T> VkContext<T> for std::result::Result<T, vk::Result> {
    fn vk(self, call: &'static str) -> Result<T> {
        self.map_err(|result| Error::Vulkan { call, result })
    }
}
