//! Windage (IMPACT Toolbox v3.00 summary, section 7): the gas friction loss of
//! a rotor spinning in its housing at a constant (vacuum) pressure.
//!
//! The law chosen: the enclosed rotating disk, whose friction moment is
//! written with a moment coefficient C_M as M = C_M * rho * w^2 * r^5 / 2
//! (J. W. Daily and R. E. Nece, "Chamber dimension effects on induced flow
//! and frictional resistance of enclosed rotating disks", ASME J. Basic
//! Engineering 82, 1960, pp. 217-232; the same form as the free rotating
//! disk in Schlichting, "Boundary-Layer Theory"), with the gas density from
//! the ideal gas law rho = p / (R T). With C_M held constant the loss is
//! P = M w ~ p w^3: proportional to the housing pressure and to the cube of
//! the speed.

use fmu_runtime::block_variables;
use fmu_runtime::{Block, BlockError, DefaultExperiment, Documentation, Equation};

use super::sign;

/// Specific gas constant of dry air, J/(kg.K): R_universal / M_air = 8.314462 / 0.0289647.
pub const GAS_CONSTANT_AIR: f64 = 287.05;

const EQ_DENSITY: Equation =
    Equation { text: "gasDensity = pressure / (gasConstant * gasTemperature)", source: "ideal gas law (p = rho R T)" };
const EQ_MOMENT: Equation = Equation {
    text: "shaft.torque = -0.5 * momentCoefficient * gasDensity * rotorRadius^5 * w * |w| (applied to the shaft, \
           opposing its rotation)",
    source: "enclosed rotating disk friction moment M = C_M rho w^2 r^5 / 2 (Daily & Nece, ASME J. Basic Eng. 82, \
             1960), opposing the rotation; the one sign rule of every shaft port (docs/conventions.md)",
};
const EQ_LOSS: Equation = Equation {
    text: "power.loss = -shaft.torque * w = 0.5 * momentCoefficient * gasDensity * rotorRadius^5 * |w|^3 (~ pressure * w^3)",
    source: "P = T w (definition)",
};

block_variables! {
    /// Windage of a rotor at a constant housing pressure.
    pub struct Windage {
        /// Speed of the rotor
        #[input(name = "shaft.speed", unit = "rad/s", display_unit = "rpm")]
        shaft_speed_rad_s: f64 = 0.0,

        /// Constant (vacuum) pressure of the gas in the housing
        #[parameter(name = "pressure", unit = "Pa", display_unit = "kPa", min = 0.0)]
        pressure_pa: f64 = 10.0,
        /// Temperature of the gas in the housing
        #[parameter(name = "gasTemperature", unit = "K", display_unit = "degC", min = 0.0)]
        gas_temperature_k: f64 = 300.0,
        /// Specific gas constant of the gas (287.05 for air)
        #[parameter(name = "gasConstant", unit = "J/(kg.K)", min = 0.0)]
        gas_constant: f64 = GAS_CONSTANT_AIR,
        /// Outer radius of the rotor
        #[parameter(name = "rotorRadius", unit = "m", min = 0.0)]
        rotor_radius_m: f64 = 0.45,
        /// Moment coefficient C_M of the rotor in its housing (both faces), held constant
        #[parameter(name = "momentCoefficient", unit = "1", min = 0.0)]
        moment_coefficient: f64 = 0.1,

        /// Gas density in the housing, from the ideal gas law
        #[calculated_parameter(name = "gasDensity", unit = "kg/m3")]
        gas_density_kg_m3: f64 = 0.0,

        /// Windage drag torque applied to the shaft, positive in the direction of positive speed (so negative while it turns forward)
        #[output(name = "shaft.torque", unit = "N.m")]
        #[depends(shaft_speed_rad_s)]
        shaft_torque_n_m: f64 = 0.0,
        /// Windage loss
        #[output(name = "power.loss", unit = "W", display_unit = "kW")]
        #[depends(shaft_speed_rad_s)]
        power_loss_w: f64 = 0.0,
    }
}

impl Windage {
    fn density(&self) -> f64 {
        // Ideal gas: rho = p / (R T).
        self.pressure_pa / (self.gas_constant * self.gas_temperature_k)
    }
}

