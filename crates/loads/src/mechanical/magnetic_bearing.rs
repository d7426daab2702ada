//! Active Magnetic Bearing (IMPACT Toolbox v3.00 summary, section 7): shaft
//! speed and bearing force in; drag torque, rotating loss and electric loss
//! out. The loss model is [`super::magnetic_losses`], shared with the
//! flywheels on magnetic bearings.

use fmu_runtime::block_variables;
use fmu_runtime::{Block, BlockError, DefaultExperiment, Documentation, Equation, Resource, Resources};

use super::magnetic_losses::{self as mb, BearingLosses};

const EQ_POWERS: Equation = Equation {
    text: "shaft.torque = -T_bearing (the drag applied to the shaft, opposing its rotation); power.loss = P_rot = \
           -shaft.torque * shaft.speed; power.electric = P_el",
    source: "P = T w (definition); IMPACT summary section 7 (electric and rotating losses); the one sign rule of every shaft \
             port (docs/conventions.md)",
};

block_variables! {
    /// The losses of an active magnetic bearing at a speed and a force.
    pub struct MagneticBearing {
        /// Speed of the supported shaft
        #[input(name = "shaft.speed", unit = "rad/s", display_unit = "rpm")]
        shaft_speed_rad_s: f64 = 0.0,
        /// Force the bearing carries (its magnitude is used)
        #[input(name = "force", unit = "N", display_unit = "kN", min = 0.0, max = 5000.0)]
        force_n: f64 = 1962.0,

        // lossFile, baseSpeed, eddyFraction
        use super::magnetic_losses::bearing_parameters {
            prefix: "",
            loss_file_doc: "Electric and rotating losses over force (JSON; relative names are in the FMU's resources/)",
        };

        /// Drag torque the bearing applies to the shaft, positive in the direction of positive speed (so negative while it turns forward; 0 at rest)
        #[output(name = "shaft.torque", unit = "N.m")]
        #[depends(shaft_speed_rad_s, force_n)]
        shaft_torque_n_m: f64 = 0.0,
        /// Rotating loss taken from the shaft (eddy plus hysteresis)
        #[output(name = "power.loss", unit = "W", display_unit = "kW")]
        #[depends(shaft_speed_rad_s, force_n)]
        power_loss_w: f64 = 0.0,
        /// Electric loss of the coils and amplifiers, drawn from the bearing's electric supply
        #[output(name = "power.electric", unit = "W", display_unit = "kW")]
        #[depends(force_n)]
        power_electric_w: f64 = 0.0,
        /// Eddy-current part of the rotating loss (~ speed squared)
        #[output(name = "power.eddy", unit = "W", display_unit = "kW")]
        #[depends(shaft_speed_rad_s, force_n)]
        power_eddy_w: f64 = 0.0,
        /// Hysteresis part of the rotating loss (~ speed)
        #[output(name = "power.hysteresis", unit = "W", display_unit = "kW")]
        #[depends(shaft_speed_rad_s, force_n)]
        power_hysteresis_w: f64 = 0.0,
    }
}

impl Block for MagneticBearing {
    const IDENTIFIER: &'static str = "MagneticBearing";
    const DESCRIPTION: &'static str =
        "Active magnetic bearing: electric and rotating losses over force at a base speed, eddy ~ w^2, hysteresis ~ w";
    const DOCUMENTATION: Documentation = Documentation {
        impact_name: "Active Magnetic Bearing",
        purpose: "An approximate model of an active magnetic bearing with a defined relation between air-gap flux \
            and force. The electric losses and the rotating losses are interpolated linearly over the bearing \
            force at the base speed; the rotating losses, eddy currents and hysteresis in the rotor core, are \
            scaled with the speed (eddy with speed squared, hysteresis with speed) and returned as a drag torque \
            on the shaft. The shaft's speed comes in, the drag torque goes back (normal causality). Sign rule of every shaft port: shaft.torque is the \
            torque applied to the shaft, positive in the direction of positive speed, so the drag of a \
            forward-turning shaft is negative and connects to a flywheel's or an engine's shaft.torque input \
            without a sign change.",
        equations: &[mb::EQ_INTERPOLATION, mb::EQ_SEPARATION, mb::EQ_TORQUE, EQ_POWERS],
        default_data: mb::DEFAULT_DATA,
        limitations: "Quasi-static: no rotor dynamics, no control loop, no gyroscopic loads; the force is an \
            input. The tables are clamped at their ends. The hysteresis torque is constant in magnitude at any \
            non-zero speed and 0 at rest (no static friction).",
    };
    const DEFAULT_EXPERIMENT: DefaultExperiment =
        DefaultExperiment { start_time: 0.0, stop_time: 1.0, step_size: 0.01 };
    const RESOURCES: &'static [Resource] = &[mb::LOSS_RESOURCE];

