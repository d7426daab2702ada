//! The `.fmu` archive: a zip file laid out as FMI 2.0 section 2.3 requires,
//!
//! ```text
//! modelDescription.xml
//! binaries/linux64/<modelIdentifier>.so
//! resources/...            (the block's data files, or a README.txt)
//! documentation/index.html
//! ```
//!
//! Entries are deflated, carry a fixed time stamp (1980-01-01, the zip
//! epoch) and fixed permissions, and are written in a fixed order, so the
//! same inputs give the same bytes.

use std::io::{Cursor, Read, Write};
use std::path::Path;

use zip::write::SimpleFileOptions;
use zip::{CompressionMethod, DateTime, ZipArchive, ZipWriter};

/// The FMI 2.0 platform folder for 64-bit Linux (section 2.3).
pub const PLATFORM: &str = "linux64";

/// Written into `resources/` when a block ships no data file, so that the
/// folder exists in the unpacked FMU (masters pass its location to
/// `fmi2Instantiate` as `fmuResourceLocation`).
pub const EMPTY_RESOURCES_README: &str = "This block reads no data file.\n\
The folder exists because FMI 2.0 passes its location to fmi2Instantiate \
(fmuResourceLocation); it is otherwise empty.\n";

/// Everything that goes into one FMU.
pub struct FmuContents<'a> {
    pub model_identifier: &'a str,
    pub model_description: &'a str,
    /// The library's cdylib, stored as `binaries/linux64/<modelIdentifier>.so`.
    pub binary: &'a [u8],
    /// (file name inside `resources/`, contents).
    pub resources: Vec<(&'a str, &'a [u8])>,
    pub documentation: &'a str,
}

/// A resource file name that stays inside `resources/`: relative, forward
/// slashes only (fmpy refuses backslashes), no `.` or `..` parts.
fn check_resource_name(name: &str) -> Result<(), String> {
    let bad = name.is_empty()
        || name.starts_with('/')
        || name.contains('\\')
        || name.split('/').any(|part| part.is_empty() || part == "." || part == "..");
    if bad { Err(format!("resource file name \"{name}\" must be a relative path inside resources/")) } else { Ok(()) }
}

/// One file of a zip archive written by [`zip()`].
pub struct ZipEntry<'a> {
    /// Path inside the archive, forward slashes.
    pub path: String,
    pub bytes: &'a [u8],
    /// Written with permissions 0755 (a shared library) instead of 0644.
    pub executable: bool,
}

