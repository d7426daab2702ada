//! The flywheel physics the four flywheel blocks share: Newton's second law
//! for a rotor with drag, its kinetic energy, and the energy reset of the
//! pulsed-alternator variants; and the variables the four declare alike, as
//! groups each block splices into its declaration where they stand in its
//! port list, with the equations over them (a rotor with viscous drag, one
//! on magnetic bearings, the reset). Paths inside a group are resolved in
//! the block's file, so they are written from the crate root.
//!
//! Sources: Newton's second law for rotation (J dw/dt = sum of torques) and
//! the kinetic energy of a rotor E = J w^2 / 2 (any dynamics text, e.g.
//! Meriam & Kraige, "Engineering Mechanics: Dynamics", chapter 6, rotation
//! of a rigid body about a fixed axis); IMPACT summary section 7 ("Flywheel with Reset
//! Speed": the energy extraction of a pulse happens within one time step,
//! a trigger and an energy magnitude give the change in speed, and the
//! speed integration restarts from there).

use fmu_runtime::{BlockError, Equation, variable_group};

/// Default rotor inertia: a notional 10 kg.m2 steel rotor (about 0.9 m
/// diameter, 200 kg), the flywheel of a pulsed alternator.
pub const INERTIA_KG_M2: f64 = 10.0;
/// Default initial speed 1000 rad/s (9549 rpm): 5 MJ stored.
pub const SPEED_INITIAL_RAD_S: f64 = 1000.0;
/// Default viscous drag: 10 kW at 1000 rad/s, spin-down time constant J / b = 1000 s.
pub const VISCOUS_DRAG_N_M_S_RAD: f64 = 0.01;
/// Default bearing force: the weight of the notional 200 kg rotor, 200 kg * 9.81 m/s2.
pub const BEARING_FORCE_N: f64 = 1962.0;
/// Default energy of one reset: a notional 1 MJ shot (a fifth of the 5 MJ stored at the start).
pub const RESET_ENERGY_J: f64 = 1.0e6;

/// Relative tolerance under which an energy left after a reset counts as
/// zero rather than as a request for more than is stored (rounding of
/// J w^2 / 2 when the whole energy is taken out).
pub const ENERGY_TOLERANCE: f64 = 1e-12;

/// E = J w^2 / 2.
#[inline]
pub fn kinetic_energy(inertia_kg_m2: f64, speed_rad_s: f64) -> f64 {
    0.5 * inertia_kg_m2 * speed_rad_s * speed_rad_s
}

/// The speed the integration works with: the flywheel turns one way, so a
/// stage of the integrator that overshoots below zero is at rest.
#[inline]
pub fn effective_speed(speed_rad_s: f64) -> f64 {
    speed_rad_s.max(0.0)
}

/// dw/dt = (T_applied - T_drag) / J, with `drag_n_m` the total drag torque
/// at the effective speed (zero at rest). At rest a net torque that would
/// turn the flywheel backwards holds it at rest (the derivative is 0 there,
/// as in Simulink's limited integrator; the runtime clamps the state to >= 0).
#[inline]
pub fn acceleration(inertia_kg_m2: f64, speed_rad_s: f64, applied_n_m: f64, drag_n_m: f64) -> f64 {
    let net_n_m = applied_n_m - drag_n_m;
    if speed_rad_s <= 0.0 && net_n_m < 0.0 { 0.0 } else { net_n_m / inertia_kg_m2 }
}

/// The speed after taking `reset_energy_j` out of the stored energy
/// (negative puts energy in): E' = J w^2 / 2 - dE, w' = sqrt(2 E' / J).
/// More out than is stored is an error naming `variable`, never a
/// negative energy or an imaginary speed.
pub fn reset_speed(
    variable: &'static str,
    inertia_kg_m2: f64,
    speed_rad_s: f64,
    reset_energy_j: f64,
) -> Result<f64, BlockError> {
    let stored_j = kinetic_energy(inertia_kg_m2, speed_rad_s);
    let left_j = stored_j - reset_energy_j;
    if left_j < 0.0 {
        if left_j >= -ENERGY_TOLERANCE * stored_j.max(reset_energy_j) {
            return Ok(0.0);
        }
        return Err(BlockError::Physics {
            variable,
            value: reset_energy_j,
            reason: "asks for more energy than the flywheel stores (the \"energy\" output); \
                     the stored energy cannot become negative",
        });
    }
    Ok((2.0 * left_j / inertia_kg_m2).sqrt())
}

