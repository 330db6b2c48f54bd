//! glTF URIs: base64 `data:` URIs (any MIME type) and files relative to the
//! glTF's folder (percent-encoded), each at most
//! [`limits::MAX_BUFFER_BYTES`], checked before decoding or reading.

use std::path::Path;

use crate::error::{Error, Result};
use crate::scene::limits::{self, ReadError};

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

/// Percent-decoding of a relative URI (RFC 3986): every `%` must start a
/// two-digit hex escape (`a%2` is refused, not passed through), and the
/// result must be UTF-8.
fn percent_decode(s: &str) -> Option<String> {
    let b = s.as_bytes();
    let escapes_ok = b
        .iter()
        .enumerate()
        .filter(|(_, &c)| c == b'%')
        .all(|(i, _)| {
            b.get(i + 1..i + 3)
                .is_some_and(|h| h.iter().all(u8::is_ascii_hexdigit))
        });
    if !escapes_ok {
        return None;
    }
    let decoded = percent_encoding::percent_decode_str(s).decode_utf8().ok()?;
    Some(decoded.into_owned())
}

/// The base64 of a `data:` URI: RFC 2397 data URLs (which the glTF spec
/// names) use the MIME base64 of RFC 2045, that is the standard alphabet of
/// RFC 4648 section 4 (`+`, `/`). The URL-safe alphabet (`-`, `_`, section
/// 5) is refused. Whitespace (MIME line breaks) is skipped, padding is
/// optional and non-zero trailing bits are accepted, as before.
fn base64_decode(s: &str) -> Option<Vec<u8>> {
    let digits: Vec<u8> = s.bytes().filter(|c| !c.is_ascii_whitespace()).collect();
    let config = base64::STANDARD.decode_allow_trailing_bits(true);
    base64::decode_config(digits, config).ok()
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
        assert_eq!(base64_decode("aGVs\nbG8=").as_deref(), Some(&b"hello"[..]));
        assert_eq!(base64_decode("+/8=").as_deref(), Some(&[0xfbu8, 0xff][..]));
        assert_eq!(percent_decode("a%20b.bin").as_deref(), Some("a b.bin"));
        assert_eq!(percent_decode("a%2"), None);
        assert_eq!(percent_decode("%FF"), None);
        assert_eq!(percent_decode("%+1"), None);
        assert_eq!(
            percent_decode("%E2%82%AC.bin").as_deref(),
            Some("\u{20ac}.bin")
        );
    }

    #[test]
    fn url_safe_base64_is_refused() {
        // "+/8=" in the URL-safe alphabet (RFC 4648 section 5): not RFC 2397's.
        assert_eq!(base64_decode("-_8="), None);
        assert_eq!(base64_decode("aGVsbG8_"), None);
    }
}
