//! The cell data file every battery reads (`cellFile`): its JSON schema,
//! the shipped notional cell, the loading, and the checks on its tables
//! (shape, an SOC axis covering 0..1, absolute temperatures, positive
//! voltages and resistances), each fault named with the file and the table.
//! Each block takes the tables it needs ([`Resistances`]); the physics over
//! them is in [`crate::cell`] (V0 and the stored energy) and the families'
//! modules.

use std::path::{Path, PathBuf};

use fmu_runtime::table::{self, Table1D, Table2D};
use fmu_runtime::{BlockError, Resource, Resources};
use serde::Deserialize;

use crate::cell::Ocv;

/// The file name of the shipped notional cell (the `cellFile` default).
pub const DEFAULT_CELL_FILE: &str = "nmc_25Ah_cell.json";

/// The shipped cell data, copied into every battery FMU's `resources/`.
pub const CELL_RESOURCE: Resource =
    Resource { file_name: DEFAULT_CELL_FILE, contents: include_str!("../resources/nmc_25Ah_cell.json") };

/// The cell data file's JSON schema. Each block reads the tables it needs
/// (`ocv` always); the others may be absent. Keys not listed are ignored
/// (a `description`).
#[derive(Deserialize)]
pub struct CellFile {
    /// V0 (V) over SOC (1).
    ocv: Option<Table1D>,
    /// R (Ohm) over SOC (1): the generic battery.
    resistance: Option<Table1D>,
    /// R (Ohm) over x = temperature (K), y = SOC (1).
    #[serde(rename = "resistanceThermal")]
    resistance_thermal: Option<Table2D>,
    /// Re (Ohm) over x = temperature (K), y = V0 (V): the pulse models.
    re: Option<Table2D>,
    /// Rt (Ohm) over x = temperature (K), y = V0 (V): the pulse models.
    rt: Option<Table2D>,
}

/// A unit's data as one block needs it: OCV and the resistances `R`.
#[derive(Clone, Debug)]
pub struct CellData<R> {
    /// The file the data came from (for error messages).
    pub file: PathBuf,
    pub ocv: Ocv,
    pub resistance: R,
}

/// The pulse models' two resistance tables over (temperature, V0).
#[derive(Clone, Debug)]
pub struct PulseResistances {
    /// Series resistance Re (Ohm).
    pub re: Table2D,
    /// Resistance Rt parallel to the capacitor (Ohm).
    pub rt: Table2D,
}

/// Battery: R(SOC).
pub type RintData = CellData<Table1D>;
/// BatteryThermalR: R(T, SOC).
pub type ThermalData = CellData<Table2D>;
/// The pulse batteries: Re(T, V0), Rt(T, V0).
pub type PulseData = CellData<PulseResistances>;

fn table_error(file: &Path, reason: String) -> BlockError {
    BlockError::Table { file: file.display().to_string(), reason }
}

fn required<T>(file: &Path, table: Option<T>, key: &str, needed_by: &str) -> Result<T, BlockError> {
    table.ok_or_else(|| table_error(file, format!("has no \"{key}\" table, which {needed_by} needs")))
}

fn check_positive(file: &Path, name: &str, values: &[f64]) -> Result<(), BlockError> {
    match values.iter().position(|&v| v <= 0.0) {
        Some(i) => Err(table_error(file, format!("\"{name}[{i}]\" = {} must be > 0", values[i]))),
        None => Ok(()),
    }
}

fn check_2d(file: &Path, name: &str, t: &Table2D, x_is_temperature: bool) -> Result<(), BlockError> {
    table::in_file(file, t.check(name))?;
    if x_is_temperature {
        // Kelvin: the temperature axis must be absolute.
        check_positive(file, &format!("{name}.x"), &t.x)?;
    }
    for (i, row) in t.z.iter().enumerate() {
        check_positive(file, &format!("{name}.z[{i}]"), row)?;
    }
    Ok(())
}

