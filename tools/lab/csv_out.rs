//! CSV output of the lab's tables through the `csv` crate, so that text
//! fields (scene names, variant labels) are quoted as RFC 4180 requires
//! whatever they hold.

/// `header`, then one record per row; a field is quoted only when it holds a
/// comma, quote or line break.
pub fn to_csv<R, F>(header: &[&str], rows: R) -> String
where
    R: IntoIterator<Item = Vec<F>>,
    F: AsRef<[u8]>,
{
    let mut w = csv::Writer::from_writer(Vec::new());
    // Writing into memory has no I/O to fail; the record lengths are the
    // callers' fixed columns. A failure here is a broken invariant.
    w.write_record(header).expect("CSV header into memory");
    for row in rows {
        w.write_record(row).expect("CSV record into memory");
    }
    let bytes = w.into_inner().expect("CSV flush into memory");
    String::from_utf8(bytes).expect("CSV of UTF-8 fields is UTF-8")
}

#[cfg(test)]
mod tests {
    use super::to_csv;

    #[test]
    fn names_with_commas_quotes_and_newlines_read_back_whole() {
        let names = ["plain", "a, b", "say \"hi\"", "two\nlines"];
        let text = to_csv(
            &["scene", "ms"],
            names.iter().map(|n| vec![n.to_string(), "1.5".into()]),
        );
        assert!(
            text.starts_with("scene,ms\nplain,1.5\n\"a, b\",1.5\n"),
            "{text}"
        );
        let mut r = csv::Reader::from_reader(text.as_bytes());
        let back: Vec<String> = r.records().map(|rec| rec.unwrap()[0].to_string()).collect();
        assert_eq!(back, names);
    }
}
