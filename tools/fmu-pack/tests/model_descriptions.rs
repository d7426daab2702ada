//! The committed `modelDescriptions/*.xml` are generated files: this test
//! fails when any of them differs from what the blocks' declarations give
//! now, is missing, or belongs to no block — so a declaration cannot change
//! without its reviewed, committed XML changing with it.

use fmu_pack::libraries::{LIBRARIES, all_blocks};

#[test]
fn committed_model_descriptions_match_the_declarations() {
    let generated = fmu_pack::generate_model_descriptions(&all_blocks(LIBRARIES)).expect("every declaration resolves");
    let dir = fmu_pack::workspace_root().join(fmu_pack::MODEL_DESCRIPTIONS_DIR);
    let differences = fmu_pack::compare_model_descriptions(&dir, &generated, true);
    let listed: Vec<String> = differences.iter().map(ToString::to_string).collect();
    assert!(
        differences.is_empty(),
        "the committed model descriptions are out of date; run `cargo run -p fmu-pack -- xml` \
         and commit modelDescriptions/:\n  {}",
        listed.join("\n  ")
    );
}

#[test]
fn every_block_s_documentation_renders() {
    for block in all_blocks(LIBRARIES) {
        let info = fmu_pack::describe(&block).unwrap();
        let html = fmu_pack::doc::render(&info, block.library.name).unwrap();
        assert!(html.contains(&format!("<h1>{}</h1>", block.identifier())));
    }
}