/// Reads the file and checks the OCV table: shape, an SOC axis covering
/// 0..1 (the stored energy is integrated from SOC 0) and positive voltages.
fn read(path: &Path) -> Result<(CellFile, Ocv), BlockError> {
    let mut file: CellFile = table::load(path)?;
    let ocv = required(path, file.ocv.take(), "ocv", "every battery")?;
    table::in_file(path, ocv.check("ocv"))?;
    let (x0, x1) = (ocv.x[0], ocv.x[ocv.x.len() - 1]);
    if x0 > 0.0 || x1 < 1.0 {
        return Err(table_error(path, format!("SOC axis \"ocv.x\" spans [{x0}, {x1}]; it must cover 0..1")));
    }
    check_positive(path, "ocv.y", &ocv.y)?;
    Ok((file, Ocv::new(ocv)))
}

/// The resistance tables one block reads from the cell file, checked:
/// R(SOC), R(T, SOC), or the pulse models' Re and Rt.
pub trait Resistances: Sized {
    /// Takes this block's tables out of the file read from `path`.
    fn take(path: &Path, file: CellFile) -> Result<Self, BlockError>;
}

/// Battery: `resistance`.
impl Resistances for Table1D {
    fn take(path: &Path, file: CellFile) -> Result<Self, BlockError> {
        let r = required(path, file.resistance, "resistance", "Battery")?;
        table::in_file(path, r.check("resistance"))?;
        check_positive(path, "resistance.y", &r.y)?;
        Ok(r)
    }
}

/// BatteryThermalR: `resistanceThermal`.
impl Resistances for Table2D {
    fn take(path: &Path, file: CellFile) -> Result<Self, BlockError> {
        let r = required(path, file.resistance_thermal, "resistanceThermal", "BatteryThermalR")?;
        check_2d(path, "resistanceThermal", &r, true)?;
        Ok(r)
    }
}

/// The pulse batteries: `re` and `rt`.
impl Resistances for PulseResistances {
    fn take(path: &Path, file: CellFile) -> Result<Self, BlockError> {
        let re = required(path, file.re, "re", "the pulse batteries")?;
        let rt = required(path, file.rt, "rt", "the pulse batteries")?;
        check_2d(path, "re", &re, true)?;
        check_2d(path, "rt", &rt, true)?;
        Ok(PulseResistances { re, rt })
    }
}

impl<R: Resistances> CellData<R> {
    /// Reads the `ocv` table and the block's resistance tables of the file
    /// named by `cellFile`.
    pub fn load(resources: &Resources<'_>, cell_file: &str) -> Result<Self, BlockError> {
        Self::load_path(&resources.resolve(cell_file))
    }

    pub fn load_path(path: &Path) -> Result<Self, BlockError> {
        let (file, ocv) = read(path)?;
        let resistance = R::take(path, file)?;
        Ok(CellData { file: path.to_path_buf(), ocv, resistance })
    }
}

impl PulseData {
    /// The smallest Rt anywhere in the table (Ohm): it sets the fastest time
    /// constant C (Rt + Rc) of the RC branch, for the step-size check.
    pub fn min_rt(&self) -> f64 {
        self.resistance.rt.z.iter().flatten().fold(f64::INFINITY, |m, &v| m.min(v))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cell::TEMPERATURE_K;
    use crate::testing::temp_file;

    fn shipped_path() -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("resources").join(DEFAULT_CELL_FILE)
    }

    #[test]
    fn the_shipped_file_is_the_resource_and_serves_every_block() {
        let text = std::fs::read_to_string(shipped_path()).unwrap();
        assert_eq!(text, CELL_RESOURCE.contents);
        RintData::load_path(&shipped_path()).unwrap();
        ThermalData::load_path(&shipped_path()).unwrap();
        let p = PulseData::load_path(&shipped_path()).unwrap();
        assert_eq!(p.min_rt(), 0.0002189);
    }

