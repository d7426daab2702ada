//! fmu-pack: packages every IMPACT block as an FMI 2.0 FMU for
//! Co-Simulation and Model Exchange.
//!
//! The tool links each library's rlib and reads every block's declaration
//! through `BlockEntry::describe` — the same function `fmi2Instantiate`
//! uses to check the GUID — so the XML it writes and the binary it ships
//! cannot disagree. The binary is the library's cdylib, built by cargo and
//! copied under each block's identifier.
//!
//! - [`libraries`] — the table of libraries (one line per library);
//! - [`xml`] — `modelDescription.xml`;
//! - [`doc`] — `documentation/index.html` from `fmu-templates/`;
//! - [`fmu`] — the zip archive;
//! - [`cargo_build`] — building the cdylibs;
//! - [`show`] — reading an FMU's interface back;
//! - [`structure`] — the state derivatives' dependencies, measured;
//! - [`system`] — a system description as an SSP archive and as one FMU;
//! - [`view`] — a model as the writers read it: a block's, or a system's.

#![forbid(unsafe_code)]

pub mod cargo_build;
pub mod doc;
pub mod fmu;
pub mod libraries;
pub mod show;
pub mod structure;
pub mod system;
pub mod view;
pub mod xml;

#[cfg(test)]
mod test_block;

use std::path::{Path, PathBuf};

use fmu_runtime::ModelInfo;

use crate::libraries::PackagedBlock;

/// The folder, under the workspace root, of the committed model descriptions.
pub const MODEL_DESCRIPTIONS_DIR: &str = "modelDescriptions";

/// The workspace root (where `Cargo.toml`, `modelDescriptions/` and
/// `fmu-templates/` are), known at compile time from this crate's place in it.
pub fn workspace_root() -> PathBuf {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    root.canonicalize().unwrap_or(root)
}

/// A block's resolved declaration, with the block named in any error
/// (what `list` and a system description read).
pub fn describe(block: &PackagedBlock) -> Result<ModelInfo, String> {
    let info = (block.entry.describe)()?;
    if info.identifier != block.identifier() {
        return Err(format!(
            "library {}: BLOCKS entry \"{}\" describes itself as \"{}\"",
            block.library.name,
            block.identifier(),
            info.identifier
        ));
    }
    Ok(info)
}

/// [`describe`], and the derivatives' dependencies measured ([`structure`]):
/// what the model description is written from. An output that the
/// measurement finds depending on a known its `#[depends]` leaves out is an
/// error: a master would order its evaluations wrongly.
pub fn describe_for_xml(block: &PackagedBlock) -> Result<ModelInfo, String> {
    let mut info = describe(block)?;
    let measured = structure::measure(&block.entry, &info)?;
    let undeclared = measured.undeclared_output_dependencies(&info);
    if !undeclared.is_empty() {
        let listed: Vec<String> =
            undeclared.iter().map(|(output, knowns)| format!("\"{output}\" on {}", knowns.join(", "))).collect();
        return Err(format!(
            "{}: outputs depend on knowns their #[depends] does not name: {}",
            info.identifier,
            listed.join("; ")
        ));
    }
    if !info.states.is_empty() {
        info.derivative_dependencies = Some(measured.derivatives);
    }
    Ok(info)
}

/// The file name of a block's model description in `modelDescriptions/`.
pub fn model_description_file(identifier: &str) -> String {
    format!("{identifier}.xml")
}

/// (file name, text) of the model description of every block in `blocks`.
pub fn generate_model_descriptions(blocks: &[PackagedBlock]) -> Result<Vec<(String, String)>, String> {
    let mut out = Vec::with_capacity(blocks.len());
    for block in blocks {
        let file = model_description_file(block.identifier());
        if out.iter().any(|(f, _)| *f == file) {
            return Err(format!("two blocks have the identifier \"{}\"", block.identifier()));
        }
        out.push((file, xml::model_description(&describe_for_xml(block)?)?));
    }
    Ok(out)
}

/// How a committed model description differs from the generated one.
#[derive(Debug, PartialEq, Eq)]
pub enum Difference {
    /// No committed file for a block.
    Missing { file: String },
    /// The committed file differs; `line` is the first differing line (1-based).
    Differs { file: String, line: usize },
    /// A committed file that no block generates any more.
    Stale { file: String },
}

impl Difference {
    /// What [`write_model_descriptions`] did about this difference.
    pub fn action(&self) -> String {
        match self {
            Difference::Missing { file } => format!("wrote {MODEL_DESCRIPTIONS_DIR}/{file} (new)"),
            Difference::Differs { file, .. } => format!("wrote {MODEL_DESCRIPTIONS_DIR}/{file} (changed)"),
            Difference::Stale { file } => format!("removed {MODEL_DESCRIPTIONS_DIR}/{file} (no block generates it)"),
        }
    }
}