/// A rotor's constants, the values of the `rotor_parameters` group, for
/// the equations of the groups that do not declare them.
#[derive(Clone, Copy, Debug)]
pub struct Rotor {
    pub inertia_kg_m2: f64,
    pub viscous_drag_n_m_s_rad: f64,
}

/// What a flywheel's equations give the groups that hold the results:
/// `acceleration_and_drag` and the energy of `speed_and_energy`.
#[derive(Clone, Copy, Debug)]
pub struct RotorPoint {
    /// d(shaft.speed)/dt.
    pub acceleration_rad_s2: f64,
    /// The viscous drag torque (drag.torque).
    pub drag_torque_n_m: f64,
    /// The stored kinetic energy.
    pub energy_j: f64,
}

/// What a reset did: the speed it left and the energy it took out.
#[derive(Clone, Copy, Debug)]
pub struct Reset {
    pub speed_rad_s: f64,
    pub energy_j: f64,
}

/// Every flywheel suggests 10 s (a hundredth of the default spin-down time constant).
pub const DEFAULT_EXPERIMENT: fmu_runtime::DefaultExperiment =
    fmu_runtime::DefaultExperiment { start_time: 0.0, stop_time: 10.0, step_size: 0.01 };

/// Inertia > 0 and the RK4 sub-step within its stability limit for the
/// linear drag `stiffness_n_m_s_rad` (dT_drag/dw).
pub fn check_rotor(inertia_kg_m2: f64, stiffness_n_m_s_rad: f64, max_step_s: f64) -> Result<(), BlockError> {
    if inertia_kg_m2 <= 0.0 {
        return Err(BlockError::InvalidParameter {
            name: "inertia",
            value: inertia_kg_m2,
            reason: "must be > 0 (the shaft speed is integrated over it)",
        });
    }
    if max_step_s * stiffness_n_m_s_rad / inertia_kg_m2 > super::RK4_STABILITY_LIMIT {
        return Err(BlockError::InvalidParameter {
            name: "integrator.maxStep",
            value: max_step_s,
            reason: "too large for the drag of this inertia (RK4 needs maxStep * (dT_drag/dw) / inertia <= 2); \
                     lower it or raise the inertia",
        });
    }
    Ok(())
}

pub const EQ_NEWTON: Equation = Equation {
    text: "inertia * d(shaft.speed)/dt = shaft.torque - T_drag; shaft.speed >= 0, held at 0 while the net \
           torque at rest is negative",
    source: "Newton's second law for rotation (J dw/dt = sum of torques)",
};

pub const EQ_VISCOUS: Equation = Equation {
    text: "T_viscous = viscousDrag * shaft.speed",
    source: "IMPACT summary section 7 (flywheel with internal viscous drag torque); linear viscous friction (definition)",
};

pub const EQ_ENERGY: Equation = Equation {
    text: "energy = inertia * shaft.speed^2 / 2",
    source: "kinetic energy of a rigid rotor (Meriam & Kraige, Engineering Mechanics: Dynamics, ch. 6)",
};

pub const EQ_RESET: Equation = Equation {
    text: "at a communication point with reset = true: E' = energy - resetEnergy; E' < 0 is an error; \
           shaft.speed = sqrt(2 E' / inertia), and the integration continues from there",
    source: "IMPACT summary section 7 (flywheel with reset speed: the energy of a pulse is taken out within one time step \
             and the speed integration is restarted); E = J w^2 / 2",
};

