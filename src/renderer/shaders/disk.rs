//! The SPIR-V disk cache's files: one file per shader variant, named by a
//! hash of its key and holding the whole key, so that a hash collision or a
//! stale file is a miss, never the wrong shader.
//!
//! Layout (little-endian):
//!
//! | offset | size | field |
//! |---|---|---|
//! | 0 | 8 | magic `DLSPIRV\n` |
//! | 8 | 4 | format version ([`FORMAT_VERSION`]) |
//! | 12 | 4 | zero |
//! | 16 | 8 | key length in bytes, K |
//! | 24 | 8 | SPIR-V length in 32-bit words, W |
//! | 32 | 8 | checksum: FNV-1a 64 of bytes 0..32, the key and the words |
//! | 40 | K | the key (UTF-8) |
//! | 40 + K | 4 W | the SPIR-V words |
//!
//! A file is used only if every field checks out, its length is exactly
//! 40 + K + 4 W, its key equals the wanted key byte for byte and its words
//! look like SPIR-V (magic number first, at least the 5-word header). Writes
//! go to a temporary file in the same folder, renamed over the final name,
//! so a reader sees a whole file or none; they are not synced to disk (a
//! file torn by a crash fails the checks above and is recompiled).
use std::io::Write;
use std::path::{Path, PathBuf};

/// The file's magic bytes.
const MAGIC: &[u8; 8] = b"DLSPIRV\n";
/// Bumped whenever the layout above changes.
pub(super) const FORMAT_VERSION: u32 = 1;
/// Bytes before the key.
const HEADER: usize = 40;
/// The first word of every SPIR-V module.
pub(super) const SPIRV_MAGIC: u32 = 0x0723_0203;
/// Words in a SPIR-V module's header.
const SPIRV_HEADER_WORDS: usize = 5;
/// File name extension of cache entries.
const EXTENSION: &str = "spvcache";

/// FNV-1a, 64 bits, continued from `hash` over `bytes`.
pub(super) fn fnv1a(mut hash: u64, bytes: &[u8]) -> u64 {
    for &b in bytes {
        hash ^= b as u64;
        hash = hash.wrapping_mul(0x0000_0100_0000_01b3);
    }
    hash
}

/// FNV-1a's offset basis.
pub(super) const FNV_OFFSET: u64 = 0xcbf2_9ce4_8422_2325;

/// The file of the entry for `key` of shader `file` in `dir`: the shader's
/// name (for people listing the folder) and the key's hash.
pub(super) fn entry_path(dir: &Path, file: &str, key: &str) -> PathBuf {
    let name: String = file
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '.' {
                c
            } else {
                '_'
            }
        })
        .collect();
    let hash = fnv1a(FNV_OFFSET, key.as_bytes());
    dir.join(format!("{name}.{hash:016x}.{EXTENSION}"))
}

/// The bytes of an entry.
pub(super) fn encode(key: &str, words: &[u32]) -> Vec<u8> {
    let mut out = Vec::with_capacity(HEADER + key.len() + 4 * words.len());
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    out.extend_from_slice(&0u32.to_le_bytes());
    out.extend_from_slice(&(key.len() as u64).to_le_bytes());
    out.extend_from_slice(&(words.len() as u64).to_le_bytes());
    let body: Vec<u8> = words.iter().flat_map(|w| w.to_le_bytes()).collect();
    let sum = checksum(&out[..32], key.as_bytes(), &body);
    out.extend_from_slice(&sum.to_le_bytes());
    out.extend_from_slice(key.as_bytes());
    out.extend_from_slice(&body);
    out
}

fn checksum(header: &[u8], key: &[u8], body: &[u8]) -> u64 {
    fnv1a(fnv1a(fnv1a(FNV_OFFSET, header), key), body)
}

fn u64_at(bytes: &[u8], at: usize) -> u64 {
    let mut b = [0u8; 8];
    b.copy_from_slice(&bytes[at..at + 8]);
    u64::from_le_bytes(b)
}

/// The SPIR-V of an entry's bytes if they hold `key`, or why not.
pub(super) fn decode(bytes: &[u8], key: &str) -> Result<Vec<u32>, String> {
    if bytes.len() < HEADER {
        return Err(format!(
            "truncated: {} bytes, shorter than the {HEADER}-byte header",
            bytes.len()
        ));
    }
    if &bytes[..8] != MAGIC {
        return Err("not a deferlight SPIR-V cache file (bad magic)".into());
    }
    let version = u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]);
    if version != FORMAT_VERSION {
        return Err(format!(
            "format version {version}, this build reads {FORMAT_VERSION}"
        ));
    }
    let key_len = u64_at(bytes, 16);
    let words = u64_at(bytes, 24);
    let body_len = words.checked_mul(4);
    let expected = body_len
        .and_then(|b| b.checked_add(key_len))
        .and_then(|n| n.checked_add(HEADER as u64));
    match expected {
        Some(n) if n == bytes.len() as u64 => {}
        Some(n) if n > bytes.len() as u64 => {
            return Err(format!(
                "truncated: {} bytes, the header says {n}",
                bytes.len()
            ))
        }
        Some(n) => {
            return Err(format!(
                "{} bytes, the header says {n} (trailing bytes)",
                bytes.len()
            ))
        }
        None => return Err("corrupt header (impossible lengths)".into()),
    }
    let key_end = HEADER + key_len as usize;
    let (stored_key, body) = (&bytes[HEADER..key_end], &bytes[key_end..]);
    if body.len() % 4 != 0 {
        return Err(format!("SPIR-V of {} bytes, not whole words", body.len()));
    }
    if u64_at(bytes, 32) != checksum(&bytes[..32], stored_key, body) {
        return Err("checksum mismatch (corrupt file)".into());
    }
    if stored_key != key.as_bytes() {
        return Err("holds another shader variant (its key differs from the wanted one)".into());
    }
    let words: Vec<u32> = body
        .chunks_exact(4)
        .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect();
    check_spirv(&words)?;
    Ok(words)
}

