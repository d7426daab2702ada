//! Speed Reducer (IMPACT Toolbox v3.00 summary, section 7): two shafts
//! connected through a gear ratio with a constant efficiency, no
//! compliance, normal causality. The gear-pair relations and the shaft
//! variables are in [`super::coupling`], shared with the automatic
//! transmission.

use fmu_runtime::block_variables;
use fmu_runtime::{Block, BlockError, DefaultExperiment, Documentation};

use super::coupling;

block_variables! {
    /// A rigid gear reduction between a torque-sending and a speed-sending shaft.
    pub struct SpeedReducer {
        // drive.torque, load.speed
        use super::coupling::shafts_in {
            drive_torque_doc: "Torque sent by the drive side (e.g. a motor), positive driving positive speed",
            load_speed_doc: "Speed sent by the load side (e.g. a sprocket)",
        };

        /// Gear ratio, drive speed / load speed (1 is a rigid connection)
        #[parameter(name = "ratio", unit = "1", min = 0.0)]
        ratio: f64 = 10.0,
        /// Mechanical efficiency, applied in the direction of positive power flow
        #[parameter(name = "efficiency", unit = "1", min = 0.0, max = 1.0)]
        efficiency: f64 = 0.97,

        // drive.speed, load.torque, and the gear pair's equations
        use super::coupling::shafts_out;
        /// Power lost in the reducer (>= 0 in both directions of power flow)
        #[output(name = "power.loss", unit = "W", display_unit = "kW")]
        #[depends(drive_torque_n_m, load_speed_rad_s)]
        power_loss_w: f64 = 0.0,
    }
}

impl Block for SpeedReducer {
    const IDENTIFIER: &'static str = "SpeedReducer";
    const DESCRIPTION: &'static str =
        "Speed reducer: gear ratio between two shafts, constant efficiency in the direction of power flow";
    const DOCUMENTATION: Documentation = Documentation {
        impact_name: "Speed Reducer",
        purpose: "Connects two shafts through a gear ratio (1 models a rigid connection) without compliance: the \
            natural frequencies of the coupling are taken as high compared with the inverse of the time step. \
            Normal causality: the drive side sends its torque, the load side its speed; the reducer answers each \
            with the other. Bearing and mesh losses are lumped into a constant efficiency that reduces the power \
            in the direction it flows: from drive to load, and from load back to drive when the load drives \
            (braking, regeneration).",
        equations: &[coupling::EQ_KINEMATICS, coupling::EQ_POWER_FLOW, coupling::EQ_LOSS],
        default_data: "Notional motor-to-sprocket reduction of a ~20 t hybrid-electric tracked vehicle: ratio 10 \
            (a traction motor at 6000 rpm turns the sprocket at 600 rpm), efficiency 0.97 (two spur-gear stages of \
            about 98.5 % each).",
        limitations: "Constant efficiency, independent of load, speed and temperature; no backlash, no compliance, \
            no inertia (add the inertias to the neighbouring blocks, reflected by ratio^2). At standstill (zero \
            power) the forward relation is used, so the load torque jumps between efficiency * ratio * torque and \
            ratio * torque / efficiency when the power flow reverses.",
    };
    const DEFAULT_EXPERIMENT: DefaultExperiment =
        DefaultExperiment { start_time: 0.0, stop_time: 1.0, step_size: 0.01 };

    fmu_runtime::no_tables!();

    fn validate(&self, _: &()) -> Result<(), BlockError> {
        if self.ratio <= 0.0 {
            return Err(BlockError::InvalidParameter {
                name: "ratio",
                value: self.ratio,
                reason: "must be > 0 (drive speed / load speed; 1 is a rigid connection)",
            });
        }
        coupling::check_efficiency("efficiency", self.efficiency)
    }

    fn outputs(&mut self, _time: f64, _: &()) {
        self.power_loss_w = self.transmit(self.ratio, self.efficiency, self.drive_torque_n_m, self.load_speed_rad_s);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{Harness, assert_close};
    use fmu_runtime::Model;

    type S = Harness<SpeedReducer>;

    #[test]
    fn the_speed_relation_is_exact_and_power_is_reduced_in_the_direction_it_flows() {
        let mut s = S::init(&[("drive.torque", 200.0), ("load.speed", 62.8)]);
        assert_eq!(s.get("drive.speed"), 10.0 * 62.8);
        let (p_drive, p_load) = (200.0 * s.get("drive.speed"), s.get("load.torque") * 62.8);
        assert_close(p_load, 0.97 * p_drive, 1e-14);
        assert_close(s.get("power.loss"), 0.03 * p_drive, 1e-12);
        // The load drives: power flows back, the drive side gets 0.97 of the load's power.
        s.set("drive.torque", -200.0);
        let (p_drive, p_load) = (-200.0 * s.get("drive.speed"), s.get("load.torque") * 62.8);
        assert!(p_drive < 0.0 && p_load < 0.0);
        assert_close(p_drive, 0.97 * p_load, 1e-14);
        assert!(s.get("power.loss") > 0.0);
    }

    #[test]
    fn ratio_one_and_efficiency_one_is_a_rigid_shaft() {
        let mut s = S::init(&[("ratio", 1.0), ("efficiency", 1.0), ("drive.torque", 7.0), ("load.speed", -3.0)]);
        assert_eq!((s.get("drive.speed"), s.get("load.torque"), s.get("power.loss")), (-3.0, 7.0, 0.0));
    }

    #[test]
    fn bad_parameters_are_refused_with_their_names() {
        let mut i = S::fresh();
        let e = i.set_real(&[S::vr("efficiency")], &[1.01]).unwrap_err().to_string();
        assert!(e.contains("\"efficiency\" set to 1.01") && e.contains("[0, 1]"), "{e}");
        assert!(S::init_err(&[("efficiency", 0.0)]).contains("\"efficiency\" = 0 is invalid"));
        assert!(S::init_err(&[("ratio", 0.0)]).contains("\"ratio\" = 0 is invalid"));
    }
}