impl Block for Windage {
    const IDENTIFIER: &'static str = "Windage";
    const DESCRIPTION: &'static str = "Windage: gas friction loss of a rotor at constant vacuum pressure, ~ p w^3";
    const DOCUMENTATION: Documentation = Documentation {
        impact_name: "Windage",
        purpose: "The windage loss of a rotating machine as a function of speed at a constant vacuum pressure in \
            its housing: the friction moment of a disk rotating in an enclosure, with a constant moment \
            coefficient and the gas density of the ideal gas law, so that the loss grows with the pressure and \
            with the cube of the speed. The rotor's speed comes in, the drag torque goes back (normal causality). Sign rule of every shaft port: shaft.torque is the \
            torque applied to the shaft, positive in the direction of positive speed, so the drag of a \
            forward-turning shaft is negative and connects to a flywheel's or an engine's shaft.torque input \
            without a sign change.",
        equations: &[EQ_DENSITY, EQ_MOMENT, EQ_LOSS],
        default_data: "Notional vacuum housing of the 10 kg.m2 flywheel (Flywheel default data): rotor radius \
            0.45 m, air at 10 Pa (a rough vacuum) and 300 K, so gasDensity = 1.161e-4 kg/m3; momentCoefficient \
            0.1, of the order of the laminar enclosed-disk values at the low Reynolds numbers of such a vacuum. \
            At 1000 rad/s: -0.107 N.m (a drag) and 107 W.",
        limitations: "The moment coefficient is constant, whereas it depends on the Reynolds number (w r^2 / nu) and \
            on the clearance to the housing walls (Daily & Nece's four flow regimes); fit it at the operating \
            speed and pressure. At very low pressure, where the mean free path of the gas exceeds the clearance, \
            the flow is no longer a continuum and the p w^3 law no longer holds. The pressure is constant.",
    };
    const DEFAULT_EXPERIMENT: DefaultExperiment =
        DefaultExperiment { start_time: 0.0, stop_time: 1.0, step_size: 0.01 };

    fmu_runtime::no_tables!();

    fn validate(&self, _: &()) -> Result<(), BlockError> {
        for (name, value) in [("gasConstant", self.gas_constant), ("gasTemperature", self.gas_temperature_k)] {
            if value <= 0.0 {
                return Err(BlockError::InvalidParameter {
                    name,
                    value,
                    reason: "must be > 0 (the gas density is pressure / (gasConstant * gasTemperature))",
                });
            }
        }
        Ok(())
    }

    fn initialize(&mut self, _: &()) {
        self.gas_density_kg_m3 = self.density();
    }

    fn outputs(&mut self, _time: f64, _: &()) {
        let w = self.shaft_speed_rad_s;
        let rho = self.density();
        self.gas_density_kg_m3 = rho;
        // Daily & Nece: M = C_M rho w^2 r^5 / 2, opposing the rotation: applied to the
        // shaft it is negative for a forward-turning shaft (blocks.md sign rule).
        self.shaft_torque_n_m = -0.5 * self.moment_coefficient * rho * self.rotor_radius_m.powi(5) * w * w * sign(w);
        // P = T w: the power the drag takes from the shaft.
        self.power_loss_w = -self.shaft_torque_n_m * w;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{Harness, assert_close};

    type W = Harness<Windage>;

    #[test]
    fn the_default_loss_at_1000_rad_s() {
        let mut w = W::init(&[("shaft.speed", 1000.0)]);
        let rho = 10.0 / (287.05 * 300.0);
        assert_close(w.get("gasDensity"), rho, 1e-15);
        let t = 0.5 * 0.1 * rho * 0.45f64.powi(5) * 1.0e6;
        assert_close(w.get("shaft.torque"), -t, 1e-14);
        assert_close(w.get("power.loss"), t * 1000.0, 1e-14);
        assert!((w.get("power.loss") - 107.14).abs() < 0.01, "{}", w.get("power.loss"));
    }

    #[test]
    fn the_loss_goes_with_speed_cubed_and_with_pressure() {
        let loss = |p: f64, speed: f64| {
            let mut w = W::init(&[("pressure", p), ("shaft.speed", speed)]);
            w.get("power.loss")
        };
        assert_close(loss(10.0, 600.0) / loss(10.0, 300.0), 8.0, 1e-13);
        assert_close(loss(40.0, 300.0) / loss(10.0, 300.0), 4.0, 1e-13);
        assert_eq!(loss(0.0, 300.0), 0.0);
        // Reverse rotation: same loss, torque of the other sign (positive: it opposes a backward rotation).
        let mut w = W::init(&[("shaft.speed", -500.0)]);
        assert!(w.get("shaft.torque") > 0.0);
        assert_close(w.get("power.loss"), loss(10.0, 500.0), 1e-14);
    }

    #[test]
    fn a_zero_gas_temperature_is_refused() {
        assert!(W::init_err(&[("gasTemperature", 0.0)]).contains("\"gasTemperature\" = 0 is invalid"));
    }
}
