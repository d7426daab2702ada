//! Lookup tables, 1-D and 2-D: linear interpolation, clamped at the ends as
//! Simulink's Lookup Table blocks do with "Use End Values" (no extrapolation).
//! Loaded with serde from JSON files in the FMU's `resources/`; every check
//! that fails names the file and what is wrong.

use std::path::Path;

use serde::Deserialize;
use serde::de::DeserializeOwned;

use crate::error::BlockError;

/// y(x), with `x` strictly increasing.
#[derive(Clone, Debug, Deserialize, PartialEq)]
pub struct Table1D {
    pub x: Vec<f64>,
    pub y: Vec<f64>,
}

/// z(x, y), `z[i][j]` at `(x[i], y[j])`, both axes strictly increasing.
#[derive(Clone, Debug, Deserialize, PartialEq)]
pub struct Table2D {
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub z: Vec<Vec<f64>>,
}

fn check_axis(axis: &[f64], what: &str) -> Result<(), String> {
    if axis.len() < 2 {
        return Err(format!("axis \"{what}\" needs at least 2 points, has {}", axis.len()));
    }
    if let Some(bad) = axis.iter().find(|v| !v.is_finite()) {
        return Err(format!("axis \"{what}\" holds a non-finite value {bad}"));
    }
    if let Some(i) = (1..axis.len()).find(|&i| axis[i] <= axis[i - 1]) {
        return Err(format!(
            "axis \"{what}\" is not strictly increasing: {} then {} at index {i}",
            axis[i - 1],
            axis[i]
        ));
    }
    Ok(())
}

fn check_values(values: &[f64], what: &str) -> Result<(), String> {
    match values.iter().find(|v| !v.is_finite()) {
        Some(bad) => Err(format!("\"{what}\" holds a non-finite value {bad}")),
        None => Ok(()),
    }
}

/// Finds the segment of `axis` that holds `u` (clamped) and the weight of its
/// upper point: `value = (1 - w) * v[i] + w * v[i + 1]`.
#[inline]
fn segment(axis: &[f64], u: f64) -> (usize, f64) {
    let n = axis.len();
    if u <= axis[0] {
        return (0, 0.0);
    }
    if u >= axis[n - 1] {
        return (n - 2, 1.0);
    }
    // Binary search: the last index with axis[i] <= u.
    let i = axis.partition_point(|&a| a <= u) - 1;
    let i = i.min(n - 2);
    (i, (u - axis[i]) / (axis[i + 1] - axis[i]))
}

impl Table1D {
    /// Checks the shape; `name` is used in the message.
    pub fn check(&self, name: &str) -> Result<(), String> {
        check_axis(&self.x, &format!("{name}.x"))?;
        if self.y.len() != self.x.len() {
            return Err(format!(
                "\"{name}.y\" has {} values for {} points of \"{name}.x\"",
                self.y.len(),
                self.x.len()
            ));
        }
        check_values(&self.y, &format!("{name}.y"))
    }

    #[inline]
    pub fn eval(&self, u: f64) -> f64 {
        let (i, w) = segment(&self.x, u);
        (1.0 - w) * self.y[i] + w * self.y[i + 1]
    }
}

impl Table2D {
    pub fn check(&self, name: &str) -> Result<(), String> {
        check_axis(&self.x, &format!("{name}.x"))?;
        check_axis(&self.y, &format!("{name}.y"))?;
        if self.z.len() != self.x.len() {
            return Err(format!("\"{name}.z\" has {} rows for {} points of \"{name}.x\"", self.z.len(), self.x.len()));
        }
        for (i, row) in self.z.iter().enumerate() {
            if row.len() != self.y.len() {
                return Err(format!(
                    "row {i} of \"{name}.z\" has {} values for {} points of \"{name}.y\"",
                    row.len(),
                    self.y.len()
                ));
            }
            check_values(row, &format!("{name}.z[{i}]"))?;
        }
        Ok(())
    }

