//! Size caps on everything a scene file or a glTF file can ask for, so that a
//! hostile or broken file gets a clear [`Error::Scene`](crate::Error::Scene)
//! naming the file and the field instead of a huge allocation, a hang or a
//! stack overflow. Each cap is checked **before** the memory is allocated
//! (declared sizes and file lengths are read first). The values are
//! documented in `docs/scene-format.md` ("Limits").

use std::io::Read;
use std::path::Path;

use crate::shader_defs::MAX_GL_LIGHTS;

/// Largest `resolution` width or height (scene file, [`super::LoadOverrides`]
/// and [`super::from_gltf`]), in pixels. The device limit may be lower; the
/// renderer checks that one.
pub const MAX_RESOLUTION: u32 = 16384;

/// Most lights in a scene (GL's `GL_MAX_LIGHTS` as this renderer implements it).
pub const MAX_LIGHTS: usize = MAX_GL_LIGHTS as usize;

/// Most lights in many-light mode (`many_lights`: explicit and generated
/// together): 2^17. The tiled lighting pass keeps a bit per light per tile in
/// compute shared memory (16 KiB at this count).
pub const MAX_LIGHTS_MANY: usize = crate::shader_defs::MAX_MANY_LIGHTS as usize;

/// Most vertices in one glTF file's meshes, all instances together (also the
/// most any one accessor may declare, and the most a de-indexed primitive
/// with flat normals may produce): 2^24.
pub const MAX_VERTICES: usize = 1 << 24;

/// Most list indices (triangles, lines, points) in one glTF file's meshes, all instances
/// together (also the most any one index accessor or converted strip/fan may
/// hold): 2^26.
pub const MAX_INDICES: usize = 1 << 26;

/// Largest glTF buffer (`byteLength`, and the `.bin` file or `data:` URI
/// holding it), and largest image file: 1 GiB.
pub const MAX_BUFFER_BYTES: u64 = 1 << 30;

/// Largest scene file: 64 MiB.
pub const MAX_SCENE_FILE_BYTES: u64 = 64 << 20;

/// Largest `.gltf`/`.glb` file: a scene-file-sized JSON plus one full buffer
/// (a GLB's binary chunk).
pub const MAX_GLTF_FILE_BYTES: u64 = MAX_SCENE_FILE_BYTES + MAX_BUFFER_BYTES;

/// Largest image width or height, read from the image header before decoding.
pub const MAX_IMAGE_DIMENSION: u32 = 16384;

/// Most memory an image decoder may allocate: a full-size RGBA8 image
/// (16384 × 16384 × 4 bytes = 1 GiB).
pub const MAX_IMAGE_DECODE_BYTES: u64 = 1 << 30;

/// Deepest glTF node hierarchy (a root node is at depth 0).
pub const MAX_NODE_DEPTH: usize = 256;

/// Most node visits while walking the active scene. A node may be listed as
/// the child of several nodes, which makes the walk exponential in the depth
/// (a 40-deep chain where each node lists the next twice is 2^40 visits).
pub const MAX_NODE_INSTANCES: usize = 1 << 20;

/// Why [`read_capped`] returned no data.
#[derive(Debug)]
pub(crate) enum ReadError {
    /// The file could not be opened or read.
    Io(std::io::Error),
    /// The file holds more than the cap; `size` is its length where the file
    /// system knows it (a device or pipe may not).
    TooLarge { size: Option<u64> },
}

impl ReadError {
    /// A sentence for a message: "is 70000000 bytes, above the limit of 67108864 (64 MiB)".
    pub(crate) fn describe(size: Option<u64>, cap: u64) -> String {
        let size = match size {
            Some(n) => format!("is {n} bytes"),
            None => "holds more bytes".to_string(),
        };
        format!("{size}, above the limit of {cap} ({})", human(cap))
    }
}

/// `1 GiB`, `64 MiB`, or plain bytes.
pub(crate) fn human(n: u64) -> String {
    if n >= 1 << 30 && n.is_multiple_of(1 << 30) {
        format!("{} GiB", n >> 30)
    } else if n >= 1 << 20 && n.is_multiple_of(1 << 20) {
        format!("{} MiB", n >> 20)
    } else {
        format!("{n} bytes")
    }
}

/// Reads a whole regular file of at most `cap` bytes. The length the file
/// system reports is checked before reading, and the read itself stops after
/// `cap + 1` bytes (a file that grows meanwhile). Devices and pipes are
/// refused: `/dev/zero` reports length 0 and never ends.
pub(crate) fn read_capped(path: &Path, cap: u64) -> Result<Vec<u8>, ReadError> {
    let file = std::fs::File::open(path).map_err(ReadError::Io)?;
    let meta = file.metadata().map_err(ReadError::Io)?;
    if !meta.is_file() {
        return Err(ReadError::Io(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            "not a regular file",
        )));
    }
    let len = meta.len();
    if len > cap {
        return Err(ReadError::TooLarge { size: Some(len) });
    }
    let mut data = Vec::with_capacity(usize::try_from(len).unwrap_or(0));
    file.take(cap.saturating_add(1))
        .read_to_end(&mut data)
        .map_err(ReadError::Io)?;
    if data.len() as u64 > cap {
        return Err(ReadError::TooLarge { size: None });
    }
    Ok(data)
}