pub const EQ_BEARING_DRAG: Equation = Equation {
    text: "T_drag = viscousDrag * w + T_bearing(bearing.force, w); power.loss = viscousDrag * w^2 + P_rot",
    source: "IMPACT summary section 7 (flywheel plus the magnetic bearing model); P = T w (definition)",
};

/// The limitations of the reset, in both flywheels that have one.
pub const RESET_LIMITATIONS: &str = "The energy change of a reset is instantaneous: it is applied at the \
    communication point where `reset` is true, before the step is integrated, and the speed output shows it \
    at the end of that step. A trigger held true for several steps resets once per step. A reset that asks \
    for more energy than is stored is an error (fmi2Error, with the variable and value in the log), never a \
    negative energy.";

variable_group! {
    /// The torque the connected machines apply to the flywheel's shaft.
    pub(crate) group torque_input {
        /// Net torque applied to the shaft by the connected machines (positive accelerates)
        #[input(name = "shaft.torque", unit = "N.m")]
        shaft_torque_n_m: f64 = 0.0,
    }
}

variable_group! {
    /// The force the magnetic bearings carry.
    pub(crate) group bearing_force_input {
        /// Force the magnetic bearings carry (its magnitude is used)
        #[input(name = "bearing.force", unit = "N", display_unit = "kN", min = 0.0, max = 5000.0)]
        bearing_force_n: f64 = crate::mechanical::rotor::BEARING_FORCE_N,
    }
}

variable_group! {
    /// The reset trigger and the energy a reset takes out.
    pub(crate) group reset_inputs {
        /// Trigger: at a communication point where it is true, resetEnergy is taken out within that step
        #[input(name = "reset")]
        reset: bool = false,
        /// Energy taken out of the flywheel by one reset (positive takes out, negative puts in)
        #[input(name = "resetEnergy", unit = "J", display_unit = "MJ")]
        reset_energy_j: f64 = crate::mechanical::rotor::RESET_ENERGY_J,
    }
    impl {
        /// At a communication point where `reset` is true, IMPACT summary section 7:
        /// the energy of the pulse leaves within this step,
        /// w = sqrt(2 (E - dE) / J), and the integration restarts from it
        /// (the block's `shaft_speed_rad_s`, of a rotor of `inertia_kg_m2`).
        /// `None` without a reset.
        #[inline]
        fn reset_when_triggered(
            &self,
            inertia_kg_m2: f64,
            shaft_speed_rad_s: f64,
            time: f64,
            log: &mut dyn fmu_runtime::Log,
        ) -> Result<Option<crate::mechanical::rotor::Reset>, fmu_runtime::BlockError> {
            if !self.reset {
                return Ok(None);
            }
            let speed_rad_s = crate::mechanical::rotor::reset_speed(
                "resetEnergy",
                inertia_kg_m2,
                shaft_speed_rad_s,
                self.reset_energy_j,
            )?;
            log.event(format_args!(
                "{}: reset at t = {time} s, {} J taken out",
                <Self as fmu_runtime::Block>::IDENTIFIER,
                self.reset_energy_j
            ));
            Ok(Some(crate::mechanical::rotor::Reset { speed_rad_s, energy_j: self.reset_energy_j }))
        }
    }
}

variable_group! {
    /// The rotor: its inertia, its internal viscous drag (the description
    /// says whether bearings drag besides) and its speed at the start.
    pub(crate) group rotor_parameters(viscous_drag_doc) {
        /// Rotating inertia of the flywheel
        #[parameter(name = "inertia", unit = "kg.m2", min = 0.0)]
        inertia_kg_m2: f64 = crate::mechanical::rotor::INERTIA_KG_M2,
        #[doc = $viscous_drag_doc]
        #[parameter(name = "viscousDrag", unit = "N.m.s/rad", min = 0.0)]
        viscous_drag_n_m_s_rad: f64 = crate::mechanical::rotor::VISCOUS_DRAG_N_M_S_RAD,
        /// Shaft speed at the start
        #[parameter(name = "speedInitial", unit = "rad/s", display_unit = "rpm", min = 0.0)]
        speed_initial_rad_s: f64 = crate::mechanical::rotor::SPEED_INITIAL_RAD_S,
    }
    impl {
        #[inline]
        fn rotor(&self) -> crate::mechanical::rotor::Rotor {
            crate::mechanical::rotor::Rotor {
                inertia_kg_m2: self.inertia_kg_m2,
                viscous_drag_n_m_s_rad: self.viscous_drag_n_m_s_rad,
            }
        }
    }
}

