//! Builds the libraries' cdylibs with cargo and finds the files it made.
//!
//! The paths come from cargo's own JSON messages (`compiler-artifact`), not
//! from a guess at `target/<profile>/`, so `CARGO_TARGET_DIR` and
//! `--target-dir` settings are honoured.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use crate::libraries::Library;

/// Which cargo profile to build.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Profile {
    Release,
    Debug,
}

/// The cdylib file of each library, in the order of `libraries`.
pub fn build_cdylibs(workspace_root: &Path, libraries: &[&Library], profile: Profile) -> Result<Vec<PathBuf>, String> {
    if std::env::consts::OS != "linux" || std::env::consts::ARCH != "x86_64" {
        return Err(format!(
            "fmu-pack packages {} binaries only; this host is {}-{}",
            crate::fmu::PLATFORM,
            std::env::consts::OS,
            std::env::consts::ARCH
        ));
    }
    // `cargo run` sets CARGO to the cargo that runs us; use the same one.
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let mut command = Command::new(&cargo);
    command.current_dir(workspace_root).arg("build").arg("--message-format=json-render-diagnostics");
    for library in libraries {
        command.arg("-p").arg(library.cdylib_package);
    }
    if profile == Profile::Release {
        command.arg("--release");
    }
    let shown: Vec<String> = std::iter::once(cargo.to_string_lossy().into_owned())
        .chain(command.get_args().map(|a| a.to_string_lossy().into_owned()))
        .collect();
    eprintln!("running {}", shown.join(" "));
    // Diagnostics and progress go to our stderr as cargo renders them; the
    // JSON messages come back on stdout.
    let output = command
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .output()
        .map_err(|e| format!("cannot run {}: {e}", cargo.to_string_lossy()))?;
    if !output.status.success() {
        return Err(format!("cargo build failed ({})", output.status));
    }
    let messages = String::from_utf8_lossy(&output.stdout);
    libraries
        .iter()
        .map(|library| {
            cdylib_of(&messages, &library.cdylib_target()).ok_or_else(|| {
                format!(
                    "cargo built no cdylib for package {} (is `crate-type = [\"cdylib\"]` set?)",
                    library.cdylib_package
                )
            })
        })
        .collect()
}

/// The `.so` that cargo reports for library target `target_name` in its
/// JSON messages (one JSON object per line).
pub fn cdylib_of(messages: &str, target_name: &str) -> Option<PathBuf> {
    messages
        .lines()
        .filter_map(|line| serde_json::from_str::<serde_json::Value>(line).ok())
        .filter(|m| m["reason"] == "compiler-artifact" && m["target"]["name"] == target_name)
        .filter(|m| m["target"]["kind"].as_array().is_some_and(|kinds| kinds.iter().any(|k| k == "cdylib")))
        .flat_map(|m| m["filenames"].as_array().cloned().unwrap_or_default())
        .filter_map(|f| f.as_str().map(PathBuf::from))
        .find(|path| path.extension().is_some_and(|e| e == "so"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_the_cdylib_in_cargo_messages() {
        let messages = r#"{"reason":"compiler-artifact","target":{"name":"engines","kind":["lib"]},"filenames":["/t/release/libengines.rlib"]}
{"reason":"compiler-artifact","target":{"name":"engines_fmu","kind":["cdylib"]},"filenames":["/t/release/libengines_fmu.so"]}
{"reason":"build-finished","success":true}"#;
        assert_eq!(cdylib_of(messages, "engines_fmu"), Some(PathBuf::from("/t/release/libengines_fmu.so")));
        assert_eq!(cdylib_of(messages, "engines"), None);
        assert_eq!(cdylib_of(messages, "loads_fmu"), None);
    }
}