    type Tables = BearingLosses;

    fn load_tables(&self, resources: &Resources<'_>) -> Result<BearingLosses, BlockError> {
        self.load_losses(resources)
    }

    fn validate(&self, _: &BearingLosses) -> Result<(), BlockError> {
        self.check_base_speed()
    }

    fn outputs(&mut self, _time: f64, losses: &BearingLosses) {
        let p = losses.at(self.bearing(), self.force_n, self.shaft_speed_rad_s);
        // The drag applied to the shaft: negative for a forward-turning shaft (blocks.md sign rule).
        self.shaft_torque_n_m = -p.torque_n_m;
        self.power_loss_w = p.rotating_w;
        self.power_electric_w = p.electric_w;
        self.power_eddy_w = p.eddy_w;
        self.power_hysteresis_w = p.hysteresis_w;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{Harness, assert_close};

    type M = Harness<MagneticBearing>;

    fn at(speed: f64, force: f64) -> (f64, f64, f64, f64, f64) {
        let mut m = M::init(&[("shaft.speed", speed), ("force", force)]);
        m.step(0.01);
        (
            m.get("shaft.torque"),
            m.get("power.loss"),
            m.get("power.electric"),
            m.get("power.eddy"),
            m.get("power.hysteresis"),
        )
    }

    #[test]
    fn at_base_speed_the_losses_are_the_table_values() {
        // Between the 2 kN (262 W, 100 W) and 3 kN (402 W, 175 W) points.
        let (t, loss, el, eddy, hyst) = at(1000.0, 2500.0);
        assert_close(loss, 332.0, 1e-14);
        assert_close(el, 137.5, 1e-14);
        assert_close(eddy, 0.6 * 332.0, 1e-14);
        assert_close(hyst, 0.4 * 332.0, 1e-14);
        assert_close(-t * 1000.0, loss, 1e-14);
    }

    #[test]
    fn eddy_scales_with_speed_squared_hysteresis_with_speed() {
        let (_, _, el_a, eddy_a, hyst_a) = at(250.0, 4000.0);
        let (t_b, loss_b, el_b, eddy_b, hyst_b) = at(750.0, 4000.0);
        assert_close(eddy_b / eddy_a, 9.0, 1e-13);
        assert_close(hyst_b / hyst_a, 3.0, 1e-13);
        assert_eq!(el_a, el_b, "the electric loss does not depend on speed");
        assert_close(-t_b * 750.0, loss_b, 1e-13);
        // 598 W at base speed: 0.6 * 598 * 0.75^2 + 0.4 * 598 * 0.75.
        assert_close(loss_b, 0.6 * 598.0 * 0.5625 + 0.4 * 598.0 * 0.75, 1e-13);
        // Reverse rotation: the torque changes sign, the losses do not.
        let (t_r, loss_r, ..) = at(-750.0, 4000.0);
        assert_eq!((t_r, loss_r), (-t_b, loss_b));
    }

    #[test]
    fn a_zero_base_speed_is_refused() {
        assert!(M::init_err(&[("baseSpeed", 0.0)]).contains("\"baseSpeed\" = 0 is invalid"));
    }
}
