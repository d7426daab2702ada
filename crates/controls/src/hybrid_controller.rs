//! Hybrid Controller (IMPACT-FMU controls library; the demonstration
//! vehicle's sample control system): the controller of a series-hybrid
//! tracked vehicle of about 20 t, in three parts, each in its own module:
//!
//! - [`driver`]: a speed-following driver, a PI with conditional-integration
//!   anti-windup ([`crate::pi`]) whose total sprocket force is split into the
//!   two traction motors' torques and the friction brake;
//! - [`energy_manager`]: a charge-sustaining energy manager (engine on/off on
//!   the battery soc and the power demand's average, the engine held on its
//!   speed line by the generator);
//! - [`pfn_charger`]: PFN charging ahead of the weapon events.
//!
//! This block composes them: it declares the ports, splices in each part's
//! parameters and held state (variable groups) in value-reference order,
//! hands each part the inputs it reads, adds their bus powers into
//! power.demand (what the energy manager follows) and writes the outputs.
//!
//! Discrete-time implementation: every state of the controller (the two PI
//! integrals, the rate-limited engine power, the on/off and charging flags)
//! is advanced exactly over each communication step with the inputs held
//! over it ([`crate::pi`]), not integrated by the runtime's RK4, so the
//! controller has no continuous state and no integrator.maxStep: with held
//! inputs, the exact solution is cheaper than RK4 and independent of how a
//! step is cut, and the anti-windup switch happens at the exact instant the
//! output meets its limit instead of wherever an RK4 sub-step lands. The
//! states as they were at the last communication point, with what was held
//! there, are locals (`step.*` and each part's `*.held`, declared once by
//! [`held_state`]); the outputs at time t are those states advanced to t,
//! then the event logic and the control laws at the inputs set at t (direct
//! feedthrough of the proportional terms and the switching thresholds).
//! [`Block::discrete_update`] commits them at the start of each step.

use fmu_runtime::block_variables;
use fmu_runtime::{Block, BlockError, DefaultExperiment, Documentation, Equation};

pub mod driver;
pub mod energy_manager;
pub mod held_state;
pub mod pfn_charger;

pub use driver::{
    BRAKE_FORCE_MAX_N, DRIVER_GAIN_N_S_M, DRIVER_INTEGRAL_TIME_S, DRIVER_NATURAL_FREQUENCY_RAD_S,
    MOTOR_RATED_SPEED_RAD_S, MOTOR_RATED_TORQUE_N_M, REDUCER_RATIO, SPROCKET_RADIUS_M, VEHICLE_MASS_KG,
};
pub use energy_manager::{
    ENGINE_INERTIA_KG_M2, ENGINE_RATED_POWER_W, ENGINE_RATED_SPEED_RAD_S, ENGINE_SPEED_MIN_RAD_S,
    GENERATOR_LOOP_BANDWIDTH_RAD_S,
};
pub use pfn_charger::{PFN_CAPACITANCE_F, PFN_CHARGE_EFFICIENCY, PFN_CURRENT_MAX_A, PFN_VOLTAGE_RATED_V};

use driver::{Driver, DriverCommands, DriverInputs, EQ_DRIVER, EQ_SPLIT};
use energy_manager::{EQ_ENERGY, EQ_ENGINE, EnergyManager, EnergyManagerCommands, EnergyManagerInputs};
use pfn_charger::{EQ_PFN, PfnCharger, PfnChargerCommands, PfnChargerInputs};

