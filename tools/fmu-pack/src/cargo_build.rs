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
    /// The workspace's `fmu` profile: release with fat LTO, one codegen
    /// unit, symbols stripped (Cargo.toml says why).
    Release,
    Debug,
}

impl Profile {
    fn cargo_arguments(self) -> &'static [&'static str] {
        match self {
            Profile::Release => &["--profile", "fmu"],
            Profile::Debug => &[],
        }
    }
}

/// What cargo's registry sources are remapped to in the binaries.
const REGISTRY_PREFIX: &str = "/cargo";

/// The rustc flag that writes the registry's sources as
/// `/cargo/registry/src/...` in panic locations instead of the builder's
/// `$CARGO_HOME/registry/src/...`, so a binary does not depend on where
/// cargo keeps its downloads. The workspace's own crates need none: cargo
/// passes their paths relative to the workspace root. Cargo leaves
/// `--remap-path-prefix` out of its metadata hash (cargo pull requests
/// 6966, 7417), so symbol names do not depend on it either.
fn remap_registry_flag() -> Option<String> {
    let cargo_home = std::env::var_os("CARGO_HOME")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|home| PathBuf::from(home).join(".cargo")))?;
    Some(format!("--remap-path-prefix={}={REGISTRY_PREFIX}", cargo_home.display()))
}

/// Adds `flag` to the rustc flags of `command` without dropping the
/// caller's: appended to `CARGO_ENCODED_RUSTFLAGS` or `RUSTFLAGS` when one
/// is set (either replaces the configuration files' flags), else given as
/// `--config build.rustflags`, which cargo merges with those files.
fn add_rustflag(command: &mut Command, flag: &str) {
    if let Ok(encoded) = std::env::var("CARGO_ENCODED_RUSTFLAGS") {
        let joined = if encoded.is_empty() { flag.to_string() } else { format!("{encoded}\x1f{flag}") };
        command.env("CARGO_ENCODED_RUSTFLAGS", joined);
    } else if let Ok(flags) = std::env::var("RUSTFLAGS") {
        command.env("RUSTFLAGS", format!("{flags} {flag}"));
    } else {
        command.arg("--config").arg(format!("build.rustflags = [{}]", toml_string(flag)));
    }
}

/// `text` as a TOML basic string.
fn toml_string(text: &str) -> String {
    format!("\"{}\"", text.replace('\\', "\\\\").replace('"', "\\\""))
}

/// The cdylib packages one `cargo build` builds: every library's, whichever
/// are asked for. Cargo unifies the features of shared dependencies over the
/// packages it builds together (proc-macro2 and syn get more of theirs when
/// nalgebra's macros are in), which changes their metadata hashes, so the
/// symbol names and the layout of every binary downstream: one library
/// built alone would not be byte-identical to the same library built by
/// `make fmus`. Libraries that are up to date cost cargo nothing.
fn cdylib_packages<'a>(libraries: &[&'a Library]) -> Vec<&'a str> {
    let mut packages: Vec<&str> = crate::libraries::LIBRARIES.iter().map(|l| l.cdylib_package).collect();
    for library in libraries {
        if !packages.contains(&library.cdylib_package) {
            packages.push(library.cdylib_package);
        }
    }
    packages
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
    for package in cdylib_packages(libraries) {
        command.arg("-p").arg(package);
    }
    command.args(profile.cargo_arguments());
    // Only for the shipped binaries: a debug build with other flags than
    // `cargo build`'s would rebuild every crate each time one follows the other.
    if let Some(flag) = remap_registry_flag().filter(|_| profile == Profile::Release) {
        add_rustflag(&mut command, &flag);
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

    #[test]
    fn toml_strings_are_escaped() {
        assert_eq!(
            toml_string(r#"--remap-path-prefix=/a "b"\c=/cargo"#),
            r#""--remap-path-prefix=/a \"b\"\\c=/cargo""#
        );
    }

    #[test]
    fn one_library_is_built_with_all_the_others() {
        let all: Vec<&str> = crate::libraries::LIBRARIES.iter().map(|l| l.cdylib_package).collect();
        let engines = crate::libraries::LIBRARIES.iter().find(|l| l.name == "engines").unwrap();
        assert_eq!(cdylib_packages(&[engines]), all);
        let test = &crate::test_block::LIBRARIES[0];
        assert_eq!(cdylib_packages(&[test]).last(), Some(&"testlib-fmu"));
        assert_eq!(cdylib_packages(&[test]).len(), all.len() + 1);
    }
}