    /// Bilinear interpolation, clamped on both axes.
    #[inline]
    pub fn eval(&self, u: f64, v: f64) -> f64 {
        let (i, wu) = segment(&self.x, u);
        let (j, wv) = segment(&self.y, v);
        let z0 = (1.0 - wv) * self.z[i][j] + wv * self.z[i][j + 1];
        let z1 = (1.0 - wv) * self.z[i + 1][j] + wv * self.z[i + 1][j + 1];
        (1.0 - wu) * z0 + wu * z1
    }
}

/// Parses a table file's text. `file` is used in the error message.
pub fn parse<T: DeserializeOwned>(file: &str, text: &str) -> Result<T, BlockError> {
    serde_json::from_str(text)
        .map_err(|e| BlockError::Table { file: file.to_string(), reason: format!("malformed JSON: {e}") })
}

/// Reads and parses a table file.
pub fn load<T: DeserializeOwned>(path: &Path) -> Result<T, BlockError> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path)
        .map_err(|e| BlockError::Table { file: file.clone(), reason: format!("cannot be read: {e}") })?;
    parse(&file, &text)
}

/// Turns a shape check's message into an error naming the file.
pub fn in_file(file: &Path, check: Result<(), String>) -> Result<(), BlockError> {
    check.map_err(|reason| BlockError::Table { file: file.display().to_string(), reason })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn t1() -> Table1D {
        Table1D { x: vec![0.0, 1.0, 3.0], y: vec![0.0, 10.0, 30.0] }
    }

    #[test]
    fn interpolates_linearly_and_clamps_at_the_ends() {
        let t = t1();
        assert_eq!(t.eval(0.5), 5.0);
        assert_eq!(t.eval(2.0), 20.0);
        assert_eq!(t.eval(1.0), 10.0);
        assert_eq!(t.eval(-5.0), 0.0);
        assert_eq!(t.eval(7.0), 30.0);
    }

    #[test]
    fn bilinear_interpolation_is_exact_on_a_bilinear_function() {
        // z = 2x + 3y + xy is reproduced exactly by bilinear interpolation.
        let f = |x: f64, y: f64| 2.0 * x + 3.0 * y + x * y;
        let x = vec![0.0, 1.0, 2.5];
        let y = vec![-1.0, 0.0, 4.0];
        let z = x.iter().map(|&a| y.iter().map(|&b| f(a, b)).collect()).collect();
        let t = Table2D { x, y, z };
        t.check("t").unwrap();
        for (u, v) in [(0.3, -0.5), (1.7, 2.0), (2.4, 3.9)] {
            assert!((t.eval(u, v) - f(u, v)).abs() < 1e-12);
        }
        // Clamped outside.
        assert!((t.eval(10.0, 10.0) - f(2.5, 4.0)).abs() < 1e-12);
    }

    #[test]
    fn a_non_increasing_axis_is_refused_with_the_place() {
        let t = Table1D { x: vec![0.0, 2.0, 1.0], y: vec![0.0, 1.0, 2.0] };
        let e = t.check("ocv").unwrap_err();
        assert!(e.contains("ocv.x") && e.contains("not strictly increasing"), "{e}");
    }

    #[test]
    fn a_ragged_table_is_refused() {
        let t = Table2D { x: vec![0.0, 1.0], y: vec![0.0, 1.0], z: vec![vec![0.0, 1.0], vec![2.0]] };
        assert!(t.check("map").unwrap_err().contains("row 1"));
    }

    #[test]
    fn malformed_json_and_a_missing_file_name_the_file() {
        let e = parse::<Table1D>("bad.json", "{ \"x\": [1, 2] ").unwrap_err();
        assert!(e.to_string().contains("bad.json") && e.to_string().contains("malformed"));
        let e = load::<Table1D>(Path::new("/nonexistent/t.json")).unwrap_err();
        assert!(e.to_string().contains("/nonexistent/t.json") && e.to_string().contains("cannot be read"));
    }
}