block_variables! {
    /// The series-hybrid vehicle's controller: driver, energy manager, PFN charging.
    pub struct HybridController {
        /// Reference speed, from MissionMobility's speed.reference
        #[input(name = "speed.reference", unit = "m/s", display_unit = "km/h")]
        speed_reference_m_s: f64 = 0.0,
        /// Vehicle speed, from the vehicle's speed (TrackedVehicleTurning)
        #[input(name = "vehicle.speed", unit = "m/s", display_unit = "km/h")]
        vehicle_speed_m_s: f64 = 0.0,
        /// Battery state of charge, from Battery's soc
        #[input(name = "battery.soc", unit = "1", min = 0.0, max = 1.0)]
        battery_soc: f64 = 0.75,
        /// DC bus voltage, from Battery's bus.voltage (sampled at each communication point, acting from the next step on: no direct feedthrough)
        #[input(name = "bus.voltage", unit = "V", min = 0.0)]
        bus_voltage_v: f64 = 600.0,
        /// Engine shaft speed, from EngineSpeedOut's shaft.speed
        #[input(name = "engine.shaft.speed", unit = "rad/s", display_unit = "rpm", min = 0.0)]
        engine_shaft_speed_rad_s: f64 = 0.0,
        /// PFN state of charge, from PulseFormingNetwork's soc
        #[input(name = "pfn.soc", unit = "1", min = 0.0)]
        pfn_soc: f64 = 0.0,
        /// Weapon event, from MissionMobility's weapon.trigger (true for one step at the start of a weapon leg)
        #[input(name = "weapon.trigger")]
        weapon_trigger: bool = false,


        use crate::hybrid_controller::driver::driver_parameters;
        use crate::hybrid_controller::energy_manager::energy_manager_parameters;
        use crate::hybrid_controller::pfn_charger::pfn_charger_parameters;

        // --- the outputs, named for the ports they drive
        /// Left traction motor torque command, to its PmsmScalable's torque.command
        #[output(name = "motorLeft.torque.command", unit = "N.m")]
        #[depends(speed_reference_m_s, vehicle_speed_m_s, battery_soc)]
        motor_left_torque_command_n_m: f64 = 0.0,
        /// Right traction motor torque command, to its PmsmScalable's torque.command
        #[output(name = "motorRight.torque.command", unit = "N.m")]
        #[depends(speed_reference_m_s, vehicle_speed_m_s, battery_soc)]
        motor_right_torque_command_n_m: f64 = 0.0,
        /// Proportional brake command 0..1, to the vehicle's brake.command
        #[output(name = "brake.command", unit = "1", min = 0.0, max = 1.0)]
        #[depends(speed_reference_m_s, vehicle_speed_m_s, battery_soc)]
        brake_command: f64 = 0.0,
        /// Engine on, to EngineSpeedOut's on
        #[output(name = "engine.on")]
        #[depends(speed_reference_m_s, vehicle_speed_m_s, battery_soc, pfn_soc, weapon_trigger)]
        engine_on: bool = false,
        /// Throttle command 0..1, to EngineSpeedOut's throttle
        #[output(name = "engine.throttle", unit = "1", min = 0.0, max = 1.0)]
        #[depends(speed_reference_m_s, vehicle_speed_m_s, battery_soc, pfn_soc, weapon_trigger)]
        engine_throttle: f64 = 0.0,
        /// Generator torque command (negative generating, positive cranking), to the generator PmsmScalable's torque.command
        #[output(name = "generator.torque.command", unit = "N.m")]
        #[depends(speed_reference_m_s, vehicle_speed_m_s, battery_soc, engine_shaft_speed_rad_s, pfn_soc, weapon_trigger)]
        generator_torque_command_n_m: f64 = 0.0,
        /// PFN charging current command, to PulseFormingNetwork's charge.current
        #[output(name = "pfn.charge.current", unit = "A", min = 0.0)]
        #[depends(pfn_soc, weapon_trigger)]
        pfn_charge_current_a: f64 = 0.0,
        /// Electrical power the commands ask of the bus: traction (through drive.efficiency) plus PFN charging
        #[output(name = "power.demand", unit = "W", display_unit = "kW")]
        #[depends(speed_reference_m_s, vehicle_speed_m_s, battery_soc, pfn_soc, weapon_trigger)]
        power_demand_w: f64 = 0.0,
        /// First-order average of power.demand over power.averagingTime: what the engine follows
        #[output(name = "power.demandAverage", unit = "W", display_unit = "kW")]
        #[depends()]
        power_demand_average_w: f64 = 0.0,
        /// The engine power asked for (rate limited; 0 while off or cranking)
        #[output(name = "engine.power.command", unit = "W", display_unit = "kW")]
        #[depends(speed_reference_m_s, vehicle_speed_m_s, battery_soc, pfn_soc, weapon_trigger)]
        engine_power_command_w: f64 = 0.0,
        /// The engine speed the generator holds: engine.speedMin + (engine.ratedSpeed - engine.speedMin) * power / ratedPower
        #[output(name = "engine.speed.command", unit = "rad/s", display_unit = "rpm")]
        #[depends(speed_reference_m_s, vehicle_speed_m_s, battery_soc, pfn_soc, weapon_trigger)]
        engine_speed_command_rad_s: f64 = crate::hybrid_controller::energy_manager::ENGINE_SPEED_MIN_RAD_S,
        /// speed.reference - vehicle.speed
        #[output(name = "speed.error", unit = "m/s", display_unit = "km/h")]
        #[depends(speed_reference_m_s, vehicle_speed_m_s)]
        speed_error_m_s: f64 = 0.0,
        /// The driver's total sprocket force (the PI's output; motors and brake together)
        #[output(name = "force.command", unit = "N", display_unit = "kN")]
        #[depends(speed_reference_m_s, vehicle_speed_m_s, battery_soc)]
        force_command_n: f64 = 0.0,
        /// True while the PFN is being charged
        #[output(name = "pfn.charging")]
        #[depends(pfn_soc, weapon_trigger)]
        pfn_charging: bool = false,
        /// True while the brake holds the vehicle at a halt
        #[output(name = "halted")]
        #[depends(speed_reference_m_s, vehicle_speed_m_s)]
        halted: bool = false,

        // --- the states at the last communication point and what was held there
        /// Time of the last communication point (the start of the present step)
        #[local(name = "step.timeStart", unit = "s")]
        step_time_start_s: f64 = 0.0,
        /// True once the first step has started
        #[local(name = "step.started")]
        step_started: bool = false,
        use crate::hybrid_controller::driver::driver_state;
        use crate::hybrid_controller::energy_manager::energy_manager_state;
        use crate::hybrid_controller::pfn_charger::pfn_charger_state;
    }
}

