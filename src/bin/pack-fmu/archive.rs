//! The `.fmu` container: a deterministic, deflated ZIP archive written with the `zip` crate.
//! Entries are sorted, every parent folder is listed, and every timestamp is the one given
//! (SOURCE_DATE_EPOCH), so the same inputs give a byte-identical archive.

use std::io::{Cursor, Write};
use zip::write::SimpleFileOptions;
use zip::{CompressionMethod, DateTime, ZipWriter};

/// One archive member: a path with '/' separators (a trailing '/' makes a folder).
pub struct Entry {
    pub name: String,
    pub data: Vec<u8>,
    pub executable: bool,
}

/// Year, month, day, hour, minute, second (UTC) of a Unix time (the civil-from-days algorithm).
pub fn civil(epoch_seconds: i64) -> (i64, i64, i64, i64, i64, i64) {
    let days = epoch_seconds.div_euclid(86_400);
    let secs = epoch_seconds.rem_euclid(86_400);
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + if month <= 2 { 1 } else { 0 };
    (year, month, day, secs / 3600, secs / 60 % 60, secs % 60)
}

/// `YYYY-MM-DDThh:mm:ssZ` of a Unix time.
pub fn iso8601(epoch_seconds: i64) -> String {
    let (y, mo, d, h, mi, s) = civil(epoch_seconds);
    format!("{y:04}-{mo:02}-{d:02}T{h:02}:{mi:02}:{s:02}Z")
}

/// The ZIP (MS-DOS) timestamp of a Unix time, clamped to what ZIP can hold (1980 to 2107,
/// even seconds): before 1980 (SOURCE_DATE_EPOCH unset is 0) it is 1980-01-01 00:00.
pub fn zip_time(epoch_seconds: i64) -> DateTime {
    let (lo, hi) = (315_532_800, 4_354_819_198); // 1980-01-01 00:00:00, 2107-12-31 23:59:58
    let (y, mo, d, h, mi, s) = civil(epoch_seconds.clamp(lo, hi));
    let field = |x: i64| x as u8; // each in range after the clamp
    DateTime::from_date_and_time(y as u16, field(mo), field(d), field(h), field(mi), field(s))
        .unwrap_or_default()
}

/// The entries with every parent folder added, sorted by name (one order whatever the
/// file system's).
fn with_folders(mut entries: Vec<Entry>) -> Vec<Entry> {
    let mut folders = std::collections::BTreeSet::new();
    for e in &entries {
        let mut path = e.name.as_str();
        while let Some(i) = path.trim_end_matches('/').rfind('/') {
            path = &path[..i];
            folders.insert(format!("{path}/"));
        }
    }
    for f in folders {
        if !entries.iter().any(|e| e.name == f) {
            entries.push(Entry {
                name: f,
                data: Vec::new(),
                executable: false,
            });
        }
    }
    entries.sort_by(|a, b| a.name.cmp(&b.name));
    entries
}

/// A ZIP archive of `entries`, deflated (level 9), every timestamp `time`.
pub fn zip(entries: Vec<Entry>, time: DateTime) -> zip::result::ZipResult<Vec<u8>> {
    let mut w = ZipWriter::new(Cursor::new(Vec::new()));
    let options = SimpleFileOptions::default()
        .compression_method(CompressionMethod::Deflated)
        .compression_level(Some(9))
        .last_modified_time(time);
    for e in with_folders(entries) {
        if e.name.ends_with('/') {
            w.add_directory(e.name.as_str(), options.unix_permissions(0o755))?;
        } else {
            let mode = if e.executable { 0o755 } else { 0o644 };
            w.start_file(e.name.as_str(), options.unix_permissions(mode))?;
            w.write_all(&e.data)?;
        }
    }
    Ok(w.finish()?.into_inner())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Read;

    fn entries() -> Vec<Entry> {
        vec![
            Entry {
                name: "b/x.txt".into(),
                data: b"x".repeat(10_000),
                executable: false,
            },
            Entry {
                name: "a.txt".into(),
                data: b"a".to_vec(),
                executable: true,
            },
        ]
    }

    #[test]
    fn iso8601_known_values() {
        assert_eq!(iso8601(0), "1970-01-01T00:00:00Z");
        assert_eq!(iso8601(951_782_400), "2000-02-29T00:00:00Z");
        assert_eq!(iso8601(1_700_000_000), "2023-11-14T22:13:20Z");
    }

    #[test]
    fn zip_time_is_clamped_to_what_zip_holds() {
        let t = zip_time(1_700_000_000); // 2023-11-14 22:13:20
        assert_eq!((t.year(), t.month(), t.day()), (2023, 11, 14));
        assert_eq!((t.hour(), t.minute(), t.second()), (22, 13, 20));
        let t = zip_time(0);
        assert_eq!((t.year(), t.month(), t.day(), t.hour()), (1980, 1, 1, 0));
        assert_eq!(zip_time(i64::MAX).year(), 2107);
    }

    #[test]
    fn zip_is_deterministic_sorted_deflated_and_readable() {
        let time = zip_time(1_700_000_000);
        let z = zip(entries(), time).unwrap();
        assert_eq!(z, zip(entries(), time).unwrap());
        assert_ne!(
            z,
            zip(entries(), zip_time(0)).unwrap(),
            "the timestamp is written"
        );
        assert!(
            z.len() < 1_000,
            "10 kB of one byte deflates: {} bytes",
            z.len()
        );
        let mut archive = zip::ZipArchive::new(Cursor::new(z)).unwrap();
        let names: Vec<String> = archive.file_names().map(String::from).collect();
        assert_eq!(names, ["a.txt", "b/", "b/x.txt"]);
        let mut text = Vec::new();
        let mut file = archive.by_name("b/x.txt").unwrap();
        file.read_to_end(&mut text).unwrap();
        assert_eq!(text, b"x".repeat(10_000));
        assert_eq!(file.compression(), CompressionMethod::Deflated);
        assert_eq!(file.last_modified(), Some(time));
        drop(file);
        let a = archive.by_name("a.txt").unwrap();
        assert_eq!(a.unix_mode().map(|m| m & 0o777), Some(0o755));
    }
}
