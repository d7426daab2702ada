//! Active Suspension (IMPACT Toolbox v3.00 summary, section 7): the
//! approximate electric power load of an active electromagnetic suspension
//! as a function of vehicle speed and terrain, from table data, drawn from
//! the DC bus as a current.

use std::path::PathBuf;

use fmu_runtime::block_variables;
use fmu_runtime::table::{self, Table1D};
use fmu_runtime::variables::Variability;
use fmu_runtime::{Block, BlockError, DefaultExperiment, Documentation, Equation, Log, Resource, Resources};
use serde::Deserialize;

/// The file name of the shipped notional data.
pub const DEFAULT_DATA_FILE: &str = "active_suspension_20t.json";

pub const DATA_RESOURCE: Resource =
    Resource { file_name: DEFAULT_DATA_FILE, contents: include_str!("../../resources/active_suspension_20t.json") };

/// One terrain class: its name and power over vehicle speed.
#[derive(Clone, Debug, Deserialize)]
pub struct TerrainClass {
    pub name: String,
    /// x = vehicle speed (m/s, >= 0), y = electric power drawn (W).
    pub power: Table1D,
}

/// The data file's JSON schema: `classes`, a list of [`TerrainClass`],
/// numbered 1, 2, ... by the `terrainClass` input. Other keys are ignored.
#[derive(Deserialize)]
struct DataFile {
    classes: Vec<TerrainClass>,
}

/// The loaded suspension power data.
#[derive(Clone, Debug)]
pub struct SuspensionData {
    pub file: PathBuf,
    pub classes: Vec<TerrainClass>,
}

impl SuspensionData {
    pub fn load(resources: &Resources<'_>, file_name: &str) -> Result<Self, BlockError> {
        let path = resources.resolve(file_name);
        let f: DataFile = table::load(&path)?;
        let d = SuspensionData { file: path, classes: f.classes };
        table::in_file(&d.file, d.check())?;
        Ok(d)
    }

    pub fn check(&self) -> Result<(), String> {
        if self.classes.is_empty() {
            return Err("\"classes\" holds no terrain class".into());
        }
        for (i, c) in self.classes.iter().enumerate() {
            c.power.check(&format!("classes[{i}].power"))?;
            if c.power.x[0] != 0.0 {
                return Err(format!(
                    "\"classes[{i}].power.x\" (vehicle speed, m/s) must start at 0, starts at {}",
                    c.power.x[0]
                ));
            }
        }
        Ok(())
    }

    /// The class numbered `terrain_class` (1-based), clamped to the classes there are.
    #[inline]
    pub fn class(&self, terrain_class: i32) -> &TerrainClass {
        &self.classes[(terrain_class.max(1) as usize - 1).min(self.classes.len() - 1)]
    }

    pub fn has_class(&self, terrain_class: i32) -> bool {
        terrain_class >= 1 && terrain_class as usize <= self.classes.len()
    }
}

const EQ_POWER: Equation = Equation {
    text: "power.demand = P_class(|vehicle.speed|): linear interpolation in the table of the terrain class, clamped \
           at its ends",
    source: "IMPACT summary section 7 (approximate power load of an active electromagnetic suspension from table data over \
             vehicle speed and terrain)",
};
const EQ_LOCKOUT: Equation = Equation {
    text: "powered = bus.voltage >= voltageMin; power = power.demand if powered, else 0",
    source: "definition (undervoltage lockout of the suspension's power electronics: a constant-power load is not \
             fed from a collapsed bus, so the current stays bounded by power.demand / voltageMin)",
};
const EQ_CURRENT: Equation = Equation {
    text: "bus.current = power / bus.voltage (0 when not powered; positive when drawing)",
    source: "power balance at the DC bus, P = V I (definition)",
};

