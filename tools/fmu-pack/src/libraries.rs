//! The one table of IMPACT libraries the tool packages. Adding a library is
//! one line here (plus its crate in `Cargo.toml`): the tool links the
//! library's rlib to read each block's declaration, and copies the
//! library's cdylib into every FMU of that library.

use fmu_runtime::BlockEntry;

/// One library: its blocks and the cdylib crate that exports them.
#[derive(Clone, Copy)]
pub struct Library {
    /// The library crate's name (`engines`).
    pub name: &'static str,
    /// The library's `BLOCKS` table.
    pub blocks: &'static [BlockEntry],
    /// The cargo package of the library's cdylib (`engines-fmu`).
    pub cdylib_package: &'static str,
}

impl Library {
    /// The cdylib's crate name as cargo reports it (`engines_fmu`): the
    /// package name with dashes turned into underscores.
    pub fn cdylib_target(&self) -> String {
        self.cdylib_package.replace('-', "_")
    }
}

/// Every library, in catalogue order (the README's table of blocks).
pub const LIBRARIES: &[Library] = &[
    Library { name: "engines", blocks: engines::BLOCKS, cdylib_package: "engines-fmu" },
    Library { name: "machines", blocks: machines::BLOCKS, cdylib_package: "machines-fmu" },
    Library { name: "batteries", blocks: batteries::BLOCKS, cdylib_package: "batteries-fmu" },
    Library { name: "vehicles", blocks: vehicles::BLOCKS, cdylib_package: "vehicles-fmu" },
    Library { name: "thermal", blocks: thermal::BLOCKS, cdylib_package: "thermal-fmu" },
    Library { name: "loads", blocks: loads::BLOCKS, cdylib_package: "loads-fmu" },
    Library { name: "pulsedpower", blocks: pulsedpower::BLOCKS, cdylib_package: "pulsedpower-fmu" },
    Library { name: "missions", blocks: missions::BLOCKS, cdylib_package: "missions-fmu" },
    Library { name: "controls", blocks: controls::BLOCKS, cdylib_package: "controls-fmu" },
];

/// One block and the library it belongs to.
#[derive(Clone, Copy)]
pub struct PackagedBlock {
    pub library: &'static Library,
    pub entry: BlockEntry,
}

impl PackagedBlock {
    pub fn identifier(&self) -> &'static str {
        self.entry.identifier
    }
}

/// Every block of `libraries`, in table order.
pub fn all_blocks(libraries: &'static [Library]) -> Vec<PackagedBlock> {
    libraries
        .iter()
        .flat_map(|library| library.blocks.iter().map(move |&entry| PackagedBlock { library, entry }))
        .collect()
}

/// The blocks named by `names` (all of them when `names` is empty), or, for
/// a name that is not a block, an error listing the identifiers there are.
pub fn select(blocks: &[PackagedBlock], names: &[String]) -> Result<Vec<PackagedBlock>, String> {
    if names.is_empty() {
        return Ok(blocks.to_vec());
    }
    let mut chosen = Vec::with_capacity(names.len());
    let mut unknown = Vec::new();
    for name in names {
        // Accept `EngineSpeedIn.fmu` too, as a shell completion would give it.
        let name = name.strip_suffix(".fmu").unwrap_or(name);
        match blocks.iter().find(|b| b.identifier() == name) {
            Some(b) if !chosen.iter().any(|c: &PackagedBlock| c.identifier() == name) => chosen.push(*b),
            Some(_) => {}
            None => unknown.push(name.to_string()),
        }
    }
    if unknown.is_empty() {
        Ok(chosen)
    } else {
        let known: Vec<&str> = blocks.iter().map(|b| b.identifier()).collect();
        Err(format!(
            "unknown block{} {}; the known identifiers are:\n  {}",
            if unknown.len() == 1 { "" } else { "s" },
            unknown.iter().map(|n| format!("\"{n}\"")).collect::<Vec<_>>().join(", "),
            known.join("\n  ")
        ))
    }
}
