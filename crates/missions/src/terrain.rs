//! Terrain (IMPACT Toolbox v3.00 summary, section 9): the local grade and
//! rolling resistance the vehicle dynamics need, by 2-D interpolation in a
//! terrain map over the vehicle's x and y position in metres.

use std::path::PathBuf;

use fmu_runtime::block_variables;
use fmu_runtime::table::{self, Table2D};
use fmu_runtime::{Block, BlockError, DefaultExperiment, Documentation, Equation, Resource, Resources};
use serde::Deserialize;

/// The file name of the shipped notional map.
pub const DEFAULT_TERRAIN_FILE: &str = "terrain_hill.json";

pub const TERRAIN_RESOURCE: Resource =
    Resource { file_name: DEFAULT_TERRAIN_FILE, contents: include_str!("../resources/terrain_hill.json") };

/// The terrain file's JSON schema: two maps on one grid. `grade[i][j]` and
/// `rollingResistance[i][j]` are the values at `(x[i], y[j])`; other keys
/// (a `description`) are ignored.
#[derive(Deserialize)]
#[serde(rename_all = "camelCase")]
struct TerrainFile {
    x: Vec<f64>,
    y: Vec<f64>,
    grade: Vec<Vec<f64>>,
    rolling_resistance: Vec<Vec<f64>>,
}

/// The loaded terrain maps.
#[derive(Clone, Debug)]
pub struct TerrainMaps {
    pub file: PathBuf,
    /// Grade (rad) over (x, y).
    pub grade_rad: Table2D,
    /// Rolling-resistance coefficient (1) over (x, y).
    pub rolling_resistance: Table2D,
}

impl TerrainMaps {
    pub fn load(resources: &Resources<'_>, file_name: &str) -> Result<Self, BlockError> {
        let path = resources.resolve(file_name);
        let f: TerrainFile = table::load(&path)?;
        let maps = TerrainMaps {
            file: path,
            grade_rad: Table2D { x: f.x.clone(), y: f.y.clone(), z: f.grade },
            rolling_resistance: Table2D { x: f.x, y: f.y, z: f.rolling_resistance },
        };
        table::in_file(&maps.file, maps.check())?;
        Ok(maps)
    }

    /// Shape and physical range of both maps; the message names the map.
    pub fn check(&self) -> Result<(), String> {
        // Table2D::check names a map's parts "<map>.x", "<map>.y", "<map>.z": in the file they are "x", "y", "<map>".
        let in_file_terms = |map: &str, e: String| {
            e.replace(&format!("{map}.x"), "x").replace(&format!("{map}.y"), "y").replace(&format!("{map}.z"), map)
        };
        self.grade_rad.check("grade").map_err(|e| in_file_terms("grade", e))?;
        self.rolling_resistance.check("rollingResistance").map_err(|e| in_file_terms("rollingResistance", e))?;
        let half_pi = std::f64::consts::FRAC_PI_2;
        for (i, row) in self.grade_rad.z.iter().enumerate() {
            if let Some(j) = row.iter().position(|g| g.abs() >= half_pi) {
                return Err(format!(
                    "\"grade[{i}][{j}]\" = {} rad is not a slope angle (|grade| < pi/2 rad is required; grades are in \
                     rad, not percent or degrees)",
                    row[j]
                ));
            }
        }
        for (i, row) in self.rolling_resistance.z.iter().enumerate() {
            if let Some(j) = row.iter().position(|c| *c < 0.0) {
                return Err(format!(
                    "\"rollingResistance[{i}][{j}]\" = {} is negative (a rolling-resistance coefficient is >= 0)",
                    row[j]
                ));
            }
        }
        Ok(())
    }
}

const EQ_BILINEAR: Equation = Equation {
    text: "grade = G(x, y), rollingResistance = C(x, y): bilinear interpolation in the grid cell holding (x, y), \
           z = (1-u)(1-v) z00 + u(1-v) z10 + (1-u) v z01 + u v z11 with u, v the position's fractions of the cell; \
           x and y clamped to the grid's edges",
    source: "IMPACT summary section 9 (2-D interpolation in a terrain map over the vehicle's X and Y position in metres); \
             bilinear interpolation as Simulink's 2-D Lookup Table with \"Use End Values\"",
};

