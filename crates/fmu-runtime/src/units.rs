//! The units a block may declare, with their SI base-unit exponents and the
//! display units people think in. `UnitDefinitions` in the XML are written
//! from this table (FMI 2.0.4 standard, section 2.2.2), and a declaration
//! naming a unit that is not here is refused by [`crate::model_info::describe`].

/// Exponents of the SI base units, plus `rad` as FMI 2.0 allows
/// (order: kg, m, s, A, K, mol, cd, rad) and a factor to them.
#[derive(Clone, Copy, Debug)]
pub struct BaseUnit {
    pub kg: i8,
    pub m: i8,
    pub s: i8,
    pub a: i8,
    pub k: i8,
    pub rad: i8,
}

/// A display unit: `display = factor * value + offset` (FMI 2.0 section 2.2.2).
#[derive(Clone, Copy, Debug)]
pub struct DisplayUnit {
    pub name: &'static str,
    pub factor: f64,
    pub offset: f64,
}

#[derive(Clone, Copy, Debug)]
pub struct Unit {
    pub name: &'static str,
    pub base: BaseUnit,
    pub display: &'static [DisplayUnit],
}

const fn b(kg: i8, m: i8, s: i8, a: i8, k: i8, rad: i8) -> BaseUnit {
    BaseUnit { kg, m, s, a, k, rad }
}

const fn d(name: &'static str, factor: f64) -> DisplayUnit {
    DisplayUnit { name, factor, offset: 0.0 }
}

/// rad/s to rpm: 60 / (2 pi).
const RPM_PER_RAD_S: f64 = 60.0 / (2.0 * std::f64::consts::PI);

pub const UNITS: &[Unit] = &[
    Unit { name: "1", base: b(0, 0, 0, 0, 0, 0), display: &[d("%", 100.0)] },
    Unit { name: "s", base: b(0, 0, 1, 0, 0, 0), display: &[d("ms", 1e3), d("h", 1.0 / 3600.0)] },
    Unit { name: "1/s", base: b(0, 0, -1, 0, 0, 0), display: &[] },
    Unit { name: "rad", base: b(0, 0, 0, 0, 0, 1), display: &[d("deg", 180.0 / std::f64::consts::PI)] },
    Unit { name: "rad/s", base: b(0, 0, -1, 0, 0, 1), display: &[d("rpm", RPM_PER_RAD_S)] },
    Unit { name: "rad/s2", base: b(0, 0, -2, 0, 0, 1), display: &[] },
    Unit { name: "N.m", base: b(1, 2, -2, 0, 0, 0), display: &[d("kN.m", 1e-3)] },
    Unit { name: "N.m/s", base: b(1, 2, -3, 0, 0, 0), display: &[] },
    Unit { name: "N.m.s/rad", base: b(1, 2, -1, 0, 0, -1), display: &[] },
    Unit { name: "kg.m2", base: b(1, 2, 0, 0, 0, 0), display: &[] },
    Unit { name: "N", base: b(1, 1, -2, 0, 0, 0), display: &[d("kN", 1e-3)] },
    Unit { name: "W", base: b(1, 2, -3, 0, 0, 0), display: &[d("kW", 1e-3)] },
    Unit { name: "J", base: b(1, 2, -2, 0, 0, 0), display: &[d("kJ", 1e-3), d("MJ", 1e-6), d("kWh", 1.0 / 3.6e6)] },
    Unit { name: "kg", base: b(1, 0, 0, 0, 0, 0), display: &[] },
    Unit { name: "kg/s", base: b(1, 0, -1, 0, 0, 0), display: &[d("g/s", 1e3), d("kg/h", 3600.0)] },
    // Specific fuel consumption: 1 kg/J = 1e3 g per (1 / 3.6e6) kW.h = 3.6e9 g/(kW.h).
    Unit { name: "kg/J", base: b(0, -2, 2, 0, 0, 0), display: &[d("g/(kW.h)", 3.6e9)] },
    Unit { name: "m", base: b(0, 1, 0, 0, 0, 0), display: &[d("km", 1e-3)] },
    Unit { name: "m2", base: b(0, 2, 0, 0, 0, 0), display: &[] },
    Unit { name: "m/s", base: b(0, 1, -1, 0, 0, 0), display: &[d("km/h", 3.6)] },
    Unit { name: "m/s2", base: b(0, 1, -2, 0, 0, 0), display: &[] },
    Unit { name: "m3/s", base: b(0, 3, -1, 0, 0, 0), display: &[d("l/min", 6e4)] },
    Unit { name: "Pa", base: b(1, -1, -2, 0, 0, 0), display: &[d("kPa", 1e-3), d("bar", 1e-5)] },
    Unit {
        name: "K",
        base: b(0, 0, 0, 0, 1, 0),
        display: &[DisplayUnit { name: "degC", factor: 1.0, offset: -273.15 }],
    },
    Unit { name: "V", base: b(1, 2, -3, -1, 0, 0), display: &[d("kV", 1e-3)] },
    Unit { name: "A", base: b(0, 0, 0, 1, 0, 0), display: &[] },
    // Charge: 1 A.h = 3600 C.
    Unit { name: "C", base: b(0, 0, 1, 1, 0, 0), display: &[d("A.h", 1.0 / 3600.0)] },
    Unit { name: "Ohm", base: b(1, 2, -3, -2, 0, 0), display: &[d("mOhm", 1e3)] },
    Unit { name: "F", base: b(-1, -2, 4, 2, 0, 0), display: &[] },
    Unit { name: "H", base: b(1, 2, -2, -2, 0, 0), display: &[d("mH", 1e3)] },
    Unit { name: "Wb", base: b(1, 2, -2, -1, 0, 0), display: &[] },
    Unit { name: "Hz", base: b(0, 0, -1, 0, 0, 0), display: &[] },
    Unit { name: "kg/m3", base: b(1, -3, 0, 0, 0, 0), display: &[] },
    Unit { name: "W/K", base: b(1, 2, -3, 0, -1, 0), display: &[] },
    Unit { name: "J/K", base: b(1, 2, -2, 0, -1, 0), display: &[] },
    Unit { name: "J/(kg.K)", base: b(0, 2, -2, 0, -1, 0), display: &[] },
    Unit { name: "Pa.s", base: b(1, -1, -1, 0, 0, 0), display: &[] },
];

pub fn find(name: &str) -> Option<&'static Unit> {
    UNITS.iter().find(|u| u.name == name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unit_names_are_unique() {
        for (i, u) in UNITS.iter().enumerate() {
            assert!(UNITS[i + 1..].iter().all(|v| v.name != u.name), "{}", u.name);
        }
    }

    #[test]
    fn display_factors_match_hand_conversions() {
        let rpm = find("rad/s").unwrap().display[0];
        assert!((rpm.factor * 2.0 * std::f64::consts::PI - 60.0).abs() < 1e-12);
        // 200 g/(kW.h), a good diesel, is 5.556e-8 kg/J.
        let sfc = find("kg/J").unwrap().display[0];
        assert!((sfc.factor * 200.0 / 3.6e9 - 200.0).abs() < 1e-9);
    }
}
