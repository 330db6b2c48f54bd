//! Every file the command line and the lab write goes through here: whole
//! or not at all (a temporary file in the same folder, renamed over the
//! final name: [`deferlight::renderer::output::write_atomically`]), so that
//! an interrupted run leaves no partial image, table or trace under its name.
use std::io::{BufWriter, Write as _};
use std::path::Path;

use deferlight::renderer::output::write_atomically;

/// `contents` into `path`, atomically (a drop-in for `std::fs::write`).
pub fn write(path: &Path, contents: impl AsRef<[u8]>) -> std::io::Result<()> {
    write_atomically(path, |w| w.write_all(contents.as_ref()))
}

/// An image `encode`d into `path`, atomically: `encode` writes it, e.g.
/// `|w| img.write_to(w, image::ImageFormat::Png)`.
pub fn save_image(
    path: &Path,
    encode: impl FnOnce(&mut BufWriter<std::fs::File>) -> image::ImageResult<()>,
) -> image::ImageResult<()> {
    write_atomically(path, encode)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_failed_write_leaves_the_old_file_and_no_temporary() {
        let dir = tempfile::tempdir().expect("folder");
        let path = dir.path().join("table.csv");
        write(&path, "old").expect("written");
        let failed = write_atomically(&path, |w| {
            w.write_all(b"half")?;
            Err(std::io::Error::other("interrupted"))
        });
        assert!(failed.is_err());
        assert_eq!(std::fs::read_to_string(&path).expect("read"), "old");
        let names: Vec<_> = std::fs::read_dir(dir.path())
            .expect("list")
            .map(|e| e.expect("entry").file_name())
            .collect();
        assert_eq!(names, ["table.csv"], "the temporary file is removed");
        write(&path, "new").expect("written");
        assert_eq!(std::fs::read_to_string(&path).expect("read"), "new");
    }
}