block_variables! {
    /// Grade and rolling resistance at the vehicle's position, from a terrain map.
    pub struct Terrain {
        /// Vehicle position along x (horizontal, from the vehicle dynamics)
        #[input(name = "position.x", unit = "m", display_unit = "km")]
        position_x_m: f64 = 0.0,
        /// Vehicle position along y (horizontal, 0 for a vehicle that drives along x)
        #[input(name = "position.y", unit = "m", display_unit = "km")]
        position_y_m: f64 = 0.0,

        /// Grade and rolling-resistance maps over an x-y grid (JSON; relative names are in the FMU's resources/)
        #[parameter(name = "terrainFile")]
        terrain_file: String = DEFAULT_TERRAIN_FILE,

        /// Slope angle along the direction of travel (+x), positive uphill
        #[output(name = "grade", unit = "rad", display_unit = "deg")]
        #[depends(position_x_m, position_y_m)]
        grade_rad: f64 = 0.0,
        /// Rolling-resistance coefficient of the ground
        #[output(name = "rollingResistance", unit = "1")]
        #[depends(position_x_m, position_y_m)]
        rolling_resistance: f64 = 0.0,
    }
}

impl Block for Terrain {
    const IDENTIFIER: &'static str = "Terrain";
    const DESCRIPTION: &'static str =
        "Terrain: local grade and rolling resistance by bilinear interpolation in a map over x and y position";
    const DOCUMENTATION: Documentation = Documentation {
        impact_name: "Terrain",
        purpose: "The terrain block gives the vehicle dynamics the local grade (slope angle, rad, positive uphill) \
            and the rolling-resistance coefficient at the vehicle's position, by bilinear interpolation in two maps \
            over an x-y grid in metres (the terrain file, JSON, in resources/; it can be replaced without \
            rebuilding). Wire the vehicle's position.x and position.y in, and grade and rollingResistance out to \
            the vehicle.",
        equations: &[EQ_BILINEAR],
        default_data: "NOTIONAL map terrain_hill.json (made up for this project): flat ground with rolling \
            resistance 0.04 (a track on firm ground, Wong, Theory of Ground Vehicles, ch. 2) and one hill, 40 m \
            high with a 400 m Gaussian radius, centred at x = 3000 m, y = 0, over a grid from x = 0 to 40 km and \
            y = -2 to 2 km; grade = atan(dz/dx), up to +/-3.5 deg on its flanks; rolling resistance up to 0.06 on \
            the hill. File format: {\"x\": [m, increasing], \"y\": [m, increasing], \"grade\": [[rad, one row per \
            x, one value per y]], \"rollingResistance\": [[1, likewise]]}.",
        limitations: "The grade map is the slope along +x, the direction of travel of a vehicle that drives along \
            x: the block does not know the heading, so for a turning vehicle the map must be made for its route. \
            Outside the grid the edge values hold (no extrapolation). No elevation output, no soil model beyond the \
            coefficient.",
    };
    const DEFAULT_EXPERIMENT: DefaultExperiment =
        DefaultExperiment { start_time: 0.0, stop_time: 1.0, step_size: 0.01 };
    const RESOURCES: &'static [Resource] = &[TERRAIN_RESOURCE];

    type Tables = TerrainMaps;

    fn load_tables(&self, resources: &Resources<'_>) -> Result<TerrainMaps, BlockError> {
        TerrainMaps::load(resources, &self.terrain_file)
    }