const EQ_DEMAND: Equation = Equation {
    text: "P_traction = F_motors v / drive.efficiency (F_motors v >= 0), F_motors v drive.efficiency (< 0); \
           P_pfn = V_pfn pfn.charge.current / pfn.chargeEfficiency, V_pfn = pfn.voltageRated sqrt(pfn.soc); \
           power.demand = P_traction + P_pfn",
    source: "P = F v; the PFN's own bus power law (PulseFormingNetwork); soc = (V / V_rated)^2 of a linear capacitor",
};

/// The three parts at one instant: the state each would commit there, and
/// its commands.
struct PartsAt {
    driver: Driver,
    driven: DriverCommands,
    energy_manager: EnergyManager,
    managed: EnergyManagerCommands,
    pfn_charger: PfnCharger,
    charged: PfnChargerCommands,
    power_demand_w: f64,
}

impl HybridController {
    /// The driver's inputs now.
    #[inline]
    fn driver_inputs(&self) -> DriverInputs {
        DriverInputs {
            speed_reference_m_s: self.speed_reference_m_s,
            vehicle_speed_m_s: self.vehicle_speed_m_s,
            battery_soc: self.battery_soc,
            bus_voltage_v: self.bus_voltage_v,
        }
    }

    /// Every part at `time`: its state of the last communication point
    /// advanced to `time` with what was held there, then its switching logic
    /// and control laws at the inputs set now. The energy manager follows
    /// the bus power the other two ask for.
    #[inline]
    fn at(&self, time: f64) -> PartsAt {
        let elapsed_s = if self.step_started { (time - self.step_time_start_s).max(0.0) } else { 0.0 };
        let (driver, driven) = self.drive(&self.driver(), self.driver_inputs(), elapsed_s);
        let pfn_inputs = PfnChargerInputs { pfn_soc: self.pfn_soc, weapon_trigger: self.weapon_trigger };
        let (pfn_charger, charged) = self.charge_pfn(&self.pfn_charger(), pfn_inputs, time);
        let power_demand_w = driven.bus_power_w + charged.bus_power_w;
        let energy_inputs = EnergyManagerInputs {
            battery_soc: self.battery_soc,
            engine_shaft_speed_rad_s: self.engine_shaft_speed_rad_s,
            power_demand_w,
        };
        let (energy_manager, managed) = self.manage_energy(&self.energy_manager(), energy_inputs, elapsed_s);
        PartsAt { driver, driven, energy_manager, managed, pfn_charger, charged, power_demand_w }
    }

    /// Writes the outputs of the commands at one instant.
    #[inline]
    fn write(&mut self, now: &PartsAt) {
        let (driven, managed, charged) = (&now.driven, &now.managed, &now.charged);
        self.speed_error_m_s = driven.speed_error_m_s;
        self.force_command_n = driven.force_n;
        self.motor_left_torque_command_n_m = driven.motor_torque_n_m;
        self.motor_right_torque_command_n_m = driven.motor_torque_n_m;
        self.brake_command = driven.brake;
        self.halted = driven.halted;
        self.engine_on = managed.engine_on;
        self.engine_power_command_w = managed.engine_power_w;
        self.engine_speed_command_rad_s = managed.engine_speed_command_rad_s;
        self.engine_throttle = managed.throttle;
        self.generator_torque_command_n_m = managed.generator_torque_n_m;
        self.pfn_charging = charged.charging;
        self.pfn_charge_current_a = charged.current_a;
        self.power_demand_w = now.power_demand_w;
        self.power_demand_average_w = managed.power_demand_average_w;
    }

