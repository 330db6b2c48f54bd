//! glTF URIs: base64 `data:` URIs (any MIME type) and files relative to the
//! glTF's folder (percent-encoded), each at most
//! [`limits::MAX_BUFFER_BYTES`], checked before decoding or reading.

use std::path::Path;

use super::limits::{self, ReadError};
use crate::error::{Error, Result};

/// Reads a glTF URI: a base64 `data:` URI (any MIME type), or a path relative
/// to the glTF's folder (percent-encoded). Either may hold at most
/// [`limits::MAX_BUFFER_BYTES`], checked before decoding or reading.
pub(crate) fn read_uri(uri: &str, file: &Path, base: &Path, field: &str) -> Result<Vec<u8>> {
    if let Some(rest) = uri.strip_prefix("data:") {
        let (_, data) = rest.split_once(";base64,").ok_or_else(|| {
            Error::scene(
                file,
                field,
                "data: URI without \";base64,\" is not supported",
            )
        })?;
        check_data_uri_len(data.len(), file, field)?;
        return base64_decode(data)
            .ok_or_else(|| Error::scene(file, field, "invalid base64 in data: URI"));
    }
    let rel = percent_decode(uri)
        .ok_or_else(|| Error::scene(file, field, format!("invalid percent-encoding in {uri:?}")))?;
    if let Some(rest) = rel.strip_prefix("file://") {
        return read_file(Path::new(rest), file, field);
    }
    if rel
        .split('/')
        .next()
        .is_some_and(|s| s.contains(':') && s.len() > 2)
    {
        return Err(Error::scene(
            file,
            field,
            format!("unsupported URI scheme in {uri:?}"),
        ));
    }
    read_file(&base.join(rel), file, field)
}

/// A `data:` URI's base64 text of `digits` characters decodes to about
/// 3/4 as many bytes: refused above [`limits::MAX_BUFFER_BYTES`] before
/// decoding. (A `.gltf` within [`limits::MAX_GLTF_FILE_BYTES`] cannot hold
/// such a URI; this keeps the cap independent of that one.)
fn check_data_uri_len(digits: usize, file: &Path, field: &str) -> Result<()> {
    let decoded = digits as u64 / 4 * 3;
    if decoded > limits::MAX_BUFFER_BYTES {
        return Err(Error::scene(
            file,
            field,
            format!(
                "the data: URI holds about {decoded} bytes, above the limit of {} ({})",
                limits::MAX_BUFFER_BYTES,
                limits::human(limits::MAX_BUFFER_BYTES)
            ),
        ));
    }
    Ok(())
}

fn read_file(p: &Path, file: &Path, field: &str) -> Result<Vec<u8>> {
    limits::read_capped(p, limits::MAX_BUFFER_BYTES).map_err(|e| {
        let reason = match e {
            ReadError::Io(e) => format!("cannot read {}: {e}", p.display()),
            ReadError::TooLarge { size } => format!(
                "{} {}",
                p.display(),
                ReadError::describe(size, limits::MAX_BUFFER_BYTES)
            ),
        };
        Error::scene(file, field, reason)
    })
}

fn percent_decode(s: &str) -> Option<String> {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' {
            let hex = b.get(i + 1..i + 3)?;
            if !hex.iter().all(u8::is_ascii_hexdigit) {
                return None;
            }
            let hex = std::str::from_utf8(hex).ok()?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(b[i]);
            i += 1;
        }
    }
    String::from_utf8(out).ok()
}

fn base64_decode(s: &str) -> Option<Vec<u8>> {
    fn val(c: u8) -> Option<u32> {
        Some(match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' | b'-' => 62,
            b'/' | b'_' => 63,
            _ => return None,
        } as u32)
    }
    let digits: Vec<u8> = s.bytes().filter(|c| !c.is_ascii_whitespace()).collect();
    let digits = match digits.iter().position(|&c| c == b'=') {
        Some(p) if digits[p..].iter().all(|&c| c == b'=') && digits[p..].len() <= 2 => &digits[..p],
        Some(_) => return None,
        None => &digits[..],
    };
    if digits.len() % 4 == 1 {
        return None;
    }
    let mut out = Vec::with_capacity(digits.len() * 3 / 4);
    for chunk in digits.chunks(4) {
        let mut acc = 0u32;
        for (k, &c) in chunk.iter().enumerate() {
            acc |= val(c)? << (18 - 6 * k);
        }
        let bytes = acc.to_be_bytes();
        out.extend_from_slice(&bytes[1..chunk.len()]);
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::{base64_decode, check_data_uri_len, percent_decode};
    use crate::scene::limits::MAX_BUFFER_BYTES;
    use std::path::Path;

    #[test]
    fn data_uri_above_the_buffer_cap_is_refused_before_decoding() {
        // 4 digits per 3 bytes: the longest accepted text, and 4 digits more.
        let max = (MAX_BUFFER_BYTES / 3 * 4) as usize;
        let f = Path::new("big.gltf");
        assert!(check_data_uri_len(max, f, "buffers[0].uri").is_ok());
        let e = check_data_uri_len(max + 4, f, "buffers[0].uri").expect_err("over the cap");
        let msg = e.to_string();
        assert!(
            msg.contains("big.gltf: buffers[0].uri") && msg.contains("1 GiB"),
            "{msg}"
        );
    }

    #[test]
    fn base64_and_percent_decoding() {
        assert_eq!(base64_decode("aGVsbG8=").as_deref(), Some(&b"hello"[..]));
        assert_eq!(base64_decode("aGVsbG8").as_deref(), Some(&b"hello"[..]));
        assert_eq!(base64_decode("AAAA").as_deref(), Some(&[0u8, 0, 0][..]));
        assert_eq!(base64_decode("a*=="), None);
        assert_eq!(percent_decode("a%20b.bin").as_deref(), Some("a b.bin"));
        assert_eq!(percent_decode("a%2"), None);
        assert_eq!(percent_decode("%FF"), None);
        assert_eq!(percent_decode("%+1"), None);
    }
}
