//! A rigid gear pair with a constant efficiency, shared by the speed
//! reducer and the automatic transmission (one gear pair per gear), with
//! the shaft variables both declare (`shafts_in`, `shafts_out`) and the
//! equation that joins them ([`gear_pair`] at the block's ratio).
//!
//! Sources: IMPACT summary section 7 ("Speed Reducer": no compliance, normal
//! causality, a constant efficiency that reduces the power flow in the
//! direction of positive power flow); T. D. Gillespie, "Fundamentals of
//! Vehicle Dynamics", SAE 1992, chapter 2 ("Power-Limited Acceleration",
//! the drivetrain relations T_out = T_in * N * eta and w_in = N * w_out for a
//! gear ratio N and a mechanical efficiency eta).

use fmu_runtime::{Equation, variable_group};

/// What the gear pair sends back: the speed to the drive side, the torque
/// to the load side, and the power lost in the mesh.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Transfer {
    pub drive_speed_rad_s: f64,
    pub load_torque_n_m: f64,
    /// Drive power minus load power, >= 0 in both directions of power flow.
    pub power_loss_w: f64,
}

/// Normal causality: the drive side sends torque, the load side speed.
/// `ratio` = drive speed / load speed (> 0), `efficiency` in (0, 1].
#[inline]
pub fn gear_pair(ratio: f64, efficiency: f64, drive_torque_n_m: f64, load_speed_rad_s: f64) -> Transfer {
    // Kinematics of a rigid pair: w_drive = N w_load (definition of the ratio).
    let drive_speed_rad_s = ratio * load_speed_rad_s;
    // Power in at the drive side, P = T w (definition).
    let drive_power_w = drive_torque_n_m * drive_speed_rad_s;
    // Gillespie 1992, ch. 2: T_load = N eta T_drive while power flows from
    // drive to load (P_load = eta P_drive). IMPACT summary section 7: the efficiency
    // reduces the power flow in the direction of positive power flow, so
    // when power comes back from the load, P_drive = eta P_load, i.e.
    // T_load = N T_drive / eta. At standstill (P = 0) the forward branch holds.
    let load_torque_n_m = if drive_power_w >= 0.0 {
        efficiency * ratio * drive_torque_n_m
    } else {
        ratio * drive_torque_n_m / efficiency
    };
    let load_power_w = load_torque_n_m * load_speed_rad_s;
    Transfer { drive_speed_rad_s, load_torque_n_m, power_loss_w: drive_power_w - load_power_w }
}

pub use crate::efficiency::check_efficiency;

variable_group! {
    /// The gear pair's inputs in normal causality: the drive side sends its
    /// torque, the load side its speed (what each side is, the block says).
    pub(crate) group shafts_in(drive_torque_doc, load_speed_doc) {
        #[doc = $drive_torque_doc]
        #[input(name = "drive.torque", unit = "N.m")]
        drive_torque_n_m: f64 = 0.0,
        #[doc = $load_speed_doc]
        #[input(name = "load.speed", unit = "rad/s", display_unit = "rpm")]
        load_speed_rad_s: f64 = 0.0,
    }
}

variable_group! {
    /// What the gear pair answers each side with; with the gear pair's
    /// equations, given the block's ratio, efficiency and the two inputs
    /// of [`shafts_in`].
    pub(crate) group shafts_out {
        /// Speed sent back to the drive side, ratio * load.speed
        #[output(name = "drive.speed", unit = "rad/s", display_unit = "rpm")]
        #[depends(load_speed_rad_s)]
        drive_speed_rad_s: f64 = 0.0,
        /// Torque sent to the load side
        #[output(name = "load.torque", unit = "N.m")]
        #[depends(drive_torque_n_m, load_speed_rad_s)]
        load_torque_n_m: f64 = 0.0,
    }
    impl {
        /// drive.speed and load.torque through a gear pair of `ratio` and
        /// `efficiency` ([`crate::mechanical::coupling::gear_pair`]); returns
        /// the power lost in the mesh, the block's power.loss.
        #[inline]
        fn transmit(&mut self, ratio: f64, efficiency: f64, drive_torque_n_m: f64, load_speed_rad_s: f64) -> f64 {
            let t = crate::mechanical::coupling::gear_pair(ratio, efficiency, drive_torque_n_m, load_speed_rad_s);
            self.drive_speed_rad_s = t.drive_speed_rad_s;
            self.load_torque_n_m = t.load_torque_n_m;
            t.power_loss_w
        }
    }
}

pub const EQ_KINEMATICS: Equation = Equation {
    text: "drive.speed = ratio * load.speed",
    source: "definition of the gear ratio (rigid coupling, no compliance: IMPACT summary section 7)",
};

pub const EQ_POWER_FLOW: Equation = Equation {
    text: "P_drive = drive.torque * drive.speed; if P_drive >= 0: load.torque = efficiency * ratio * drive.torque \
           (P_load = efficiency * P_drive); else: load.torque = ratio * drive.torque / efficiency \
           (P_drive = efficiency * P_load)",
    source: "Gillespie, Fundamentals of Vehicle Dynamics (1992), ch. 2 (T_out = N eta T_in); IMPACT summary section 7 \
             (efficiency applied in the direction of positive power flow)",
};

pub const EQ_LOSS: Equation = Equation {
    text: "power.loss = drive.torque * drive.speed - load.torque * load.speed (>= 0)",
    source: "conservation of energy (P = T w)",
};

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn forward_power_flow_loses_one_minus_efficiency_of_the_drive_power() {
        let t = gear_pair(3.0, 0.9, 100.0, 50.0);
        assert_eq!(t.drive_speed_rad_s, 150.0);
        assert!((t.load_torque_n_m - 270.0).abs() < 1e-12);
        // 15 kW in, 13.5 kW out.
        assert!((t.power_loss_w - 1500.0).abs() < 1e-9);
    }

    #[test]
    fn backward_power_flow_delivers_efficiency_times_the_load_power() {
        // Load driving the drive side: drive torque opposes the drive speed.
        let t = gear_pair(3.0, 0.9, -100.0, 50.0);
        let p_drive = -100.0 * t.drive_speed_rad_s;
        let p_load = t.load_torque_n_m * 50.0;
        assert!((p_drive - 0.9 * p_load).abs() < 1e-9, "{p_drive} {p_load}");
        assert!(t.power_loss_w > 0.0);
        // And with both signs flipped (reverse rotation) the same holds.
        let r = gear_pair(3.0, 0.9, 100.0, -50.0);
        assert!((100.0 * r.drive_speed_rad_s - 0.9 * r.load_torque_n_m * -50.0).abs() < 1e-9);
    }

    #[test]
    fn ratio_one_and_efficiency_one_is_a_rigid_shaft() {
        let t = gear_pair(1.0, 1.0, -42.0, 7.0);
        assert_eq!((t.drive_speed_rad_s, t.load_torque_n_m, t.power_loss_w), (7.0, -42.0, 0.0));
    }

    #[test]
    fn zero_efficiency_is_refused() {
        assert!(check_efficiency("efficiency", 0.0).unwrap_err().to_string().contains("\"efficiency\" = 0"));
        check_efficiency("efficiency", 1.0).unwrap();
    }
}