/// The sanity checks SPIR-V from disk must pass before it reaches the driver.
pub(super) fn check_spirv(words: &[u32]) -> Result<(), String> {
    if words.len() < SPIRV_HEADER_WORDS {
        return Err(format!(
            "{} SPIR-V words, shorter than the {SPIRV_HEADER_WORDS}-word header",
            words.len()
        ));
    }
    if words[0] != SPIRV_MAGIC {
        return Err(format!(
            "SPIR-V magic number {:#010x}, not {SPIRV_MAGIC:#010x}",
            words[0]
        ));
    }
    Ok(())
}

/// What a look-up found.
pub(super) enum Lookup {
    /// The entry's SPIR-V.
    Hit(Vec<u32>),
    /// No entry.
    Miss,
    /// An entry that cannot be used: the warning (it names the file).
    Unusable(String),
}

/// Reads the entry for `key` of shader `file` from `dir`.
pub(super) fn load(dir: &Path, file: &str, key: &str) -> Lookup {
    let path = entry_path(dir, file, key);
    match std::fs::read(&path) {
        Ok(bytes) => match decode(&bytes, key) {
            Ok(words) => Lookup::Hit(words),
            Err(why) => Lookup::Unusable(format!(
                "ignoring shader cache file {}: {why}; recompiling glsl/{file}",
                path.display()
            )),
        },
        // No entry, or no folder yet (or a file where the folder would be:
        // `store` says so once).
        Err(e)
            if matches!(
                e.kind(),
                std::io::ErrorKind::NotFound | std::io::ErrorKind::NotADirectory
            ) =>
        {
            Lookup::Miss
        }
        Err(e) => Lookup::Unusable(format!(
            "cannot read shader cache file {}: {e}; recompiling glsl/{file}",
            path.display()
        )),
    }
}

/// Writes the entry for `key` of shader `file` into `dir` (created if
/// missing) atomically ([`crate::renderer::output::write_atomically`]: a
/// temporary file in `dir`, renamed over the entry, removed on failure).
/// No fsync: the rename makes the entry whole or absent for other
/// processes, and a file torn by a crash fails `decode` (length, checksum)
/// and is recompiled; syncing cost about 9 ms an entry on the test machine's
/// disk (docs/startup.md). The error says which path.
pub(super) fn store(dir: &Path, file: &str, key: &str, words: &[u32]) -> Result<(), String> {
    std::fs::create_dir_all(dir)
        .map_err(|e| format!("cannot create shader cache folder {}: {e}", dir.display()))?;
    let path = entry_path(dir, file, key);
    crate::renderer::output::write_atomically(&path, |w| w.write_all(&encode(key, words)))
        .map_err(|e| format!("cannot write shader cache file {}: {e}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn words() -> Vec<u32> {
        vec![SPIRV_MAGIC, 0x0001_0600, 0x000d_000b, 42, 0, 7, 8, 9]
    }

    #[test]
    fn an_entry_decodes_to_its_words_under_its_key_only() {
        let bytes = encode("key A", &words());
        assert_eq!(decode(&bytes, "key A").unwrap(), words());
        let e = decode(&bytes, "key B").unwrap_err();
        assert!(e.contains("key differs"), "{e}");
    }

    #[test]
    fn every_truncation_and_every_flipped_byte_is_refused() {
        let bytes = encode("some key", &words());
        for n in 0..bytes.len() {
            assert!(decode(&bytes[..n], "some key").is_err(), "truncated to {n}");
        }
        for i in 0..bytes.len() {
            let mut b = bytes.clone();
            b[i] ^= 0x10;
            assert!(decode(&b, "some key").is_err(), "byte {i} flipped");
        }
        let mut longer = bytes.clone();
        longer.push(0);
        assert!(decode(&longer, "some key")
            .unwrap_err()
            .contains("trailing"));
    }

    #[test]
    fn words_that_are_not_spirv_are_refused_even_with_a_valid_checksum() {
        let mut w = words();
        w[0] = 0x0203_2307; // byte-swapped magic
        let e = decode(&encode("k", &w), "k").unwrap_err();
        assert!(e.contains("magic number"), "{e}");
        let e = decode(&encode("k", &w[..3]), "k").unwrap_err();
        assert!(e.contains("shorter than"), "{e}");
        let e = decode(&encode("k", &[]), "k").unwrap_err();
        assert!(e.contains("shorter than"), "{e}");
    }

    #[test]
    fn huge_lengths_in_a_header_are_an_error_not_an_overflow() {
        let mut b = encode("k", &words());
        b[24..32].copy_from_slice(&u64::MAX.to_le_bytes());
        assert!(decode(&b, "k").is_err());
        b[16..24].copy_from_slice(&u64::MAX.to_le_bytes());
        assert!(decode(&b, "k").is_err());
    }

    #[test]
    fn entry_names_are_the_shader_and_the_key_hash() {
        let p = entry_path(Path::new("/c"), "shade.comp", "k");
        let name = p.file_name().unwrap().to_str().unwrap();
        assert!(
            name.starts_with("shade.comp.") && name.ends_with(".spvcache"),
            "{name}"
        );
        assert_ne!(p, entry_path(Path::new("/c"), "shade.comp", "k2"));
        assert_eq!(
            entry_path(Path::new("/c"), "../x/y", "k").parent(),
            Some(Path::new("/c"))
        );
    }
}
