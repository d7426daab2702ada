//! Flywheel with Magnetic Bearings and Reset Speed (IMPACT Toolbox v3.00,
//! seed section 7): the magnetic-bearing flywheel of
//! [`super::flywheel_mag_bearing`] with the energy reset of
//! [`super::flywheel_reset`]. No equation is written here: the drag is
//! [`super::flywheel_mag_bearing::evaluate`], the reset
//! [`super::rotor::reset_speed`].

use fmu_runtime::block_variables;
use fmu_runtime::{Block, BlockError, DefaultExperiment, Documentation, Log, Resource, Resources};

use super::flywheel::{INERTIA_KG_M2, SPEED_INITIAL_RAD_S, VISCOUS_DRAG_N_M_S_RAD};
use super::flywheel_mag_bearing::{self as fmb, BEARING_FORCE_N};
use super::flywheel_reset::{RESET_ENERGY_J, RESET_LIMITATIONS};
use super::magnetic_losses::{self as mb, BearingLosses, BearingParameters};
use super::rotor;

pub const DEFAULT_DATA: &str = "Notional flywheel of a pulsed alternator on a ~20 t hybrid-electric tracked \
    vehicle: inertia 10 kg.m2 (a steel rotor of about 200 kg and 0.9 m diameter), starting at 1000 rad/s \
    (9549 rpm) with 5 MJ stored; viscous drag 0.01 N.m.s/rad (10 kW at 1000 rad/s). resetEnergy 1 MJ, a \
    notional shot (1000 rad/s to 894.4 rad/s on one reset). Bearing force 1962 N, the weight of the rotor. \
    Bearings: notional active magnetic bearing set (magnetic_bearing_5kN.json, made up for this project, not \
    measured data): electric loss 40 W at no load rising quadratically to 415 W at 5 kN, rotating core loss at \
    the base speed of 1000 rad/s 150 W at no load rising to 850 W at 5 kN; eddyFraction 0.6.";