block_variables! {
    /// The electric load of an active suspension on the DC bus.
    pub struct ActiveSuspension {
        /// Vehicle speed (its magnitude is used)
        #[input(name = "vehicle.speed", unit = "m/s", display_unit = "km/h")]
        vehicle_speed_m_s: f64 = 0.0,
        /// DC bus voltage, from the block that holds it
        #[input(name = "bus.voltage", unit = "V", min = 0.0, max = 1000.0)]
        bus_voltage_v: f64 = 600.0,
        /// Terrain class: the number of a table in the data file (1 = paved road in the shipped data)
        #[input(name = "terrainClass", min = 1.0)]
        terrain_class: i32 = 1,

        /// Suspension power over vehicle speed for each terrain class (JSON; relative names are in the FMU's resources/)
        #[parameter(name = "dataFile")]
        data_file: String = DEFAULT_DATA_FILE,
        /// Bus voltage below which the suspension's power electronics shut off (undervoltage lockout)
        #[parameter(name = "voltageMin", unit = "V", min = 1.0)]
        voltage_min_v: f64 = 200.0,

        /// Electric power drawn from the bus (0 in undervoltage lockout)
        #[output(name = "power", unit = "W", display_unit = "kW")]
        #[depends(vehicle_speed_m_s, bus_voltage_v, terrain_class)]
        power_w: f64 = 0.0,
        /// Current drawn from the DC bus (positive when drawing)
        #[output(name = "bus.current", unit = "A")]
        #[depends(vehicle_speed_m_s, bus_voltage_v, terrain_class)]
        bus_current_a: f64 = 0.0,
        /// Power the suspension asks for at this speed and terrain (the table value)
        #[output(name = "power.demand", unit = "W", display_unit = "kW")]
        #[depends(vehicle_speed_m_s, terrain_class)]
        power_demand_w: f64 = 0.0,
        /// True while the bus voltage is at or above voltageMin
        #[output(name = "powered")]
        #[depends(bus_voltage_v)]
        powered: bool = true,

        /// True from a communication point where the bus voltage was below voltageMin (for the warning)
        #[local(name = "undervoltage", variability = Some(Variability::Discrete))]
        undervoltage: bool = false,
    }
}

impl Block for ActiveSuspension {
    const IDENTIFIER: &'static str = "ActiveSuspension";
    const DESCRIPTION: &'static str =
        "Active suspension: electric power load over vehicle speed and terrain class (table), drawn as a bus current";
    const DOCUMENTATION: Documentation = Documentation {
        impact_name: "Active Suspension",
        purpose: "The approximate electric power load of an active electromagnetic suspension system, from a table \
            of power over vehicle speed for each terrain class. The block sits on the DC bus: the bus voltage \
            comes in, the current it draws goes out (positive when drawing). Below voltageMin the suspension's \
            power electronics shut off (undervoltage lockout): it draws nothing, `powered` is false, and a \
            warning is sent once each time the bus falls below that voltage.",
        equations: &[EQ_POWER, EQ_LOCKOUT, EQ_CURRENT],
        default_data: "NOTIONAL data (active_suspension_20t.json, made up for this project; not the UT-CEM \
            suspension simulation results the original block used) for a ~20 t tracked vehicle: four terrain \
            classes, 1 paved road, 2 secondary road, 3 cross-country, 4 rough cross-country; 500 W at standstill, \
            rising with speed to 5 kW (paved), 18.7 kW (secondary), 48 kW (cross-country) at 20 m/s, and to the \
            75 kW actuator rating on rough cross-country ground from 15 m/s. DC bus 600 V, voltageMin 200 V.",
        limitations: "An average power, no actuator dynamics and no regeneration peaks; the terrain enters only by \
            its class. A terrainClass that is not in the data file is an error at the next step (the outputs use \
            the nearest class meanwhile). Vehicle speeds beyond the table are clamped to its last value.",
    };
    const DEFAULT_EXPERIMENT: DefaultExperiment =
        DefaultExperiment { start_time: 0.0, stop_time: 1.0, step_size: 0.01 };
    const RESOURCES: &'static [Resource] = &[DATA_RESOURCE];

    type Tables = SuspensionData;

    fn load_tables(&self, resources: &Resources<'_>) -> Result<SuspensionData, BlockError> {
        SuspensionData::load(resources, &self.data_file)
    }

    fn initialize(&mut self, _: &SuspensionData) {
        self.undervoltage = false;
    }

    fn discrete_update(&mut self, time: f64, d: &SuspensionData, log: &mut dyn Log) -> Result<(), BlockError> {
        if !d.has_class(self.terrain_class) {
            return Err(BlockError::Physics {
                variable: "terrainClass",
                value: self.terrain_class as f64,
                reason: "is not a terrain class of the data file (1 up to the number of classes in dataFile)",
            });
        }
        let low = self.bus_voltage_v < self.voltage_min_v;
        if low && !self.undervoltage {
            log.warning(format_args!(
                "ActiveSuspension: bus.voltage = {} V is below voltageMin = {} V at t = {time} s; the suspension \
                 is shut off (draws no current) until the bus recovers",
                self.bus_voltage_v, self.voltage_min_v
            ));
        }
        self.undervoltage = low;
        Ok(())
    }