    /// The parameters that must be positive, and why, in the order they are
    /// checked: across the parts as the block has always checked them, so
    /// that of several bad parameters the same one is named.
    fn positive_parameters(&self) -> [(&'static str, f64, &'static str); 20] {
        [
            (
                "driver.naturalFrequency",
                self.driver_natural_frequency_rad_s,
                "must be > 0 (Ti = 2 damping / naturalFrequency)",
            ),
            ("driver.damping", self.driver_damping, "must be > 0 (Ti = 2 damping / naturalFrequency)"),
            (
                "engine.powerRiseTime",
                self.engine_power_rise_time_s,
                "must be > 0 (the rate limit is ratedPower / powerRiseTime)",
            ),
            (
                "engine.powerFallTime",
                self.engine_power_fall_time_s,
                "must be > 0 (the rate limit is ratedPower / powerFallTime)",
            ),
            ("reducer.ratio", self.reducer_ratio, "must be > 0 (motor speed = ratio * sprocket speed)"),
            ("sprocketRadius", self.sprocket_radius_m, "must be > 0 (force = torque / radius)"),
            ("motor.ratedSpeed", self.motor_rated_speed_rad_s, "must be > 0 (the envelope's corner)"),
            ("drive.efficiency", self.drive_efficiency, "must be > 0 (the power demand divides by it)"),
            ("engine.ratedPower", self.engine_rated_power_w, "must be > 0 (the throttle divides by the rated torque)"),
            (
                "engine.ratedSpeed",
                self.engine_rated_speed_rad_s,
                "must be > 0 (the rated torque is ratedPower / ratedSpeed)",
            ),
            (
                "engine.speedMin",
                self.engine_speed_min_rad_s,
                "must be > 0 (the generator feedforward divides by the speed command)",
            ),
            ("bus.voltageBand", self.bus_voltage_band_v, "must be > 0 (the cutback's rate divides by it)"),
            ("regen.cutbackTime", self.regen_cutback_time_s, "must be > 0 (the cutback's rate divides by it)"),
            ("power.averagingTime", self.power_averaging_time_s, "must be > 0 (the average's time constant)"),
            ("engine.trimTime", self.engine_trim_time_s, "must be > 0 (the trim's rate divides by it)"),
            ("generator.bandwidth", self.generator_bandwidth_rad_s, "must be > 0 (Tg = 4 / bandwidth)"),
            ("pfn.capacitance", self.pfn_capacitance_f, "must be > 0 (q = C v)"),
            ("pfn.voltageRated", self.pfn_voltage_rated_v, "must be > 0 (soc = (v / voltageRated)^2)"),
            ("pfn.chargeEfficiency", self.pfn_charge_efficiency, "must be > 0 (the charger's bus power divides by it)"),
            ("pfn.taperTime", self.pfn_taper_time_s, "must be > 0 (the taper current divides by it)"),
        ]
    }

    /// The parameters that must be in order: (name, value, out of order, reason), in the order they are checked.
    fn ordered_parameters(&self) -> [(&'static str, f64, bool, &'static str); 4] {
        [
            (
                "soc.low",
                self.soc_low,
                self.soc_low >= self.soc_high,
                "must be below soc.high (the energy manager's hysteresis band)",
            ),
            (
                "power.engineOff",
                self.power_engine_off_w,
                self.power_engine_off_w > self.power_engine_on_w,
                "must not exceed power.engineOn (the hysteresis on the power demand)",
            ),
            (
                "pfn.socStart",
                self.pfn_soc_start,
                self.pfn_soc_start > self.pfn_soc_stop,
                "must not exceed pfn.socStop (the charging hysteresis)",
            ),
            (
                "engine.speedMin",
                self.engine_speed_min_rad_s,
                self.engine_speed_min_rad_s > self.engine_rated_speed_rad_s,
                "must not exceed engine.ratedSpeed (the speed line rises with the power)",
            ),
        ]
    }

    fn check_positive(name: &'static str, value: f64, reason: &'static str) -> Result<(), BlockError> {
        if value > 0.0 { Ok(()) } else { Err(BlockError::InvalidParameter { name, value, reason }) }
    }
}