block_variables! {
    /// A flywheel on active magnetic bearings whose stored energy can be stepped by a trigger.
    pub struct FlywheelMagBearingReset {
        #[input(name = "shaft.torque", unit = "N.m")]
        /// Net torque applied to the shaft by the connected machines (positive accelerates)
        shaft_torque_n_m: f64 = 0.0,
        #[input(name = "bearing.force", unit = "N", display_unit = "kN", min = 0.0, max = 5000.0)]
        /// Force the magnetic bearings carry (its magnitude is used)
        bearing_force_n: f64 = BEARING_FORCE_N,
        #[input(name = "reset")]
        /// Trigger: at a communication point where it is true, resetEnergy is taken out within that step
        reset: bool = false,
        #[input(name = "resetEnergy", unit = "J", display_unit = "MJ")]
        /// Energy taken out of the flywheel by one reset (positive takes out, negative puts in)
        reset_energy_j: f64 = RESET_ENERGY_J,

        #[parameter(name = "inertia", unit = "kg.m2", min = 0.0)]
        /// Rotating inertia of the flywheel
        inertia_kg_m2: f64 = INERTIA_KG_M2,
        #[parameter(name = "viscousDrag", unit = "N.m.s/rad", min = 0.0)]
        /// Internal viscous drag coefficient (drag torque per unit speed), besides the bearings
        viscous_drag_n_m_s_rad: f64 = VISCOUS_DRAG_N_M_S_RAD,
        #[parameter(name = "speedInitial", unit = "rad/s", display_unit = "rpm", min = 0.0)]
        /// Shaft speed at the start
        speed_initial_rad_s: f64 = SPEED_INITIAL_RAD_S,
        #[parameter(name = "bearing.lossFile")]
        /// Bearing electric and rotating losses over force (JSON; relative names are in the FMU's resources/)
        loss_file: String = mb::DEFAULT_LOSS_FILE,
        #[parameter(name = "bearing.baseSpeed", unit = "rad/s", display_unit = "rpm", min = 0.0)]
        /// Speed at which the rotating losses of the loss file were given
        base_speed_rad_s: f64 = mb::BASE_SPEED_RAD_S,
        #[parameter(name = "bearing.eddyFraction", unit = "1", min = 0.0, max = 1.0)]
        /// Share of the rotating loss at base speed that is eddy-current loss (the rest is hysteresis)
        eddy_fraction: f64 = mb::EDDY_FRACTION,
        #[parameter(name = "integrator.maxStep", unit = "s", min = 1e-9)]
        /// Largest internal RK4 step
        max_step_s: f64 = 0.01,

        #[output(name = "shaft.speed", unit = "rad/s", display_unit = "rpm", min = 0.0)]
        #[depends(shaft_speed_rad_s)]
        /// Shaft speed (a continuous state, never negative; stepped by a reset)
        shaft_speed_rad_s: f64 = SPEED_INITIAL_RAD_S,
        #[output(name = "energy", unit = "J", display_unit = "MJ")]
        #[depends(shaft_speed_rad_s)]
        /// Stored kinetic energy, inertia * speed^2 / 2
        energy_j: f64 = 0.0,
        #[output(name = "power.loss", unit = "W", display_unit = "kW")]
        #[depends(shaft_speed_rad_s, bearing_force_n)]
        /// Power taken from the stored energy by drag: viscous plus bearing rotating losses
        power_loss_w: f64 = 0.0,
        #[output(name = "bearing.torque", unit = "N.m")]
        #[depends(shaft_speed_rad_s, bearing_force_n)]
        /// Drag torque of the magnetic bearings (eddy plus hysteresis), opposing the rotation
        bearing_torque_n_m: f64 = 0.0,
        #[output(name = "bearing.powerLoss", unit = "W", display_unit = "kW")]
        #[depends(shaft_speed_rad_s, bearing_force_n)]
        /// Rotating loss of the magnetic bearings, bearing.torque * shaft.speed
        bearing_power_loss_w: f64 = 0.0,
        #[output(name = "bearing.powerElectric", unit = "W", display_unit = "kW")]
        #[depends(bearing_force_n)]
        /// Electric loss of the bearings' coils and amplifiers, drawn from their electric supply
        bearing_power_electric_w: f64 = 0.0,

        #[local(name = "der(shaft.speed)", unit = "rad/s2", derivative_of = "shaft.speed")]
        /// Shaft angular acceleration
        der_shaft_speed_rad_s2: f64 = 0.0,
        #[local(name = "drag.torque", unit = "N.m")]
        /// Viscous drag torque, opposing the rotation
        drag_torque_n_m: f64 = 0.0,
        #[local(name = "resetEnergyTotal", unit = "J", display_unit = "MJ",
                variability = Some(fmu_runtime::variables::Variability::Discrete))]
        /// Sum of the energy taken out by every reset so far
        reset_energy_total_j: f64 = 0.0,
    }
}

impl FlywheelMagBearingReset {
    fn bearing(&self) -> BearingParameters {
        BearingParameters { base_speed_rad_s: self.base_speed_rad_s, eddy_fraction: self.eddy_fraction }
    }

    fn evaluate(&mut self, losses: &BearingLosses) {
        let p = fmb::evaluate(
            losses,
            self.bearing(),
            self.inertia_kg_m2,
            self.viscous_drag_n_m_s_rad,
            self.shaft_torque_n_m,
            self.bearing_force_n,
            self.shaft_speed_rad_s,
        );
        self.drag_torque_n_m = p.viscous_torque_n_m;
        self.der_shaft_speed_rad_s2 = p.acceleration_rad_s2;
        self.energy_j = p.energy_j;
        self.power_loss_w = p.power_loss_w;
        self.bearing_torque_n_m = p.bearing.torque_n_m;
        self.bearing_power_loss_w = p.bearing.rotating_w;
        self.bearing_power_electric_w = p.bearing.electric_w;
    }
}

impl Block for FlywheelMagBearingReset {
    const IDENTIFIER: &'static str = "FlywheelMagBearingReset";
    const DESCRIPTION: &'static str =
        "Flywheel with magnetic bearings and reset speed: bearing losses plus a triggered step in stored energy";
    const DOCUMENTATION: Documentation = Documentation {
        impact_name: "Flywheel with Magnetic Bearings and Reset Speed",
        purpose: "The FlywheelMagBearing block (a flywheel with viscous drag on active magnetic bearings whose \
            eddy and hysteresis losses drag on the rotor) with the reset of FlywheelReset: at a communication \
            point where the Boolean `reset` is true, the stored energy changes by `resetEnergy` within that step \
            and the speed follows from the new energy, as a pulsed alternator gives up the energy of a shot.",
        equations: &[rotor::EQ_NEWTON, fmb::EQ_DRAG, rotor::EQ_VISCOUS, mb::EQ_INTERPOLATION, mb::EQ_SEPARATION,
            mb::EQ_TORQUE, rotor::EQ_ENERGY, rotor::EQ_RESET],
        default_data: DEFAULT_DATA,
        limitations: RESET_LIMITATIONS,
    };
    const DEFAULT_EXPERIMENT: DefaultExperiment = DefaultExperiment { start_time: 0.0, stop_time: 10.0, step_size: 0.01 };
    const RESOURCES: &'static [Resource] = &[mb::LOSS_RESOURCE];