    #[test]
    fn the_shipped_data_is_consistent_at_25_degc() {
        let r = RintData::load_path(&shipped_path()).unwrap();
        let t = ThermalData::load_path(&shipped_path()).unwrap();
        let p = PulseData::load_path(&shipped_path()).unwrap();
        for soc in [0.0, 0.03, 0.25, 0.5, 0.77, 1.0] {
            // R(298.15 K, soc) of the thermal table is the generic R(soc).
            assert!((t.resistance.eval(TEMPERATURE_K, soc) - r.resistance.eval(soc)).abs() < 1e-15);
        }
        // Re + Rt = R at the table's own points (the V0 axis is the OCV there).
        for (k, &soc) in r.resistance.x.iter().enumerate() {
            let v0 = p.ocv.eval(soc);
            assert!((v0 - p.resistance.re.y[k]).abs() < 1e-12);
            let sum = p.resistance.re.eval(TEMPERATURE_K, v0) + p.resistance.rt.eval(TEMPERATURE_K, v0);
            assert!((sum - r.resistance.y[k]).abs() < 1e-12, "{soc}: {sum}");
        }
    }

    #[test]
    fn bad_files_are_refused_naming_the_file_and_the_fault() {
        let e = RintData::load_path(Path::new("/no/such/cell.json")).unwrap_err().to_string();
        assert!(e.contains("/no/such/cell.json") && e.contains("cannot be read"), "{e}");
        let bad = temp_file(
            "decreasing.json",
            r#"{"ocv": {"x": [0, 0.6, 0.5, 1], "y": [3, 3.5, 3.6, 4]},
            "resistance": {"x": [0, 1], "y": [0.001, 0.001]}}"#,
        );
        let e = RintData::load_path(&bad).unwrap_err().to_string();
        assert!(e.contains("decreasing.json") && e.contains("\"ocv.x\" is not strictly increasing"), "{e}");
        let short = temp_file(
            "short.json",
            r#"{"ocv": {"x": [0.1, 1], "y": [3, 4]},
            "resistance": {"x": [0, 1], "y": [0.001, 0.001]}}"#,
        );
        let e = RintData::load_path(&short).unwrap_err().to_string();
        assert!(e.contains("spans [0.1, 1]; it must cover 0..1"), "{e}");
        let no_r = temp_file("no_r.json", r#"{"ocv": {"x": [0, 1], "y": [3, 4]}}"#);
        let e = RintData::load_path(&no_r).unwrap_err().to_string();
        assert!(e.contains("has no \"resistance\" table, which Battery needs"), "{e}");
        let e = PulseData::load_path(&no_r).unwrap_err().to_string();
        assert!(e.contains("has no \"re\" table"), "{e}");
        let zero = temp_file(
            "zero_r.json",
            r#"{"ocv": {"x": [0, 1], "y": [3, 4]},
            "resistanceThermal": {"x": [250, 300], "y": [0, 1], "z": [[0.001, 0.001], [0.001, 0.0]]}}"#,
        );
        let e = ThermalData::load_path(&zero).unwrap_err().to_string();
        assert!(e.contains("\"resistanceThermal.z[1][1]\" = 0 must be > 0"), "{e}");
        let celsius = temp_file(
            "celsius.json",
            r#"{"ocv": {"x": [0, 1], "y": [3, 4]},
            "resistanceThermal": {"x": [-20, 25], "y": [0, 1], "z": [[0.001, 0.001], [0.001, 0.001]]}}"#,
        );
        let e = ThermalData::load_path(&celsius).unwrap_err().to_string();
        assert!(e.contains("\"resistanceThermal.x[0]\" = -20 must be > 0"), "{e}");
        let malformed = temp_file("malformed.json", r#"{"ocv": {"x": [0, 1], "y": [3, 4]"#);
        let e = RintData::load_path(&malformed).unwrap_err().to_string();
        assert!(e.contains("malformed.json") && e.contains("malformed JSON"), "{e}");
    }
}