variable_group! {
    /// The largest internal step of the speed integration.
    pub(crate) group max_step {
        /// Largest internal RK4 step
        #[parameter(name = "integrator.maxStep", unit = "s", min = 1e-9)]
        max_step_s: f64 = 0.01,
    }
}

variable_group! {
    /// The parameters of a flywheel with viscous drag alone: the rotor's and
    /// the integrator's.
    pub(crate) group viscous_flywheel_parameters {
        use crate::mechanical::rotor::rotor_parameters {
            viscous_drag_doc: "Internal viscous drag coefficient (drag torque per unit speed)",
        };
        use crate::mechanical::rotor::max_step;
    }
    impl {
        /// Inertia > 0, and the RK4 step stable for the viscous drag.
        fn check_rotor(&self) -> Result<(), fmu_runtime::BlockError> {
            crate::mechanical::rotor::check_rotor(self.inertia_kg_m2, self.viscous_drag_n_m_s_rad, self.max_step_s)
        }
    }
}

variable_group! {
    /// The parameters of a flywheel on magnetic bearings: the rotor's, the
    /// bearings' (named "bearing.") and the integrator's.
    pub(crate) group bearing_flywheel_parameters {
        use crate::mechanical::rotor::rotor_parameters {
            viscous_drag_doc: "Internal viscous drag coefficient (drag torque per unit speed), besides the bearings",
        };
        use crate::mechanical::magnetic_losses::bearing_parameters {
            prefix: "bearing.",
            loss_file_doc: "Bearing electric and rotating losses over force (JSON; relative names are in the FMU's resources/)",
        };
        use crate::mechanical::rotor::max_step;
    }
    impl {
        /// bearing.baseSpeed > 0; inertia > 0, and the RK4 step stable for
        /// the viscous drag plus the steepest bearing drag.
        fn check_rotor(
            &self,
            losses: &crate::mechanical::magnetic_losses::BearingLosses,
        ) -> Result<(), fmu_runtime::BlockError> {
            self.check_base_speed()?;
            let stiffness = self.viscous_drag_n_m_s_rad
                + crate::mechanical::magnetic_losses::max_torque_slope(losses, self.bearing());
            crate::mechanical::rotor::check_rotor(self.inertia_kg_m2, stiffness, self.max_step_s)
        }
    }
}

variable_group! {
    /// The speed state (its description says whether a reset steps it) and
    /// the energy it stores.
    pub(crate) group speed_and_energy(speed_doc) {
        #[doc = $speed_doc]
        #[output(name = "shaft.speed", unit = "rad/s", display_unit = "rpm", min = 0.0)]
        #[depends(shaft_speed_rad_s)]
        shaft_speed_rad_s: f64 = crate::mechanical::rotor::SPEED_INITIAL_RAD_S,
        /// Stored kinetic energy, inertia * speed^2 / 2
        #[output(name = "energy", unit = "J", display_unit = "MJ")]
        #[depends(shaft_speed_rad_s)]
        energy_j: f64 = 0.0,
    }
}