    type Tables = BearingLosses;

    fn load_tables(&self, resources: &Resources<'_>) -> Result<BearingLosses, BlockError> {
        BearingLosses::load(resources, &self.loss_file)
    }

    fn validate(&self, losses: &BearingLosses) -> Result<(), BlockError> {
        fmb::validate(losses, self.bearing(), self.inertia_kg_m2, self.viscous_drag_n_m_s_rad, self.max_step_s)
    }

    fn initialize(&mut self, losses: &BearingLosses) {
        self.shaft_speed_rad_s = self.speed_initial_rad_s;
        self.reset_energy_total_j = 0.0;
        self.evaluate(losses);
    }


    fn discrete_update(&mut self, time: f64, _: &BearingLosses, log: &mut dyn Log) -> Result<(), BlockError> {
        if self.reset {
            // Seed section 7: the pulse's energy leaves within this step; w = sqrt(2 (E - dE) / J).
            self.shaft_speed_rad_s =
                rotor::reset_speed("resetEnergy", self.inertia_kg_m2, self.shaft_speed_rad_s, self.reset_energy_j)?;
            self.reset_energy_total_j += self.reset_energy_j;
            log.event(format_args!(
                "FlywheelMagBearingReset: reset at t = {time} s, {} J taken out",
                self.reset_energy_j
            ));
        }
        Ok(())
    }

    fn derivatives(&mut self, _time: f64, losses: &BearingLosses) {
        self.evaluate(losses);
    }

    fn outputs(&mut self, _time: f64, losses: &BearingLosses) {
        self.evaluate(losses);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mechanical::flywheel_mag_bearing::FlywheelMagBearing;
    use crate::testing::{Harness, assert_close};

    type F = Harness<FlywheelMagBearingReset>;

    #[test]
    fn a_reset_removes_reset_energy_on_top_of_the_drag_losses() {
        // Over one step with a reset, E(t+h) = E(t) - dE - integral of power.loss:
        // compared with a twin that has no reset, from the same post-reset speed.
        let h = 0.01;
        let mut f = F::init(&[("bearing.force", 3000.0)]);
        f.run(0.5, h);
        let e_before = f.get("energy");
        f.set_bool("reset", true);
        f.step(h);
        f.set_bool("reset", false);
        let w_after_reset = (2.0 * (e_before - RESET_ENERGY_J) / INERTIA_KG_M2).sqrt();
        let mut twin = Harness::<FlywheelMagBearing>::init(&[("bearing.force", 3000.0), ("speedInitial", w_after_reset)]);
        twin.step(h);
        assert_close(f.get("shaft.speed"), twin.get("shaft.speed"), 1e-14);
        assert_close(f.get("resetEnergyTotal"), RESET_ENERGY_J, 1e-15);
        // The drag over that step: the loss integral, trapezoid of power.loss, to O(h^3).
        let e_after = f.get("energy");
        let loss_j = e_before - RESET_ENERGY_J - e_after;
        let p1 = f.get("power.loss");
        let w0 = w_after_reset;
        let p0 = 0.01 * w0 * w0 + f.tables().at(f.instance.block.bearing(), 3000.0, w0).rotating_w;
        assert_close(loss_j, 0.5 * h * (p0 + p1), 1e-6);
    }

    #[test]
    fn more_than_is_stored_is_an_error_naming_the_variable() {
        let mut f = F::init(&[("resetEnergy", 5.1e6)]);
        f.set_bool("reset", true);
        let e = f.step_err(0.01);
        assert!(e.contains("\"resetEnergy\" = 5100000") && e.contains("more energy"), "{e}");
    }
}
