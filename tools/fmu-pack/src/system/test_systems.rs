//! The descriptions the system module's tests load.

use super::{LoadError, System, load};
use crate::libraries::{LIBRARIES, all_blocks};

pub fn demo_vehicle() -> String {
    std::fs::read_to_string(crate::workspace_root().join("tools/systems/DemoVehicle.json")).unwrap()
}

/// An engine loaded by windage: the shaft pair of the IMPACT summary's normal causality.
pub const SMALL: &str = r#"{
  "name": "Small", "description": "engine and windage",
  "experiment": {"startTime": 0.0, "stopTime": 1.0, "stepSize": 0.01},
  "components": [
    {"name": "engine", "fmu": "EngineSpeedOut", "parameters": {"ratedPower": 200000.0, "on": true}},
    {"name": "load", "fmu": "Windage", "parameters": {}}
  ],
  "connections": [
    {"from": ["engine", "shaft.speed"], "to": ["load", "shaft.speed"]},
    {"from": ["load", "shaft.torque"], "to": ["engine", "shaft.torque"]}
  ],
  "outputs": [{"name": "engine.speed", "from": ["engine", "shaft.speed"]}],
  "parameters": [{"name": "engine.ratedPower", "to": [["engine", "ratedPower"]], "description": "P"}]
}"#;

/// [`load()`] against every library's blocks, its error as the message a user reads.
pub fn load_text(text: &str) -> Result<System, String> {
    load(text, &all_blocks(LIBRARIES)).map_err(|e: LoadError| e.to_string())
}