variable_group! {
    /// The power a flywheel with viscous drag alone loses; with the
    /// equations of that flywheel.
    pub(crate) group viscous_power_loss {
        /// Power lost to the viscous drag, viscousDrag * speed^2
        #[output(name = "power.loss", unit = "W", display_unit = "kW")]
        #[depends(shaft_speed_rad_s)]
        power_loss_w: f64 = 0.0,
    }
    impl {
        /// The equations of a flywheel with viscous drag alone, at the
        /// block's speed state and applied torque: power.loss here, the
        /// rest for the groups that hold it.
        #[inline]
        fn evaluate_viscous(
            &mut self,
            rotor: crate::mechanical::rotor::Rotor,
            shaft_speed_rad_s: f64,
            shaft_torque_n_m: f64,
        ) -> crate::mechanical::rotor::RotorPoint {
            let w = crate::mechanical::rotor::effective_speed(shaft_speed_rad_s);
            // Viscous drag T = b w (IMPACT summary section 7, definition).
            let drag_torque_n_m = rotor.viscous_drag_n_m_s_rad * w;
            // Newton's second law for rotation, held at rest against a backward torque.
            let acceleration_rad_s2 =
                crate::mechanical::rotor::acceleration(rotor.inertia_kg_m2, w, shaft_torque_n_m, drag_torque_n_m);
            // E = J w^2 / 2; P_loss = T_drag w.
            let energy_j = crate::mechanical::rotor::kinetic_energy(rotor.inertia_kg_m2, w);
            self.power_loss_w = drag_torque_n_m * w;
            crate::mechanical::rotor::RotorPoint { acceleration_rad_s2, drag_torque_n_m, energy_j }
        }
    }
}

variable_group! {
    /// What the magnetic bearings take from a flywheel they carry: the
    /// power lost, and the bearings' own torque and losses; with the
    /// equations of a flywheel on magnetic bearings (the bearing equations
    /// are those of the MagneticBearing block, [`crate::mechanical::magnetic_losses`]).
    pub(crate) group bearing_drag {
        /// Power taken from the stored energy by drag: viscous plus bearing rotating losses
        #[output(name = "power.loss", unit = "W", display_unit = "kW")]
        #[depends(shaft_speed_rad_s, bearing_force_n)]
        power_loss_w: f64 = 0.0,
        /// Drag torque of the magnetic bearings (eddy plus hysteresis), opposing the rotation
        #[output(name = "bearing.torque", unit = "N.m")]
        #[depends(shaft_speed_rad_s, bearing_force_n)]
        bearing_torque_n_m: f64 = 0.0,
        /// Rotating loss of the magnetic bearings, bearing.torque * shaft.speed
        #[output(name = "bearing.powerLoss", unit = "W", display_unit = "kW")]
        #[depends(shaft_speed_rad_s, bearing_force_n)]
        bearing_power_loss_w: f64 = 0.0,
        /// Electric loss of the bearings' coils and amplifiers, drawn from their electric supply
        #[output(name = "bearing.powerElectric", unit = "W", display_unit = "kW")]
        #[depends(bearing_force_n)]
        bearing_power_electric_w: f64 = 0.0,
    }
    impl {
        /// The equations of a flywheel on magnetic bearings, at the block's
        /// speed state, applied torque and bearing force: power.loss and
        /// the bearing outputs here, the rest for the groups that hold it.
        #[inline]
        fn evaluate_on_bearings(
            &mut self,
            losses: &crate::mechanical::magnetic_losses::BearingLosses,
            bearing: crate::mechanical::magnetic_losses::BearingParameters,
            rotor: crate::mechanical::rotor::Rotor,
            shaft_speed_rad_s: f64,
            shaft_torque_n_m: f64,
            bearing_force_n: f64,
        ) -> crate::mechanical::rotor::RotorPoint {
            let w = crate::mechanical::rotor::effective_speed(shaft_speed_rad_s);
            // Viscous drag T = b w (IMPACT summary section 7, definition).
            let drag_torque_n_m = rotor.viscous_drag_n_m_s_rad * w;
            // The magnetic bearing's rotating losses, as in the MagneticBearing block.
            let losses_here = losses.at(bearing, bearing_force_n, w);
            // Newton's second law for rotation: J dw/dt = T - b w - T_bearing.
            let acceleration_rad_s2 = crate::mechanical::rotor::acceleration(
                rotor.inertia_kg_m2,
                w,
                shaft_torque_n_m,
                drag_torque_n_m + losses_here.torque_n_m,
            );
            let energy_j = crate::mechanical::rotor::kinetic_energy(rotor.inertia_kg_m2, w);
            // Viscous plus bearing rotating loss, taken from the stored energy.
            self.power_loss_w = drag_torque_n_m * w + losses_here.rotating_w;
            self.bearing_torque_n_m = losses_here.torque_n_m;
            self.bearing_power_loss_w = losses_here.rotating_w;
            self.bearing_power_electric_w = losses_here.electric_w;
            crate::mechanical::rotor::RotorPoint { acceleration_rad_s2, drag_torque_n_m, energy_j }
        }
    }
}