impl std::fmt::Display for Difference {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Difference::Missing { file } => write!(f, "{MODEL_DESCRIPTIONS_DIR}/{file}: missing"),
            Difference::Differs { file, line } => {
                write!(f, "{MODEL_DESCRIPTIONS_DIR}/{file}: differs from the declaration (first at line {line})")
            }
            Difference::Stale { file } => write!(f, "{MODEL_DESCRIPTIONS_DIR}/{file}: no block generates it"),
        }
    }
}

/// The `.xml` files in `dir`, sorted.
fn committed_files(dir: &Path) -> Vec<String> {
    let mut files: Vec<String> = std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|e| e.file_name().into_string().ok())
        .filter(|name| name.ends_with(".xml"))
        .collect();
    files.sort();
    files
}

/// Compares `dir`'s files with `generated`. With `all_blocks`, a file in
/// `dir` that is not generated is reported as stale.
pub fn compare_model_descriptions(dir: &Path, generated: &[(String, String)], all_blocks: bool) -> Vec<Difference> {
    let mut differences = Vec::new();
    for (file, text) in generated {
        match std::fs::read_to_string(dir.join(file)) {
            Err(_) => differences.push(Difference::Missing { file: file.clone() }),
            Ok(committed) if committed != *text => {
                let line = committed
                    .lines()
                    .zip(text.lines())
                    .position(|(a, b)| a != b)
                    .map_or_else(|| committed.lines().count().min(text.lines().count()) + 1, |i| i + 1);
                differences.push(Difference::Differs { file: file.clone(), line });
            }
            Ok(_) => {}
        }
    }
    if all_blocks {
        for file in committed_files(dir) {
            if !generated.iter().any(|(f, _)| *f == file) {
                differences.push(Difference::Stale { file });
            }
        }
    }
    differences
}

/// Writes the generated files that differ from `dir`'s (a file that is
/// already right is left untouched) and, with `all_blocks`, removes stale
/// ones. Returns the files written or removed.
pub fn write_model_descriptions(
    dir: &Path,
    generated: &[(String, String)],
    all_blocks: bool,
) -> Result<Vec<Difference>, String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let differences = compare_model_descriptions(dir, generated, all_blocks);
    for difference in &differences {
        match difference {
            Difference::Missing { file } | Difference::Differs { file, .. } => {
                let text = &generated.iter().find(|(f, _)| f == file).expect("generated file").1;
                std::fs::write(dir.join(file), text).map_err(|e| format!("{file}: {e}"))?;
            }
            Difference::Stale { file } => {
                std::fs::remove_file(dir.join(file)).map_err(|e| format!("{file}: {e}"))?;
            }
        }
    }
    Ok(differences)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::libraries::{all_blocks, select};

    fn temp_dir(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("fmu-pack-test-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn check_finds_missing_changed_and_stale_files_and_write_fixes_them() {
        let dir = temp_dir("check");
        let generated = generate_model_descriptions(&all_blocks(test_block::LIBRARIES)).unwrap();
        assert_eq!(
            compare_model_descriptions(&dir, &generated, true),
            [Difference::Missing { file: "TwoLags.xml".into() }]
        );
        write_model_descriptions(&dir, &generated, true).unwrap();
        assert!(compare_model_descriptions(&dir, &generated, true).is_empty());

        let edited = generated[0].1.replacen("start=\"0.5\"", "start=\"0.6\"", 1);
        std::fs::write(dir.join("TwoLags.xml"), edited).unwrap();
        std::fs::write(dir.join("Gone.xml"), "old").unwrap();
        let differences = compare_model_descriptions(&dir, &generated, true);
        assert!(matches!(&differences[0], Difference::Differs { file, line } if file == "TwoLags.xml" && *line > 3));
        assert_eq!(differences[1], Difference::Stale { file: "Gone.xml".into() });
        // Checking a subset of blocks does not call the others stale.
        assert_eq!(compare_model_descriptions(&dir, &generated, false).len(), 1);

        write_model_descriptions(&dir, &generated, true).unwrap();
        assert!(compare_model_descriptions(&dir, &generated, true).is_empty());
        assert!(!dir.join("Gone.xml").exists());
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn unknown_block_names_are_refused_with_the_known_ones() {
        let blocks = all_blocks(test_block::LIBRARIES);
        let err = select(&blocks, &["NoSuchBlock".into()]).err().unwrap();
        assert!(err.contains("unknown block \"NoSuchBlock\""), "{err}");
        assert!(err.contains("\n  TwoLags"), "{err}");
        assert_eq!(select(&blocks, &["TwoLags.fmu".into(), "TwoLags".into()]).unwrap().len(), 1);
        assert_eq!(select(&blocks, &[]).unwrap().len(), 1);
    }

    #[test]
    fn the_test_library_table_names_its_cdylib_target() {
        assert_eq!(test_block::LIBRARIES[0].cdylib_target(), "testlib_fmu");
    }
}