/// A zip archive of `entries`, in the order given: deflated, with a fixed
/// time stamp (1980-01-01, the zip epoch) and fixed permissions, so the same
/// entries give the same bytes. The one zip writer of the tool: FMUs here,
/// the SSP archive and the system FMU in [`crate::system`].
pub fn zip(entries: &[ZipEntry<'_>]) -> Result<Vec<u8>, String> {
    let file_options = SimpleFileOptions::default()
        .compression_method(CompressionMethod::Deflated)
        .last_modified_time(DateTime::default())
        .unix_permissions(0o644);
    let binary_options = file_options.unix_permissions(0o755);
    let zip_error = |e: zip::result::ZipError| format!("writing the zip archive: {e}");
    let mut zip = ZipWriter::new(Cursor::new(Vec::new()));
    for entry in entries {
        zip.start_file(entry.path.as_str(), if entry.executable { binary_options } else { file_options })
            .map_err(zip_error)?;
        zip.write_all(entry.bytes).map_err(|e| format!("writing the zip archive: {e}"))?;
    }
    Ok(zip.finish().map_err(zip_error)?.into_inner())
}

/// The archive's bytes.
pub fn archive(contents: &FmuContents<'_>) -> Result<Vec<u8>, String> {
    let mut resources: Vec<(String, &[u8])> = Vec::new();
    for (name, bytes) in &contents.resources {
        check_resource_name(name)?;
        let path = format!("resources/{name}");
        if resources.iter().any(|(p, _)| *p == path) {
            return Err(format!("resource \"{name}\" is listed twice"));
        }
        resources.push((path, bytes));
    }
    if resources.is_empty() {
        resources.push(("resources/README.txt".into(), EMPTY_RESOURCES_README.as_bytes()));
    }

    let file = |path: String, bytes| ZipEntry { path, bytes, executable: false };
    let mut entries = vec![
        file("modelDescription.xml".into(), contents.model_description.as_bytes()),
        ZipEntry {
            path: format!("binaries/{PLATFORM}/{}.so", contents.model_identifier),
            bytes: contents.binary,
            executable: true,
        },
    ];
    entries.extend(resources.into_iter().map(|(path, bytes)| file(path, bytes)));
    entries.push(file("documentation/index.html".into(), contents.documentation.as_bytes()));
    zip(&entries)
}

/// Writes the FMU to `path` through a temporary file beside it, so that an
/// interrupted build never leaves a truncated `.fmu` behind.
pub fn write(path: &Path, contents: &FmuContents<'_>) -> Result<u64, String> {
    write_whole(path, &archive(contents)?)
}

/// Writes `bytes` to `path` through a temporary file beside it (`.part`
/// appended), renamed into place once complete.
pub fn write_whole(path: &Path, bytes: &[u8]) -> Result<u64, String> {
    let mut temporary = path.as_os_str().to_owned();
    temporary.push(".part");
    let temporary = std::path::PathBuf::from(temporary);
    std::fs::write(&temporary, bytes).map_err(|e| format!("{}: {e}", temporary.display()))?;
    std::fs::rename(&temporary, path).map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(bytes.len() as u64)
}

/// Reads one entry of an FMU as text.
pub fn read_entry(fmu: &Path, name: &str) -> Result<String, String> {
    let file = std::fs::File::open(fmu).map_err(|e| format!("{}: {e}", fmu.display()))?;
    let mut zip = ZipArchive::new(file).map_err(|e| format!("{}: not a zip archive ({e})", fmu.display()))?;
    let mut entry = zip.by_name(name).map_err(|e| format!("{}: no {name} ({e})", fmu.display()))?;
    let mut text = String::new();
    entry.read_to_string(&mut text).map_err(|e| format!("{}: {name}: {e}", fmu.display()))?;
    Ok(text)
}

/// The names of an FMU's entries, in archive order.
pub fn entry_names(fmu: &Path) -> Result<Vec<String>, String> {
    let file = std::fs::File::open(fmu).map_err(|e| format!("{}: {e}", fmu.display()))?;
    let mut zip = ZipArchive::new(file).map_err(|e| format!("{}: not a zip archive ({e})", fmu.display()))?;
    (0..zip.len())
        .map(|i| zip.by_index_raw(i).map(|entry| entry.name().to_string()))
        .collect::<Result<_, _>>()
        .map_err(|e| format!("{}: {e}", fmu.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn contents<'a>(resources: Vec<(&'a str, &'a [u8])>) -> FmuContents<'a> {
        FmuContents {
            model_identifier: "TwoLags",
            model_description: "<fmiModelDescription/>\n",
            binary: b"\x7fELF not really",
            resources,
            documentation: "<html></html>\n",
        }
    }

    fn names(bytes: Vec<u8>) -> Vec<String> {
        let mut zip = ZipArchive::new(Cursor::new(bytes)).unwrap();
        (0..zip.len()).map(|i| zip.by_index(i).unwrap().name().to_string()).collect()
    }

    #[test]
    fn lays_out_the_fmi_folders() {
        let bytes = archive(&contents(vec![("map.csv", b"x,y\n")])).unwrap();
        assert_eq!(
            names(bytes),
            ["modelDescription.xml", "binaries/linux64/TwoLags.so", "resources/map.csv", "documentation/index.html"]
        );
    }

    #[test]
    fn a_block_without_data_still_has_a_resources_folder() {
        let bytes = archive(&contents(vec![])).unwrap();
        assert!(names(bytes).contains(&"resources/README.txt".to_string()));
    }

    #[test]
    fn archives_are_reproducible_and_deflated() {
        let a = archive(&contents(vec![("map.csv", b"x,y\n")])).unwrap();
        let b = archive(&contents(vec![("map.csv", b"x,y\n")])).unwrap();
        assert_eq!(a, b);
        let mut zip = ZipArchive::new(Cursor::new(a)).unwrap();
        assert_eq!(zip.by_name("modelDescription.xml").unwrap().compression(), CompressionMethod::Deflated);
        let mut so = zip.by_name("binaries/linux64/TwoLags.so").unwrap();
        assert_eq!(so.unix_mode().map(|m| m & 0o777), Some(0o755));
        let mut text = Vec::new();
        so.read_to_end(&mut text).unwrap();
        assert_eq!(text, b"\x7fELF not really");
    }

    #[test]
    fn resource_names_stay_inside_resources() {
        for bad in ["../x", "/etc/passwd", "a\\b", "a//b", "", "./x"] {
            assert!(archive(&contents(vec![(bad, b"")])).is_err(), "{bad}");
        }
        assert!(archive(&contents(vec![("tables/map.csv", b"")])).is_ok());
        assert!(archive(&contents(vec![("a.csv", b""), ("a.csv", b"")])).is_err());
    }
}