variable_group! {
    /// The acceleration of the rotor and its viscous drag torque.
    pub(crate) group acceleration_and_drag {
        /// Shaft angular acceleration
        #[local(name = "der(shaft.speed)", unit = "rad/s2", derivative_of = "shaft.speed")]
        der_shaft_speed_rad_s2: f64 = 0.0,
        /// Viscous drag torque, opposing the rotation
        #[local(name = "drag.torque", unit = "N.m")]
        drag_torque_n_m: f64 = 0.0,
    }
    impl {
        #[inline]
        fn store_acceleration_and_drag(&mut self, point: crate::mechanical::rotor::RotorPoint) {
            self.der_shaft_speed_rad_s2 = point.acceleration_rad_s2;
            self.drag_torque_n_m = point.drag_torque_n_m;
        }
    }
}

variable_group! {
    /// The energy every reset so far took out.
    pub(crate) group reset_energy_total {
        /// Sum of the energy taken out by every reset so far
        #[local(name = "resetEnergyTotal", unit = "J", display_unit = "MJ",
                variability = Some(fmu_runtime::variables::Variability::Discrete))]
        reset_energy_total_j: f64 = 0.0,
    }
}

/// A flywheel test's check that the rotor stands and is held there:
/// shaft.speed and its derivative are 0.
#[cfg(test)]
pub(crate) fn assert_held_at_rest<B: fmu_runtime::Block>(f: &mut crate::testing::Harness<B>) {
    assert_eq!(f.get("shaft.speed"), 0.0);
    assert_eq!(f.get("der(shaft.speed)"), 0.0);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_reset_takes_exactly_the_energy_out() {
        let (j, w) = (10.0, 1000.0);
        let w1 = reset_speed("resetEnergy", j, w, 1.0e6).unwrap();
        assert!((kinetic_energy(j, w1) - (5.0e6 - 1.0e6)).abs() < 1e-6);
        // Negative puts energy in.
        let w2 = reset_speed("resetEnergy", j, w, -1.0e6).unwrap();
        assert!((kinetic_energy(j, w2) - 6.0e6).abs() < 1e-6);
        // Exactly everything: at rest.
        assert_eq!(reset_speed("resetEnergy", j, w, 5.0e6).unwrap(), 0.0);
    }

    #[test]
    fn taking_out_more_than_is_stored_is_an_error_naming_the_variable() {
        let e = reset_speed("resetEnergy", 10.0, 1000.0, 5.0e6 * (1.0 + 1e-9)).unwrap_err();
        let text = e.to_string();
        assert!(text.contains("\"resetEnergy\" = 5000000.005") && text.contains("more energy"), "{text}");
    }

    #[test]
    fn at_rest_a_backward_torque_holds_and_a_forward_one_accelerates() {
        assert_eq!(acceleration(2.0, 0.0, -5.0, 0.0), 0.0);
        assert_eq!(acceleration(2.0, 0.0, 5.0, 0.0), 2.5);
        assert_eq!(acceleration(2.0, 10.0, 0.0, 4.0), -2.0);
    }

    #[test]
    fn rotor_checks_name_the_parameter() {
        assert!(check_rotor(0.0, 0.0, 0.01).unwrap_err().to_string().contains("\"inertia\" = 0"));
        assert!(check_rotor(1.0, 300.0, 0.01).unwrap_err().to_string().contains("integrator.maxStep"));
        check_rotor(1.0, 200.0, 0.01).unwrap();
    }
}