    fn outputs(&mut self, _time: f64, maps: &TerrainMaps) {
        // IMPACT summary section 9: 2-D interpolation in the terrain map (bilinear, clamped at the edges).
        self.grade_rad = maps.grade_rad.eval(self.position_x_m, self.position_y_m);
        self.rolling_resistance = maps.rolling_resistance.eval(self.position_x_m, self.position_y_m);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{Harness, Value, assert_close, temp_file};

    type T = Harness<Terrain>;

    fn with_file(path: &std::path::Path) -> T {
        T::init_with(&[("terrainFile", Value::String(path.to_str().unwrap()))])
    }

    #[test]
    fn values_are_bilinear_in_the_cell_and_clamped_at_the_edges() {
        // z = 1 + 2x + 3y + xy is reproduced exactly by bilinear interpolation.
        let map = temp_file(
            "terrain_bilinear.json",
            r#"{"x": [0, 10, 30], "y": [-5, 5],
                "grade": [[0.0, 0.1], [0.2, 0.3], [0.1, -0.1]],
                "rollingResistance": [[0.01, 0.02], [0.03, 0.05], [0.04, 0.04]]}"#,
        );
        let mut t = with_file(&map);
        t.set("position.x", 20.0);
        t.set("position.y", 2.5);
        // x halfway between 10 and 30, y at 3/4 from -5 to 5.
        let g = 0.5 * (0.25 * 0.2 + 0.75 * 0.3) + 0.5 * (0.25 * 0.1 + 0.75 * -0.1);
        assert_close(t.get("grade"), g, 1e-15);
        let c = 0.5 * (0.25 * 0.03 + 0.75 * 0.05) + 0.5 * 0.04;
        assert_close(t.get("rollingResistance"), c, 1e-15);
        t.step(0.1);
        assert_close(t.get("grade"), g, 1e-15);
        // Clamped beyond the grid.
        t.set("position.x", -100.0);
        t.set("position.y", 100.0);
        assert_eq!(t.get("grade"), 0.1);
        assert_eq!(t.get("rollingResistance"), 0.02);
    }

    #[test]
    fn the_shipped_map_is_flat_away_from_the_hill_and_climbs_before_its_top() {
        let mut t = T::init(&[("position.x", 100.0)]);
        assert!(t.get("grade").abs() < 1e-6, "{}", t.get("grade"));
        assert_close(t.get("rollingResistance"), 0.04, 1e-6);
        t.set("position.x", 2600.0);
        assert!(t.get("grade") > 0.05, "uphill before the top: {}", t.get("grade"));
        t.set("position.x", 3000.0);
        assert_eq!(t.get("grade"), 0.0);
        assert_close(t.get("rollingResistance"), 0.06, 1e-12);
        t.set("position.x", 3400.0);
        assert!(t.get("grade") < -0.05);
    }

    #[test]
    fn a_bad_terrain_file_is_refused_naming_the_file_and_the_fault() {
        let init_err = |name: &str, text: &str| {
            let p = temp_file(name, text);
            T::init_err_with(&[("terrainFile", Value::String(p.to_str().unwrap()))])
        };
        let e = init_err(
            "t_ragged.json",
            r#"{"x": [0, 1], "y": [0, 1], "grade": [[0, 0], [0]], "rollingResistance": [[0, 0], [0, 0]]}"#,
        );
        assert!(
            e.contains("t_ragged.json") && e.contains("row 1 of \"grade\" has 1 values for 2 points of \"y\""),
            "{e}"
        );
        let e = init_err(
            "t_degrees.json",
            r#"{"x": [0, 1], "y": [0, 1], "grade": [[0, 5], [0, 0]], "rollingResistance": [[0, 0], [0, 0]]}"#,
        );
        assert!(e.contains("t_degrees.json") && e.contains("\"grade[0][1]\" = 5 rad"), "{e}");
        let e = init_err(
            "t_neg.json",
            r#"{"x": [0, 1], "y": [0, 1], "grade": [[0, 0], [0, 0]], "rollingResistance": [[0, 0], [-0.1, 0]]}"#,
        );
        assert!(e.contains("\"rollingResistance[1][0]\" = -0.1 is negative"), "{e}");
        let e = init_err("t_missing_key.json", r#"{"x": [0, 1], "y": [0, 1], "grade": [[0, 0], [0, 0]]}"#);
        assert!(e.contains("t_missing_key.json") && e.contains("rollingResistance"), "{e}");
        let e = init_err("t_malformed.json", r#"{"x": [0, 1], "#);
        assert!(e.contains("t_malformed.json") && e.contains("malformed JSON"), "{e}");
        let e = T::init_err_with(&[("terrainFile", Value::String("/no/such/terrain.json"))]);
        assert!(e.contains("/no/such/terrain.json") && e.contains("cannot be read"), "{e}");
    }
}
