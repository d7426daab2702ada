//! Roller Bearing (IMPACT Toolbox v3.00 summary, section 7): drag torque from
//! the thrust load, the radial load and viscous drag.
//!
//! Sources: SKF General Catalogue, "Friction" (the simplified friction
//! moment M = 0.5 mu P d with a constant friction coefficient mu per
//! bearing type, valid for normal lubrication and moderate loads);
//! T. A. Harris, "Rolling Bearing Analysis", 4th ed., Wiley 2001, chapter 14
//! (friction in rolling bearings: a load-dependent moment plus a
//! speed-dependent viscous one).

use fmu_runtime::block_variables;
use fmu_runtime::{Block, DefaultExperiment, Documentation, Equation};

use super::sign;

const EQ_LOAD_MOMENT: Equation = Equation {
    text: "M_load = 0.5 * boreDiameter * (frictionRadial * |load.radial| + frictionThrust * |load.thrust|)",
    source: "SKF General Catalogue, Friction (M = 0.5 mu P d, constant mu per bearing type), applied to each load \
             direction with its own coefficient; Harris, Rolling Bearing Analysis (2001), ch. 14 (load-dependent \
             friction moment)",
};
const EQ_TORQUE: Equation = Equation {
    text: "shaft.torque = -(sign(shaft.speed) * M_load + viscousDrag * shaft.speed) (sign(0) = 0): the torque \
           applied to the shaft, opposing its rotation",
    source: "Harris, Rolling Bearing Analysis (2001), ch. 14 (load and viscous friction moments add); IMPACT summary \
             section 7 (thrust load, radial load and viscous drag)",
};
const EQ_LOSS: Equation = Equation {
    text: "power.loss = -shaft.torque * shaft.speed = M_load * |w| + viscousDrag * w^2 (>= 0)",
    source: "P = T w (definition; the bearing takes the power the torque it applies removes)",
};

block_variables! {
    /// The drag of a roller bearing under thrust and radial load.
    pub struct RollerBearing {
        /// Speed of the supported shaft
        #[input(name = "shaft.speed", unit = "rad/s", display_unit = "rpm")]
        shaft_speed_rad_s: f64 = 0.0,
        /// Axial (thrust) load on the bearing (its magnitude is used)
        #[input(name = "load.thrust", unit = "N", display_unit = "kN", min = 0.0, max = 40000.0)]
        thrust_n: f64 = 5000.0,
        /// Radial load on the bearing (its magnitude is used)
        #[input(name = "load.radial", unit = "N", display_unit = "kN", min = 0.0, max = 100000.0)]
        radial_n: f64 = 20000.0,

        /// Bearing bore diameter d
        #[parameter(name = "boreDiameter", unit = "m", min = 0.0)]
        bore_diameter_m: f64 = 0.1,
        /// Constant friction coefficient for the radial load
        #[parameter(name = "frictionRadial", unit = "1", min = 0.0)]
        friction_radial: f64 = 0.0011,
        /// Constant friction coefficient for the thrust load
        #[parameter(name = "frictionThrust", unit = "1", min = 0.0)]
        friction_thrust: f64 = 0.0018,
        /// Viscous (lubricant) drag coefficient
        #[parameter(name = "viscousDrag", unit = "N.m.s/rad", min = 0.0)]
        viscous_drag_n_m_s_rad: f64 = 0.002,

        /// Drag torque the bearing applies to the shaft, positive in the direction of positive speed (so negative while the shaft turns forward; 0 at rest)
        #[output(name = "shaft.torque", unit = "N.m")]
        #[depends(shaft_speed_rad_s, thrust_n, radial_n)]
        shaft_torque_n_m: f64 = 0.0,
        /// Power dissipated in the bearing
        #[output(name = "power.loss", unit = "W", display_unit = "kW")]
        #[depends(shaft_speed_rad_s, thrust_n, radial_n)]
        power_loss_w: f64 = 0.0,

        /// Magnitude of the load-dependent friction moment M_load
        #[local(name = "loadMoment", unit = "N.m")]
        load_moment_n_m: f64 = 0.0,
    }
}

