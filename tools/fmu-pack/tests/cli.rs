//! The command line as a user meets it (without the cargo build that
//! `fmu-pack build` starts, which the tool's users run themselves).

use std::process::Command;

use fmu_pack::libraries::{LIBRARIES, all_blocks};

fn fmu_pack(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_fmu-pack")).args(args).output().expect("fmu-pack runs")
}

#[test]
fn an_unknown_block_is_refused_with_status_2_and_the_known_identifiers() {
    let out = fmu_pack(&["build", "NoSuchBlock"]);
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("unknown block \"NoSuchBlock\""), "{stderr}");
    for block in all_blocks(LIBRARIES) {
        assert!(stderr.contains(&format!("\n  {}\n", block.identifier())), "{stderr}");
    }
}

#[test]
fn bad_usage_exits_with_status_2() {
    assert_eq!(fmu_pack(&[]).status.code(), Some(2));
    assert_eq!(fmu_pack(&["frobnicate"]).status.code(), Some(2));
    assert_eq!(fmu_pack(&["build", "--fast"]).status.code(), Some(2));
    assert_eq!(fmu_pack(&["xml", "--write"]).status.code(), Some(2));
    assert_eq!(fmu_pack(&["show"]).status.code(), Some(2));
    assert_eq!(fmu_pack(&["help"]).status.code(), Some(0));
}

#[test]
fn list_names_every_block_with_its_guid() {
    let out = fmu_pack(&["list"]);
    assert!(out.status.success());
    let stdout = String::from_utf8_lossy(&out.stdout);
    for block in all_blocks(LIBRARIES) {
        let info = fmu_pack::describe(&block).unwrap();
        // The identifier is the first column (EmArmor's line is not EmArmorDcCharger's).
        let line =
            stdout.lines().find(|l| l.split_whitespace().next() == Some(block.identifier())).expect("a line per block");
        assert!(line.contains(block.library.name) && line.contains(&info.guid), "{line}");
    }
}

#[test]
fn xml_check_passes_on_the_committed_files() {
    let out = fmu_pack(&["xml", "--check"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stdout));
}

#[test]
fn show_prints_the_interface_of_an_fmu() {
    let block = all_blocks(LIBRARIES)[0];
    let info = fmu_pack::describe(&block).unwrap();
    let xml = fmu_pack::xml::model_description(&info).unwrap();
    let path = std::env::temp_dir().join(format!("fmu-pack-show-{}.fmu", std::process::id()));
    fmu_pack::fmu::write(
        &path,
        &fmu_pack::fmu::FmuContents {
            model_identifier: info.identifier,
            model_description: &xml,
            binary: b"not a real binary",
            resources: vec![],
            documentation: "<html></html>",
        },
    )
    .unwrap();
    let out = fmu_pack(&["show", path.to_str().unwrap()]);
    let _ = std::fs::remove_file(&path);
    assert!(out.status.success());
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains(&info.guid), "{stdout}");
    for v in &info.variables {
        let line =
            stdout.lines().find(|l| l.split_whitespace().next() == Some(v.spec.name)).expect("a line per variable");
        assert!(line.contains(v.spec.causality.xml_name()), "{line}");
    }
    assert!(stdout.contains(&format!("binaries/linux64/{}.so", info.identifier)));
    assert!(stdout.contains("resources/README.txt"));
}