    fn outputs(&mut self, _time: f64, d: &SuspensionData) {
        // IMPACT summary section 7: table power over speed for the terrain class.
        self.power_demand_w = d.class(self.terrain_class).power.eval(self.vehicle_speed_m_s.abs());
        // Undervoltage lockout: voltageMin >= 1 V (declared), so the division below is bounded.
        self.powered = self.bus_voltage_v >= self.voltage_min_v;
        if self.powered {
            self.power_w = self.power_demand_w;
            // P = V I at the bus.
            self.bus_current_a = self.power_w / self.bus_voltage_v;
        } else {
            self.power_w = 0.0;
            self.bus_current_a = 0.0;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{Harness, Value, WarningCount, assert_close, temp_file};

    type S = Harness<ActiveSuspension>;

    #[test]
    fn power_comes_from_the_table_of_the_terrain_class_and_current_from_the_bus_voltage() {
        let mut s = S::init(&[("vehicle.speed", 11.25)]);
        // Paved: halfway between 1900 W (10 m/s) and 2500 W (12.5 m/s).
        assert_close(s.get("power"), 2200.0, 1e-14);
        assert_close(s.get("bus.current"), 2200.0 / 600.0, 1e-14);
        s.set_int("terrainClass", 3);
        assert_close(s.get("power"), 19250.0, 1e-14);
        s.set("bus.voltage", 550.0);
        assert_close(s.get("bus.current") * 550.0, 19250.0, 1e-13);
        // Reverse: the magnitude of the speed.
        s.set("vehicle.speed", -11.25);
        assert_close(s.get("power"), 19250.0, 1e-14);
        // Clamped above the last speed: rough ground at the actuator rating.
        s.set_int("terrainClass", 4);
        s.set("vehicle.speed", 30.0);
        assert_eq!(s.get("power"), 75000.0);
    }

    #[test]
    fn below_voltage_min_nothing_is_drawn_and_one_warning_says_so() {
        let mut s = S::init(&[("vehicle.speed", 10.0)]);
        let mut log = WarningCount::default();
        s.set("bus.voltage", 0.0);
        assert_eq!((s.get("power"), s.get("bus.current")), (0.0, 0.0));
        assert!(!s.get_bool("powered"));
        assert_eq!(s.get("power.demand"), 1900.0);
        for _ in 0..5 {
            s.step_logged(0.01, &mut log);
        }
        assert_eq!(log.warnings, 1, "{:?}", log.messages);
        assert!(log.messages[0].contains("bus.voltage = 0 V is below voltageMin = 200 V"), "{}", log.messages[0]);
        // Recovery, then a second sag: a second warning.
        s.set("bus.voltage", 600.0);
        s.step_logged(0.01, &mut log);
        assert!(s.get_bool("powered"));
        s.set("bus.voltage", 150.0);
        s.step_logged(0.01, &mut log);
        assert_eq!(log.warnings, 2);
    }

    #[test]
    fn a_terrain_class_not_in_the_file_is_an_error_naming_it() {
        let mut s = S::init(&[]);
        s.set_int("terrainClass", 7);
        let e = s.step_err(0.01);
        assert!(e.contains("\"terrainClass\" = 7") && e.contains("not a terrain class"), "{e}");
    }

    #[test]
    fn a_bad_data_file_is_refused_naming_the_file() {
        let bad = temp_file("as_bad.json", r#"{"classes": [{"name": "x", "power": {"x": [1, 2], "y": [0, 1]}}]}"#);
        let e = S::init_err_with(&[("dataFile", Value::String(bad.to_str().unwrap()))]);
        assert!(e.contains("as_bad.json") && e.contains("must start at 0"), "{e}");
        let bad = temp_file("as_empty.json", r#"{"classes": []}"#);
        let e = S::init_err_with(&[("dataFile", Value::String(bad.to_str().unwrap()))]);
        assert!(e.contains("no terrain class"), "{e}");
    }
}