impl Block for RollerBearing {
    const IDENTIFIER: &'static str = "RollerBearing";
    const DESCRIPTION: &'static str = "Roller bearing: drag torque from thrust load, radial load and viscous drag";
    const DOCUMENTATION: Documentation = Documentation {
        impact_name: "Roller Bearing",
        purpose: "The drag torque of a rolling bearing: a load-dependent friction moment from the radial and the \
            thrust load (the SKF simplified friction moment, 0.5 mu F d, with a coefficient for each load \
            direction) plus a viscous drag proportional to speed. The shaft's speed comes in, the drag torque \
            goes back (normal causality), with the power dissipated. Sign rule of every shaft port: \
            shaft.torque is the torque applied to the shaft, positive in the direction of positive speed, so \
            the drag of a forward-turning shaft is negative and connects to a flywheel's or an engine's \
            shaft.torque input without a sign change.",
        equations: &[EQ_LOAD_MOMENT, EQ_TORQUE, EQ_LOSS],
        default_data: "Notional bearing on a 100 mm shaft of a ~20 t tracked vehicle's driveline: 20 kN radial and \
            5 kN thrust load; friction coefficients of the order the SKF General Catalogue gives for the \
            simplified moment, 0.0011 for the radial load (cylindrical roller bearing) and 0.0018 for the thrust \
            load (spherical roller thrust bearing); viscous drag 0.002 N.m.s/rad (0.6 N.m at about 2900 rpm). \
            At 300 rad/s: M_load = 1.55 N.m, torque -2.15 N.m, 645 W.",
        limitations: "Constant friction coefficients: no dependence on lubricant temperature, viscosity, preload or \
            seals (the SKF simplified moment is meant for normal lubrication at moderate load, roughly \
            P = 0.1 C). No static friction: the torque is 0 at rest, so a stationary bearing holds no torque.",
    };
    const DEFAULT_EXPERIMENT: DefaultExperiment =
        DefaultExperiment { start_time: 0.0, stop_time: 1.0, step_size: 0.01 };

    fmu_runtime::no_tables!();

    fn outputs(&mut self, _time: f64, _: &()) {
        let w = self.shaft_speed_rad_s;
        // SKF: M = 0.5 mu F d for each load direction.
        self.load_moment_n_m = 0.5
            * self.bore_diameter_m
            * (self.friction_radial * self.radial_n.abs() + self.friction_thrust * self.thrust_n.abs());
        // Harris ch. 14: the load moment opposes the rotation, the viscous moment grows with speed;
        // applied to the shaft, the drag is negative for a forward-turning shaft (blocks.md sign rule).
        self.shaft_torque_n_m = -(sign(w) * self.load_moment_n_m + self.viscous_drag_n_m_s_rad * w);
        // P = T w: the power the drag takes from the shaft.
        self.power_loss_w = -self.shaft_torque_n_m * w;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{Harness, assert_close};

    type R = Harness<RollerBearing>;

    #[test]
    fn torque_is_half_mu_f_d_per_load_plus_viscous() {
        let mut r = R::init(&[("shaft.speed", 300.0)]);
        // 0.5 * 0.1 * (0.0011 * 20000 + 0.0018 * 5000) = 1.55 N.m; + 0.002 * 300 = 0.6 N.m.
        assert_close(r.get("shaft.torque"), -2.15, 1e-14);
        assert_close(r.get("power.loss"), 645.0, 1e-14);
        // Linear in each load: doubling the radial load adds its own moment once more.
        r.set("load.radial", 40000.0);
        assert_close(r.get("shaft.torque"), -(2.15 + 0.5 * 0.1 * 0.0011 * 20000.0), 1e-14);
    }

    #[test]
    fn the_torque_opposes_the_rotation_and_vanishes_at_rest() {
        let mut r = R::init(&[("shaft.speed", -300.0)]);
        assert_close(r.get("shaft.torque"), 2.15, 1e-14);
        assert_close(r.get("power.loss"), 645.0, 1e-14);
        r.set("shaft.speed", 0.0);
        assert_eq!((r.get("shaft.torque"), r.get("power.loss")), (0.0, 0.0));
    }

    #[test]
    fn negative_coefficients_are_refused_by_name() {
        use fmu_runtime::Model;
        let mut i = R::fresh();
        let e = i.set_real(&[R::vr("frictionThrust")], &[-0.001]).unwrap_err().to_string();
        assert!(e.contains("frictionThrust"), "{e}");
    }
}
