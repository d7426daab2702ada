//! Writes the physics column's table (`$OUT_DIR/physics_table.rs`) from the
//! libraries' own `BLOCKS` declarations, so that it lists exactly the
//! blocks the packaging tool packages, and the floor.
//!
//! The physics column needs each block's concrete type, which a
//! `BlockEntry` does not carry; the type is what each `entry::<T>()` line of
//! a library's `BLOCKS` names. The libraries are those of
//! `fmu_pack::libraries::LIBRARIES` (`blocks: <crate>::BLOCKS`), each in
//! `crates/<crate>`. A path in `BLOCKS` that starts with a name the
//! library's `lib.rs` imports (`use mechanical::{speed_reducer, ..}`) is
//! written out through that import. The test
//! `physics_lines_are_the_library_blocks_and_the_floor` checks the result
//! against `LIBRARIES` itself.

use std::fs;
use std::path::{Path, PathBuf};

fn read(path: &Path) -> String {
    println!("cargo:rerun-if-changed={}", path.display());
    fs::read_to_string(path).unwrap_or_else(|e| panic!("fmu-bench build: {}: {e}", path.display()))
}

/// The crate names in `blocks: <crate>::BLOCKS` of the packaging tool's table.
fn library_crates(libraries_rs: &str) -> Vec<String> {
    libraries_rs
        .split("blocks:")
        .skip(1)
        .filter_map(|rest| rest.trim_start().split_once("::BLOCKS").map(|(name, _)| name.trim().to_string()))
        .collect()
}

/// `(name, path)` for every name a `use` of the crate's own modules brings
/// into `lib.rs`: `use a::b;` gives `("b", "a::b")`, `use a::{b, c};` gives
/// `b` and `c` under `a`. Imports from other crates do not name blocks.
fn imports(lib_rs: &str) -> Vec<(String, String)> {
    let mut names = Vec::new();
    let mut lines = lib_rs.lines().map(str::trim);
    while let Some(line) = lines.next() {
        let Some(first) = line.strip_prefix("use ").or_else(|| line.strip_prefix("pub use ")) else { continue };
        // A `use` may run over several lines (rustfmt breaks long lists).
        let mut used: String = first.split_whitespace().collect();
        while !used.ends_with(';') {
            match lines.next() {
                Some(more) => used.extend(more.split_whitespace()),
                None => break,
            }
        }
        let used = used.trim_end_matches(';');
        if used.starts_with("fmu_runtime::") || used.starts_with("std::") {
            continue;
        }
        match used.split_once("::{") {
            Some((prefix, list)) => {
                for name in list.trim_end_matches('}').split(',').filter(|n| !n.is_empty()) {
                    names.push((name.to_string(), format!("{prefix}::{name}")));
                }
            }
            None => {
                if let Some((_, last)) = used.rsplit_once("::") {
                    names.push((last.to_string(), used.to_string()));
                }
            }
        }
    }
    names
}

/// The types of the `entry::<T>()` lines of `BLOCKS`, as paths from outside the crate.
fn block_types(crate_name: &str, lib_rs: &str) -> Vec<String> {
    let start = lib_rs
        .find("pub const BLOCKS")
        .unwrap_or_else(|| panic!("fmu-bench build: {crate_name} declares no `pub const BLOCKS`"));
    let table = &lib_rs[start..];
    let table = &table[..table.find("];").unwrap_or(table.len())];
    let imported = imports(lib_rs);
    table
        .split("entry::<")
        .skip(1)
        .map(|rest| {
            let path = rest.split_once(">()").map(|(path, _)| path.trim()).unwrap_or_else(|| {
                panic!("fmu-bench build: {crate_name}: an `entry::<` line of BLOCKS is not `entry::<Type>()`")
            });
            let (head, tail) = path.split_once("::").map_or((path, None), |(h, t)| (h, Some(t)));
            let head = imported.iter().find(|(name, _)| name == head).map_or(head, |(_, full)| full.as_str());
            match tail {
                Some(tail) => format!("{crate_name}::{head}::{tail}"),
                None => format!("{crate_name}::{head}"),
            }
        })
        .collect()
}

fn main() {
    let bench = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").unwrap());
    let root = bench.join("../..");
    let mut libraries: Vec<(String, PathBuf)> = library_crates(&read(&root.join("tools/fmu-pack/src/libraries.rs")))
        .into_iter()
        .map(|name| {
            let lib_rs = root.join("crates").join(&name).join("src/lib.rs");
            (name, lib_rs)
        })
        .collect();
    assert!(!libraries.is_empty(), "fmu-bench build: no `blocks: <crate>::BLOCKS` in fmu-pack's libraries.rs");
    libraries.push(("bench_floor".to_string(), bench.join("floor/src/lib.rs")));

    let mut table = String::from("&[\n");
    for (name, lib_rs) in &libraries {
        for path in block_types(name, &read(lib_rs)) {
            table.push_str(&format!("    physics::<{path}>(),\n"));
        }
    }
    table.push(']');
    let out = PathBuf::from(std::env::var("OUT_DIR").unwrap()).join("physics_table.rs");
    fs::write(&out, table).unwrap_or_else(|e| panic!("fmu-bench build: {}: {e}", out.display()));
}
