//! The safe half of the C boundary: the registry of a library's blocks, and
//! [`dispatch`], the one guard every exported function goes through.

use std::path::PathBuf;

use crate::block::Block;
use crate::error::FmiError;
use crate::instance::{Instance, Model};
use crate::model_info::{ModelInfo, describe};
use crate::state_machine::{self, FmiFunction, ModelState};

/// One block of a library, as `fmi2Instantiate` and the packaging tool see it.
#[derive(Clone, Copy)]
pub struct BlockEntry {
    pub identifier: &'static str,
    pub describe: fn() -> Result<ModelInfo, String>,
    pub instantiate: fn(PathBuf) -> Result<Box<dyn Model>, String>,
}

fn instantiate<B: Block>(resources: PathBuf) -> Result<Box<dyn Model>, String> {
    Ok(Box::new(Instance::<B>::new(resources)?))
}

/// The registry entry of block `B`: `pub const BLOCKS: &[BlockEntry] = &[entry::<MyBlock>()];`
pub const fn entry<B: Block>() -> BlockEntry {
    BlockEntry { identifier: B::IDENTIFIER, describe: describe::<B>, instantiate: instantiate::<B> }
}

/// Finds the block whose GUID is `guid`.
pub fn find_by_guid(blocks: &[BlockEntry], guid: &str) -> Option<BlockEntry> {
    blocks.iter().copied().find(|b| (b.describe)().is_ok_and(|info| info.guid == guid))
}

/// The guard: checks the state table for `function`, runs `body`, and on
/// failure moves the instance to `Error` (from where only the getters,
/// reset and free are possible, FMI 2.0 section 2.1.3). A `Fatal` instance
/// stays `Fatal`.
#[inline]
pub fn dispatch<R>(
    model: &mut dyn Model,
    function: FmiFunction,
    body: impl FnOnce(&mut dyn Model) -> Result<R, FmiError>,
) -> Result<R, FmiError> {
    let result = state_machine::check(function, model.state()).and_then(|()| body(model));
    if result.is_err() && model.state() != ModelState::Fatal {
        model.set_state(ModelState::Error);
    }
    result
}