impl Block for HybridController {
    const IDENTIFIER: &'static str = "HybridController";
    const DESCRIPTION: &'static str = "Series-hybrid vehicle controller: PI speed-following driver with anti-windup, \
        charge-sustaining engine/generator energy manager, PFN charging ahead of the weapon events";
    const DOCUMENTATION: Documentation = Documentation {
        impact_name: "Sample control system of the IMPACT Demonstration Model (IMPACT-FMU controls library)",
        purpose: "The controller of the series-hybrid tracked vehicle of the demonstration model. Inputs from \
            MissionMobility (speed.reference, weapon.trigger), the vehicle (vehicle.speed), the Battery \
            (battery.soc), EngineSpeedOut (engine.shaft.speed) and the PulseFormingNetwork (pfn.soc); outputs named \
            for the ports they drive: the two traction PmsmScalable's torque.command, the vehicle's brake.command, \
            EngineSpeedOut's on and throttle, the generator PmsmScalable's torque.command (negative generating, \
            positive cranking the engine) and the PFN's charge.current. The driver is a PI with \
            conditional-integration anti-windup on the speed error, its output the total sprocket force, split into equal \
            motor torques within the motors' envelope, regenerative braking first and the brake for the rest, \
            decelerating at no more than driver.decelerationMax; at a halt the brake holds the vehicle. The \
            energy manager switches the engine on and off on the battery soc and the power demand's average with \
            hysteresis and, while the engine runs, asks for that average plus a charging power (rate limited); the generator holds the engine on its speed line by a PI on the \
            engine speed around the power's feedforward torque, the throttle is the feedforward of the engine \
            torque, trimmed slowly until the speed loop's integral vanishes (the commanded power delivered). \
            The PFN is kept charged (or charged for an engagement time after each weapon trigger) with hysteresis, \
            within the charger's current and power, tapering to full. Every state is advanced exactly \
            over each communication step with the inputs held (no continuous state, no integrator.maxStep).",
        equations: &[EQ_DRIVER, EQ_SPLIT, EQ_DEMAND, EQ_ENERGY, EQ_ENGINE, EQ_PFN],
        default_data: "Notional ~20 t series-hybrid tracked vehicle (docs/conventions.md): two 150 kW traction motors \
            (PmsmScalable's defaults: 477 N.m to 3000 rpm) through reducers of ratio 10 to sprockets of 0.3 m (31.8 \
            kN at the sprockets at low speed), 120 kN of brake, a 300 kW / 2400 rpm diesel (EngineSpeedOut's \
            defaults) on a generator of 1194 N.m, the 600 V bus's battery held between soc 0.6 and 0.75 (up to \
            0.825 under a sustained demand, the charging power 0 at 0.7875), the 2 MJ PFN (PulseFormingNetwork's \
            defaults) charged at up to 100 A \
            and 400 kW; regeneration cut back above 690 V (600 V + 15 %). Driver gains for the mass alone with a double closed-loop pole at -1 rad/s: K = 40 kN per \
            m/s, Ti = 2 s, decelerating at 2.5 m/s2 at most; the engine speed loop at 10 rad/s for 2.5 kg m^2, its \
            throttle trim over 2 s. Made up for this project.",
        limitations: "Straight running: both motors get the same torque (no steering input). The controller knows \
            the machines only through its parameters (envelope, ratios, engine rating and drag), which must match \
            the blocks it drives; the throttle feedforward assumes the engine's normalized torque equals the \
            throttle (exact at rated speed in the shipped map); the trim corrects the rest within 0.5 of throttle \
            over a few trimTime. Inputs are held over each step (zero-order hold): the control laws are exact \
            for held inputs and act on the values set at each communication point, so in a co-simulation loop they see the \
            plant one step late (at h = 10 ms this is negligible against the 1 rad/s driver loop and the 10 rad/s \
            engine loop); the PFN taper overshoots no more than its target for steps up to pfn.taperTime. The \
            power demand is estimated from the controller's own commands, not measured. The regeneration's cutback \
            acts on the bus voltage sampled at the last communication point: a braking that starts within a step \
            can take the bus past bus.voltageMax for that step and the few the integral law needs (tens of ms); \
            the engine's power falls at ratedPower / powerFallTime, so its surplus charges the battery for that \
            long when a load stops.",
    };
    const DEFAULT_EXPERIMENT: DefaultExperiment =
        DefaultExperiment { start_time: 0.0, stop_time: 10.0, step_size: 0.01 };

    fmu_runtime::no_tables!();

    fn validate(&self, _: &()) -> Result<(), BlockError> {
        for (name, value, reason) in self.positive_parameters() {
            Self::check_positive(name, value, reason)?;
        }
        for (name, value, out_of_order, reason) in self.ordered_parameters() {
            if out_of_order {
                return Err(BlockError::InvalidParameter { name, value, reason });
            }
        }
        Ok(())
    }

    fn initialize(&mut self, _: &()) {
        // Every held value starts at its declared start but for what the
        // driver samples of the inputs (shown by the locals until the first
        // step commits them all).
        let driver = self.driver_at_start(&self.driver(), self.driver_inputs());
        self.commit_driver(&driver);
    }

    fn discrete_update(&mut self, time: f64, _: &(), _log: &mut dyn fmu_runtime::Log) -> Result<(), BlockError> {
        // Commit the states at this point and hold what the step needs.
        let now = self.at(time);
        self.commit_driver(&now.driver);
        self.commit_energy_manager(&now.energy_manager);
        self.commit_pfn_charger(&now.pfn_charger);
        self.step_started = true;
        self.step_time_start_s = time;
        Ok(())
    }

    fn outputs(&mut self, time: f64, _: &()) {
        let now = self.at(time);
        self.write(&now);
    }
}

#[cfg(test)]
mod tests {
    //! The block as a whole, and the harness every part's tests drive it through.
    use super::*;
    use crate::testing::Harness;
    use fmu_runtime::variables::Variables;

    pub(super) type C = Harness<HybridController>;

    pub(super) const G: f64 = REDUCER_RATIO;
    pub(super) const R: f64 = SPROCKET_RADIUS_M;
    pub(super) const H: f64 = 0.01;

    /// A controller with the PFN full and the battery in the band (engine off).
    pub(super) fn quiet(more: &[(&str, f64)]) -> C {
        let mut setup = vec![("pfn.soc", 1.0), ("battery.soc", 0.7)];
        setup.extend_from_slice(more);
        C::init(&setup)
    }

    /// Both motors' envelope at the sprockets at this speed, written
    /// independently of the block's.
    pub(super) fn motor_force_max_n(v: f64) -> f64 {
        let w = G * v.abs() / R;
        let torque = if w <= MOTOR_RATED_SPEED_RAD_S { MOTOR_RATED_TORQUE_N_M } else { 150.0e3 / w };
        2.0 * G * torque / R
    }

    #[test]
    fn the_declaration_has_a_real_first_no_state_and_the_ports_it_drives() {
        let info = fmu_runtime::describe::<HybridController>().unwrap();
        let first_input =
            info.variables.iter().find(|v| v.spec.causality == fmu_runtime::variables::Causality::Input).unwrap();
        assert_eq!(first_input.spec.name, "speed.reference");
        assert!(matches!(first_input.start, Some(fmu_runtime::variables::Start::Real(_))));
        assert!(C::state_names().is_empty(), "every state is advanced exactly per step, none by RK4");
        for name in [
            "motorLeft.torque.command",
            "motorRight.torque.command",
            "brake.command",
            "engine.on",
            "engine.throttle",
            "generator.torque.command",
            "pfn.charge.current",
        ] {
            assert_eq!(
                info.variable(name).unwrap().spec.causality,
                fmu_runtime::variables::Causality::Output,
                "{name}"
            );
        }
    }

    #[test]
    fn each_part_starts_at_its_declared_start_values() {
        let block = HybridController::from_start_values();
        assert_eq!(block.driver(), Driver::default());
        assert_eq!(block.energy_manager(), EnergyManager::default());
        assert_eq!(block.pfn_charger(), PfnCharger::default());
    }

    #[test]
    fn bad_parameters_are_refused_by_name() {
        assert!(C::init_err(&[("driver.naturalFrequency", 0.0)]).contains("\"driver.naturalFrequency\""));
        assert!(C::init_err(&[("generator.bandwidth", 0.0)]).contains("\"generator.bandwidth\""));
        assert!(C::init_err(&[("soc.low", 0.8)]).contains("\"soc.low\""));
        assert!(C::init_err(&[("power.engineOff", 200.0e3)]).contains("\"power.engineOff\""));
        assert!(C::init_err(&[("pfn.socStart", 0.999)]).contains("\"pfn.socStart\""));
        assert!(C::init_err(&[("sprocketRadius", 0.0)]).contains("\"sprocketRadius\""));
        assert!(C::init_err(&[("engine.speedMin", 300.0)]).contains("\"engine.speedMin\""));
    }
}
