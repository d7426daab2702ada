//! Hybrid Controller (IMPACT-FMU controls library; the demonstration
//! vehicle's sample control system, issue 15): the controller of a
//! series-hybrid tracked vehicle of about 20 t, in three parts.
//!
//! - A speed-following driver: a PI controller with conditional-integration
//!   anti-windup ([`crate::pi`]) on the error between MissionMobility's
//!   `speed.reference` and the vehicle's `speed` gives the total sprocket
//!   force; it is split into the two traction motors' torque commands
//!   (through the reducer ratio and the sprocket radius) within the motors'
//!   torque-speed envelope, regenerative braking first and the friction
//!   brake (`brake.command`, 0..1 of brakeForceMax) for the rest, the
//!   regeneration cut back when the sampled bus voltage passes
//!   bus.voltageMax. At a halt the brake holds the vehicle and the integral
//!   is reset.
//! - A charge-sustaining energy manager (a thermostat with a power follower,
//!   M. Ehsani, Y. Gao, A. Emadi, Modern Electric, Hybrid Electric, and Fuel
//!   Cell Vehicles, 2nd ed., CRC 2010, section 8.2): the engine is switched
//!   on below soc.low or when the power demand's average (a first-order
//!   average over power.averagingTime: load leveling, bursts are the
//!   battery's) exceeds power.engineOn, and off above soc.high when the
//!   average is below power.engineOff; while it runs it delivers the
//!   average (or the demand, when that is lower) plus a charging power that
//!   falls from power.charge at soc.high to -power.charge above the band,
//!   rate limited.
//!   The generator holds the engine on its speed line by a PI on the engine
//!   speed around the power's feedforward torque (cranking the engine
//!   through it when the engine is started at rest); the throttle is the
//!   feedforward of the engine's torque for that power, trimmed slowly
//!   until the speed loop's integral is zero (the engine then delivers the
//!   commanded power whatever its map).
//! - PFN charging ahead of the weapon events: the pulse forming network is
//!   kept charged (pfn.holdCharged, the default: the capacitor does not
//!   leak, so a charge made early costs nothing and the first shot of a
//!   weapon event finds it full), or charged only for pfn.engagementTime
//!   after each weapon trigger; charging starts below pfn.socStart and stops
//!   at pfn.socStop (hysteresis), at currentMax within the charger's power
//!   pfn.powerMax, tapering to full over pfn.taperTime.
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
//! there, are locals (`step.*` and `*.held`); the outputs at time t are
//! those states advanced to t, then the event logic and the control laws at
//! the inputs set at t (direct feedthrough of the proportional terms and
//! the switching thresholds). [`Block::discrete_update`] commits them at
//! the start of each step.

use fmu_runtime::block_variables;
use fmu_runtime::{Block, BlockError, DefaultExperiment, Documentation, Equation};

use crate::pi::{PiLaw, integrate_within, rate_limited};

/// Default vehicle mass the driver's gains are tuned for: the vehicles
/// library's massEmpty (19.4 t) with its 600 kg of fuel.
pub const VEHICLE_MASS_KG: f64 = 20.0e3;
/// Closed-loop natural frequency of the speed loop with the mass alone, rad/s.
pub const DRIVER_NATURAL_FREQUENCY_RAD_S: f64 = 1.0;
/// Default driver gain K = 2 zeta wn m with zeta = 1: 40 kN per m/s.
pub const DRIVER_GAIN_N_S_M: f64 = 2.0 * DRIVER_NATURAL_FREQUENCY_RAD_S * VEHICLE_MASS_KG;
/// Default driver integral time Ti = 2 zeta / wn: 2 s.
pub const DRIVER_INTEGRAL_TIME_S: f64 = 2.0 / DRIVER_NATURAL_FREQUENCY_RAD_S;
/// Reducer ratio motor to sprocket (SpeedReducer's default).
pub const REDUCER_RATIO: f64 = 10.0;
/// Sprocket radius (the vehicles library's default), m.
pub const SPROCKET_RADIUS_M: f64 = 0.3;
/// Largest brake force (the vehicles library's default), N.
pub const BRAKE_FORCE_MAX_N: f64 = 120.0e3;
/// Traction motor rated speed: PmsmScalable's default, 3000 rpm.
pub const MOTOR_RATED_SPEED_RAD_S: f64 = 100.0 * std::f64::consts::PI;
/// Traction motor rated torque: PmsmScalable's default, 150 kW at 3000 rpm.
pub const MOTOR_RATED_TORQUE_N_M: f64 = 150.0e3 / MOTOR_RATED_SPEED_RAD_S;
/// Engine rated power (EngineSpeedOut's default), W.
pub const ENGINE_RATED_POWER_W: f64 = 300.0e3;
/// Engine rated speed (EngineSpeedOut's default, 2400 rpm), rad/s.
pub const ENGINE_RATED_SPEED_RAD_S: f64 = 80.0 * std::f64::consts::PI;
/// The engine speed command at zero power: 70 % of rated (1680 rpm), where
/// the notional diesel's map has its lowest specific fuel consumption.
pub const ENGINE_SPEED_MIN_RAD_S: f64 = 0.7 * ENGINE_RATED_SPEED_RAD_S;
/// Engine inertia the generator's speed loop is tuned for (EngineSpeedOut's default), kg m^2.
pub const ENGINE_INERTIA_KG_M2: f64 = 2.5;
/// Generator speed-loop bandwidth, rad/s.
pub const GENERATOR_LOOP_BANDWIDTH_RAD_S: f64 = 10.0;
/// PFN defaults (PulseFormingNetwork's).
pub const PFN_CAPACITANCE_F: f64 = 0.04;
pub const PFN_VOLTAGE_RATED_V: f64 = 10.0e3;
pub const PFN_CURRENT_MAX_A: f64 = 100.0;
pub const PFN_CHARGE_EFFICIENCY: f64 = 0.95;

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

        // --- the driver
        /// Vehicle mass the speed loop is tuned for: K = 2 damping naturalFrequency mass, Ti = 2 damping / naturalFrequency
        #[parameter(name = "vehicle.mass", unit = "kg", min = 0.0)]
        vehicle_mass_kg: f64 = VEHICLE_MASS_KG,
        /// Natural frequency of the speed loop closed around the mass (pole placement)
        #[parameter(name = "driver.naturalFrequency", unit = "rad/s", min = 0.0)]
        driver_natural_frequency_rad_s: f64 = DRIVER_NATURAL_FREQUENCY_RAD_S,
        /// Damping ratio of the speed loop closed around the mass (1: a double pole)
        #[parameter(name = "driver.damping", unit = "1", min = 0.0)]
        driver_damping: f64 = 1.0,
        /// Largest deceleration the driver asks for (a service brake of about 0.25 g): the force limit mass * decelerationMax
        #[parameter(name = "driver.decelerationMax", unit = "m/s2", min = 0.0)]
        driver_deceleration_max_m_s2: f64 = 2.5,
        /// Speed ratio motor to sprocket of each side's SpeedReducer
        #[parameter(name = "reducer.ratio", unit = "1", min = 0.0)]
        reducer_ratio: f64 = REDUCER_RATIO,
        /// Sprocket radius of the vehicle
        #[parameter(name = "sprocketRadius", unit = "m", min = 0.0)]
        sprocket_radius_m: f64 = SPROCKET_RADIUS_M,
        /// The vehicle's brake force at brake.command = 1
        #[parameter(name = "brakeForceMax", unit = "N", display_unit = "kN", min = 0.0)]
        brake_force_max_n: f64 = BRAKE_FORCE_MAX_N,
        /// Traction motor rated torque: the envelope up to motor.ratedSpeed (PmsmScalable's ratedTorque)
        #[parameter(name = "motor.ratedTorque", unit = "N.m", min = 0.0)]
        motor_rated_torque_n_m: f64 = MOTOR_RATED_TORQUE_N_M,
        /// Traction motor rated speed: above it the envelope is ratedTorque * ratedSpeed / speed (PmsmScalable's ratedSpeed)
        #[parameter(name = "motor.ratedSpeed", unit = "rad/s", display_unit = "rpm", min = 0.0)]
        motor_rated_speed_rad_s: f64 = MOTOR_RATED_SPEED_RAD_S,
        /// Efficiency bus to sprocket assumed for the power demand (motor, inverter, reducer)
        #[parameter(name = "drive.efficiency", unit = "1", min = 0.0, max = 1.0)]
        drive_efficiency: f64 = 0.9,
        /// Below this speed regenerative braking fades linearly to 0 and the brake takes over
        #[parameter(name = "regen.speedMin", unit = "m/s", min = 0.0)]
        regen_speed_min_m_s: f64 = 1.0,
        /// Above this battery soc there is no regenerative braking
        #[parameter(name = "battery.socMax", unit = "1", min = 0.0, max = 1.0)]
        battery_soc_max: f64 = 0.9,
        /// Bus voltage at which regenerative braking is cut to 0 (the brake takes over): 600 V + 15 %
        #[parameter(name = "bus.voltageMax", unit = "V", min = 0.0)]
        bus_voltage_max_v: f64 = 690.0,
        /// With regen.cutbackTime: the regeneration's acceptance falls at (V - bus.voltageMax) / (bus.voltageBand * regen.cutbackTime) above the ceiling (and recovers below it)
        #[parameter(name = "bus.voltageBand", unit = "V", min = 0.0)]
        bus_voltage_band_v: f64 = 20.0,
        /// Time scale of the regeneration's cutback (an integral law on the sampled bus voltage, slow enough for a stiff battery)
        #[parameter(name = "regen.cutbackTime", unit = "s", min = 0.0)]
        regen_cutback_time_s: f64 = 0.1,
        /// With speed.reference and the speed both at or below this, the brake holds the vehicle and the integral is reset
        #[parameter(name = "halt.speed", unit = "m/s", min = 0.0)]
        halt_speed_m_s: f64 = 0.1,

        // --- the energy manager
        /// The engine is started below this battery soc
        #[parameter(name = "soc.low", unit = "1", min = 0.0, max = 1.0)]
        soc_low: f64 = 0.6,
        /// The engine is stopped above this battery soc (when the demand is below power.engineOff); full charging power up to it
        #[parameter(name = "soc.high", unit = "1", min = 0.0, max = 1.0)]
        soc_high: f64 = 0.75,
        /// The engine is started when the power demand's average exceeds this
        #[parameter(name = "power.engineOn", unit = "W", display_unit = "kW", min = 0.0)]
        power_engine_on_w: f64 = 100.0e3,
        /// The engine may be stopped (above soc.high) only while the power demand's average is below this
        #[parameter(name = "power.engineOff", unit = "W", display_unit = "kW", min = 0.0)]
        power_engine_off_w: f64 = 40.0e3,
        /// Time constant of the power demand's average, which the engine follows and is switched on (load leveling: bursts are the battery's)
        #[parameter(name = "power.averagingTime", unit = "s", min = 0.0)]
        power_averaging_time_s: f64 = 30.0,
        /// Battery charging power added to the demand while the engine runs, up to soc.high (negative above the band)
        #[parameter(name = "power.charge", unit = "W", display_unit = "kW", min = 0.0)]
        power_charge_w: f64 = 60.0e3,
        /// Engine rated power: the largest engine power command (EngineSpeedOut's ratedPower)
        #[parameter(name = "engine.ratedPower", unit = "W", display_unit = "kW", min = 0.0)]
        engine_rated_power_w: f64 = ENGINE_RATED_POWER_W,
        /// Engine rated speed: the speed command at rated power (EngineSpeedOut's ratedSpeed)
        #[parameter(name = "engine.ratedSpeed", unit = "rad/s", display_unit = "rpm", min = 0.0)]
        engine_rated_speed_rad_s: f64 = ENGINE_RATED_SPEED_RAD_S,
        /// The engine speed command at zero power; linear in the power up to engine.ratedSpeed
        #[parameter(name = "engine.speedMin", unit = "rad/s", display_unit = "rpm", min = 0.0)]
        engine_speed_min_rad_s: f64 = ENGINE_SPEED_MIN_RAD_S,
        /// The engine power command moves by at most ratedPower per this time (3 s: 100 kW/s)
        #[parameter(name = "engine.powerRiseTime", unit = "s", min = 0.0)]
        engine_power_rise_time_s: f64 = 3.0,
        /// The engine power command falls by at most ratedPower per this time (0.5 s: 600 kW/s; the generator's speed loop absorbs the throttle's lag)
        #[parameter(name = "engine.powerFallTime", unit = "s", min = 0.0)]
        engine_power_fall_time_s: f64 = 0.5,
        /// The throttle trim moves by the generator loop's integral torque over ratedTorque in this time (slow against the speed loop)
        #[parameter(name = "engine.trimTime", unit = "s", min = 0.0)]
        engine_trim_time_s: f64 = 2.0,
        /// The engine's Coulomb drag, for the throttle feedforward (EngineSpeedOut's dragCoulomb)
        #[parameter(name = "engine.dragCoulomb", unit = "N.m", min = 0.0)]
        engine_drag_coulomb_n_m: f64 = 40.0,
        /// The engine's viscous drag, for the throttle feedforward (EngineSpeedOut's dragViscous)
        #[parameter(name = "engine.dragViscous", unit = "N.m.s/rad", min = 0.0)]
        engine_drag_viscous_n_m_s_rad: f64 = 0.25,
        /// Largest generating (braking) torque command: engine.ratedPower / engine.ratedSpeed
        #[parameter(name = "generator.torqueMax", unit = "N.m", min = 0.0)]
        generator_torque_max_n_m: f64 = ENGINE_RATED_POWER_W / ENGINE_RATED_SPEED_RAD_S,
        /// Largest motoring torque command (cranking the engine, holding its speed)
        #[parameter(name = "generator.crankTorque", unit = "N.m", min = 0.0)]
        generator_crank_torque_n_m: f64 = 300.0,
        /// Engine and generator inertia the speed loop is tuned for (EngineSpeedOut's inertia): Kg = inertia * bandwidth
        #[parameter(name = "engine.inertia", unit = "kg.m2", min = 0.0)]
        engine_inertia_kg_m2: f64 = ENGINE_INERTIA_KG_M2,
        /// Crossover of the engine speed loop: Kg = inertia * bandwidth, Tg = 4 / bandwidth
        #[parameter(name = "generator.bandwidth", unit = "rad/s", min = 0.0)]
        generator_bandwidth_rad_s: f64 = GENERATOR_LOOP_BANDWIDTH_RAD_S,

        // --- PFN charging
        /// True: the PFN is kept charged all the time; false: charged only for pfn.engagementTime after each weapon.trigger
        #[parameter(name = "pfn.holdCharged")]
        pfn_hold_charged: bool = true,
        /// With pfn.holdCharged false: how long after a weapon.trigger the PFN is charged
        #[parameter(name = "pfn.engagementTime", unit = "s", min = 0.0)]
        pfn_engagement_time_s: f64 = 60.0,
        /// PFN capacitance (PulseFormingNetwork's capacitance)
        #[parameter(name = "pfn.capacitance", unit = "F", min = 0.0)]
        pfn_capacitance_f: f64 = PFN_CAPACITANCE_F,
        /// PFN rated voltage, pfn.soc = 1 (PulseFormingNetwork's voltageRated)
        #[parameter(name = "pfn.voltageRated", unit = "V", display_unit = "kV", min = 0.0)]
        pfn_voltage_rated_v: f64 = PFN_VOLTAGE_RATED_V,
        /// Largest charging current commanded (PulseFormingNetwork's currentMax)
        #[parameter(name = "pfn.currentMax", unit = "A", min = 0.0)]
        pfn_current_max_a: f64 = PFN_CURRENT_MAX_A,
        /// PFN charger efficiency (PulseFormingNetwork's chargeEfficiency), for the charger's bus power
        #[parameter(name = "pfn.chargeEfficiency", unit = "1", min = 0.0, max = 1.0)]
        pfn_charge_efficiency: f64 = PFN_CHARGE_EFFICIENCY,
        /// Largest power the PFN charger may draw from the bus
        #[parameter(name = "pfn.powerMax", unit = "W", display_unit = "kW", min = 0.0)]
        pfn_power_max_w: f64 = 400.0e3,
        /// Charging starts when pfn.soc falls below this
        #[parameter(name = "pfn.socStart", unit = "1", min = 0.0, max = 1.0)]
        pfn_soc_start: f64 = 0.95,
        /// Charging stops when pfn.soc reaches this
        #[parameter(name = "pfn.socStop", unit = "1", min = 0.0, max = 1.0)]
        pfn_soc_stop: f64 = 0.995,
        /// Near full, the current is the missing charge over this time (no overshoot for steps up to it)
        #[parameter(name = "pfn.taperTime", unit = "s", min = 0.0)]
        pfn_taper_time_s: f64 = 0.2,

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
        engine_speed_command_rad_s: f64 = ENGINE_SPEED_MIN_RAD_S,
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
        /// Integral term of the speed loop at the last communication point
        #[local(name = "driver.integral", unit = "N", display_unit = "kN")]
        driver_integral_n: f64 = 0.0,
        /// Speed error held over the present step
        #[local(name = "driver.error.held", unit = "m/s")]
        driver_error_held_m_s: f64 = 0.0,
        /// Upper force limit held over the present step (the motors' envelope at the speed there)
        #[local(name = "driver.forceMax.held", unit = "N")]
        driver_force_max_held_n: f64 = 0.0,
        /// Lower force limit held over the present step (regeneration and brake)
        #[local(name = "driver.forceMin.held", unit = "N")]
        driver_force_min_held_n: f64 = 0.0,
        /// bus.voltage sampled at the last communication point (what the regeneration limit uses over the step)
        #[local(name = "bus.voltage.held", unit = "V")]
        bus_voltage_held_v: f64 = 600.0,
        /// Fraction of the regeneration allowed, at the last communication point (1 below bus.voltageMax)
        #[local(name = "regen.acceptance", unit = "1")]
        regen_acceptance: f64 = 1.0,
        /// Halted over the present step (the integral held at 0)
        #[local(name = "halted.held")]
        halted_held: bool = false,
        /// The engine on/off state over the present step
        #[local(name = "engine.running.held")]
        engine_on_held: bool = false,
        /// Engine power command at the last communication point
        #[local(name = "engine.power.start", unit = "W")]
        engine_power_start_w: f64 = 0.0,
        /// The power the command moves towards over the present step
        #[local(name = "engine.power.target.held", unit = "W")]
        engine_power_target_held_w: f64 = 0.0,
        /// power.demandAverage at the last communication point
        #[local(name = "power.demandAverage.start", unit = "W")]
        power_demand_average_start_w: f64 = 0.0,
        /// power.demand held over the present step (the average's input)
        #[local(name = "power.demand.held", unit = "W")]
        power_demand_held_w: f64 = 0.0,
        /// Integral term of the engine speed loop at the last communication point
        #[local(name = "generator.integral", unit = "N.m")]
        generator_integral_n_m: f64 = 0.0,
        /// Engine speed error held over the present step
        #[local(name = "generator.error.held", unit = "rad/s")]
        generator_error_held_rad_s: f64 = 0.0,
        /// Feedforward torque held over the present step (the PI's limits are around it)
        #[local(name = "generator.feedforward.held", unit = "N.m")]
        generator_feedforward_held_n_m: f64 = 0.0,
        /// Throttle trim at the last communication point: what the engine's map needs beyond the feedforward
        #[local(name = "engine.throttleTrim", unit = "1")]
        engine_throttle_trim: f64 = 0.0,
        /// The PFN charging state over the present step
        #[local(name = "pfn.charging.held")]
        pfn_charging_held: bool = false,
        /// With pfn.holdCharged false: until when the PFN is charged after the last weapon.trigger
        #[local(name = "pfn.engagementEnd", unit = "s")]
        pfn_engagement_end_s: f64 = f64::MIN,
    }
}

const EQ_DRIVER: Equation = Equation {
    text: "e = speed.reference - vehicle.speed; F = clamp(K e + I, F_min, F_max), dI/dt = (K / Ti) e, held (dI/dt = 0) \
           while F is at the limit e drives it towards (conditional integration); over a step with e held: \
           I(t0 + s) = I0 + (K/Ti) e s cut off where K e + I meets that limit; F_max = 2 G T_env(w_m) / r, \
           w_m = G |vehicle.speed| / r, T_env(w) = motor.ratedTorque min(1, motor.ratedSpeed / w); \
           F_min = -min(F_regen + brakeForceMax, vehicle.mass driver.decelerationMax); K = 2 driver.damping \
           driver.naturalFrequency vehicle.mass, Ti = 2 driver.damping / \
           driver.naturalFrequency (pole placement on the mass alone)",
    source: "K. J. Astrom, T. Hagglund, Advanced PID Control (ISA 2006), sections 3.2 (the standard form), 3.5 \
             (integrator windup, conditional integration) and 6.4 (pole placement); the exact solution for a held \
             error is the linear ramp cut at the limit",
};
const EQ_SPLIT: Equation = Equation {
    text: "F >= 0: F_motors = F, brake.command = 0; F < 0: F_motors = max(F, -F_regen), brake.command = \
           clamp((F_motors - F) / brakeForceMax, 0, 1); F_regen = F_max min(1, |vehicle.speed| / regen.speedMin) \
           (0 when battery.soc > battery.socMax), times the acceptance a, d(a)/dt = (bus.voltageMax - V) / \
           (bus.voltageBand regen.cutbackTime) within 0..1 (conditional integration), V the bus.voltage sampled at the \
           last communication point; motorLeft.torque.command = motorRight.torque.command = F_motors r \
           / (2 G); halted (speed.reference <= halt.speed and |vehicle.speed| <= halt.speed): torques 0, \
           brake.command = 1, I = 0",
    source: "statics of the drive line: sprocket torque = reducer ratio G times motor torque, force = torque / \
             sprocket radius r, shared equally by the two tracks (straight running); regenerative braking first \
             (Ehsani, Gao, Emadi, Modern Electric, Hybrid Electric, and Fuel Cell Vehicles, 2nd ed. (2010), \
             chapter 14)",
};
const EQ_DEMAND: Equation = Equation {
    text: "P_traction = F_motors v / drive.efficiency (F_motors v >= 0), F_motors v drive.efficiency (< 0); \
           P_pfn = V_pfn pfn.charge.current / pfn.chargeEfficiency, V_pfn = pfn.voltageRated sqrt(pfn.soc); \
           power.demand = P_traction + P_pfn",
    source: "P = F v; the PFN's own bus power law (PulseFormingNetwork); soc = (V / V_rated)^2 of a linear capacitor",
};
const EQ_ENERGY: Equation = Equation {
    text: "power.averagingTime d(power.demandAverage)/dt = power.demand - power.demandAverage (exact for the demand \
           held over a step); engine.on: off -> on when battery.soc < soc.low or power.demandAverage > \
           power.engineOn; on -> off when battery.soc > soc.high and power.demandAverage < power.engineOff; while \
           on: P_target = clamp(min(power.demandAverage, max(power.demand, 0)) + P_charge, 0, engine.ratedPower) (rises \
           followed on average, falls at once), P_charge = power.charge clamp((soc.high + d - battery.soc) / d, -1, 1), \
           d = (soc.high - soc.low) / 4 (0 while the engine is below 0.9 engine.speedMin: cranking); \
           engine.power.command moves to P_target at ratedPower / engine.powerRiseTime at most upwards, \
           ratedPower / engine.powerFallTime downwards (load shed fast, so that a load that stops does not \
           charge the battery at the engine's power for seconds)",
    source: "thermostat (engine on/off) control with a power follower of a series hybrid: Ehsani, Gao, Emadi, \
             Modern Electric, Hybrid Electric, and Fuel Cell Vehicles, 2nd ed. (2010), section 8.2; the SOC band \
             with hysteresis keeps the battery charge-sustaining between soc.low and soc.high + 2 d",
};
const EQ_ENGINE: Equation = Equation {
    text: "w* = engine.speedMin + (engine.ratedSpeed - engine.speedMin) P / engine.ratedPower; \
           generator.torque.command = clamp(-P / w* + Kg e_w + I_w, -generator.torqueMax, generator.crankTorque), \
           e_w = w* - engine.shaft.speed, the PI as above (Kg = engine.inertia generator.bandwidth, Tg = 4 / \
           generator.bandwidth); engine.throttle = clamp(theta_ff + theta_trim, 0, 1), theta_ff = (P / w* + \
           dragCoulomb + dragViscous w*) / T_rated, T_rated = ratedPower / ratedSpeed, d(theta_trim)/dt = I_w / \
           (T_rated engine.trimTime) within the throttle's range and +/- 0.5 (conditional integration); off: \
           throttle 0, torque 0, I_w = theta_trim = 0",
    source: "the engine's normalized map is linear in throttle at rated speed (EngineSpeedOut's map: torque = \
             throttle * ratedPower / ratedSpeed at x = 1); speed control by the generator with the power's torque \
             as feedforward (Astrom and Hagglund (2006), section 5.3, feedforward); in steady state the speed \
             loop's integral I_w is the engine's torque beyond the feedforward's, which the slow trim (a cascade \
             separated in time scale, trimTime 2 s against the 10 rad/s loop) drives to zero, so the engine \
             delivers the commanded power; J dw/dt = T_engine + T_gen",
};
const EQ_PFN: Equation = Equation {
    text: "enabled = pfn.holdCharged or t < t_trigger + pfn.engagementTime; pfn.charging: off -> on when enabled and \
           pfn.soc < pfn.socStart, on -> off when pfn.soc >= pfn.socStop or not enabled; pfn.charge.current = \
           min(pfn.currentMax, pfn.powerMax pfn.chargeEfficiency / V_pfn, C V_rated (1 - sqrt(pfn.soc)) / \
           pfn.taperTime) while charging, else 0",
    source: "a linear capacitor q = C v, soc = (v / V_rated)^2 (PulseFormingNetwork); the taper is a proportional \
             law on the missing charge, q(n+1) - q_full = (1 - h / taperTime)(q(n) - q_full) with the current held: \
             no overshoot for steps h <= taperTime",
};

/// What the control laws give at one instant, before it is written out.
struct Commands {
    force_n: f64,
    motor_torque_n_m: f64,
    brake: f64,
    halted: bool,
    driver_integral_n: f64,
    driver_force_max_n: f64,
    driver_force_min_n: f64,
    engine_on: bool,
    engine_power_w: f64,
    engine_power_target_w: f64,
    generator_integral_n_m: f64,
    generator_feedforward_n_m: f64,
    throttle_trim: f64,
    pfn_charging: bool,
    pfn_current_a: f64,
    power_demand_w: f64,
    power_demand_average_w: f64,
    regen_acceptance: f64,
}

impl HybridController {
    /// The motor envelope at the motor speed of this vehicle speed (PmsmScalable's
    /// torque-speed envelope: constant torque, then constant power).
    #[inline]
    fn motor_torque_max_n_m(&self, vehicle_speed_m_s: f64) -> f64 {
        let w = self.reducer_ratio * vehicle_speed_m_s.abs() / self.sprocket_radius_m;
        if w <= self.motor_rated_speed_rad_s {
            self.motor_rated_torque_n_m
        } else {
            self.motor_rated_torque_n_m * self.motor_rated_speed_rad_s / w
        }
    }

    /// The sprocket force of both motors together at a motor torque.
    #[inline]
    fn force_of_motor_torque_n(&self, torque_n_m: f64) -> f64 {
        2.0 * self.reducer_ratio * torque_n_m / self.sprocket_radius_m
    }

    /// The driver's PI law at this speed and battery soc: its limits.
    #[inline]
    fn driver_law(&self, force_max_n: f64, force_min_n: f64) -> PiLaw {
        PiLaw {
            gain: self.driver_gain_n_s_m(),
            integral_time_s: self.driver_integral_time_s(),
            output_min: force_min_n,
            output_max: force_max_n,
        }
    }

    /// The speed loop's gain by pole placement on the mass alone: m s^2 +
    /// K s + K / Ti = m (s^2 + 2 zeta wn s + wn^2) gives K = 2 zeta wn m
    /// (Astrom and Hagglund (2006), section 6.4).
    #[inline]
    fn driver_gain_n_s_m(&self) -> f64 {
        2.0 * self.driver_damping * self.driver_natural_frequency_rad_s * self.vehicle_mass_kg
    }

    /// ... and Ti = K / (m wn^2) = 2 zeta / wn.
    #[inline]
    fn driver_integral_time_s(&self) -> f64 {
        2.0 * self.driver_damping / self.driver_natural_frequency_rad_s
    }

    /// The engine power command's rate limits, W/s: rising, falling.
    #[inline]
    fn engine_power_rates_w_s(&self) -> (f64, f64) {
        (
            self.engine_rated_power_w / self.engine_power_rise_time_s,
            self.engine_rated_power_w / self.engine_power_fall_time_s,
        )
    }

    /// The regenerative braking force available at this speed, soc and
    /// sampled bus voltage.
    #[inline]
    fn regen_force_max_n(&self, vehicle_speed_m_s: f64, battery_soc: f64, force_max_n: f64, acceptance: f64) -> f64 {
        if battery_soc > self.battery_soc_max {
            return 0.0;
        }
        let force_max_n = force_max_n * acceptance;
        let fade = if self.regen_speed_min_m_s > 0.0 {
            (vehicle_speed_m_s.abs() / self.regen_speed_min_m_s).min(1.0)
        } else {
            1.0
        };
        force_max_n * fade
    }

    /// The generator's PI law around a feedforward torque: the PI's share of the limits.
    #[inline]
    fn generator_law(&self, feedforward_n_m: f64) -> PiLaw {
        PiLaw {
            gain: self.engine_inertia_kg_m2 * self.generator_bandwidth_rad_s,
            integral_time_s: 4.0 / self.generator_bandwidth_rad_s,
            output_min: -self.generator_torque_max_n_m - feedforward_n_m,
            output_max: self.generator_crank_torque_n_m - feedforward_n_m,
        }
    }

    /// The engine speed command for a power command (the operating line).
    #[inline]
    fn engine_speed_command_rad_s(&self, power_w: f64) -> f64 {
        let fraction = (power_w / self.engine_rated_power_w).clamp(0.0, 1.0);
        self.engine_speed_min_rad_s + (self.engine_rated_speed_rad_s - self.engine_speed_min_rad_s) * fraction
    }

    /// The engine's rated torque, ratedPower / ratedSpeed.
    #[inline]
    fn engine_rated_torque_n_m(&self) -> f64 {
        self.engine_rated_power_w / self.engine_rated_speed_rad_s
    }

    /// The throttle for a power on the speed line if the engine's
    /// normalized torque were the throttle (exact at rated speed in
    /// EngineSpeedOut's map): (P / w* + drag(w*)) / ratedTorque.
    #[inline]
    fn throttle_feedforward(&self, power_w: f64) -> f64 {
        let speed_rad_s = self.engine_speed_command_rad_s(power_w);
        let drag_n_m = self.engine_drag_coulomb_n_m + self.engine_drag_viscous_n_m_s_rad * speed_rad_s;
        ((power_w / speed_rad_s + drag_n_m) / self.engine_rated_torque_n_m()).clamp(0.0, 1.0)
    }

    /// The trim's range: the throttle within 0..1, the trim within +/- 0.5.
    #[inline]
    fn trim_bounds(feedforward: f64) -> (f64, f64) {
        ((-feedforward).max(-0.5), (1.0 - feedforward).min(0.5))
    }

    /// The charging power the energy manager adds to the demand at this soc.
    #[inline]
    fn charge_power_w(&self, battery_soc: f64) -> f64 {
        let d = 0.25 * (self.soc_high - self.soc_low);
        self.power_charge_w * ((self.soc_high + d - battery_soc) / d).clamp(-1.0, 1.0)
    }

    /// The PFN voltage at its soc: soc = (v / V_rated)^2.
    #[inline]
    fn pfn_voltage_v(&self) -> f64 {
        self.pfn_voltage_rated_v * self.pfn_soc.max(0.0).sqrt()
    }

    /// Every command at `time`: the states of the last communication point
    /// advanced to `time` with what was held there, then the switching
    /// logic and the control laws at the inputs set now.
    #[inline]
    fn commands(&self, time: f64) -> Commands {
        let elapsed_s = if self.step_started { (time - self.step_time_start_s).max(0.0) } else { 0.0 };

        // --- the states advanced over the step with the held inputs (crate::pi, exact)
        let held_driver = self.driver_law(self.driver_force_max_held_n, self.driver_force_min_held_n);
        let mut driver_integral_n = if self.halted_held {
            0.0
        } else {
            held_driver.advance(self.driver_integral_n, self.driver_error_held_m_s, elapsed_s)
        };
        let mut throttle_trim = if self.engine_on_held {
            // The generator loop's integral is the torque the engine gives
            // beyond the feedforward's (negative: too much): the trim
            // integrates it away, slowly, within the throttle's range.
            let feedforward = self.throttle_feedforward(self.engine_power_start_w);
            let rate = self.generator_integral_n_m / (self.engine_rated_torque_n_m() * self.engine_trim_time_s);
            let (low, high) = Self::trim_bounds(feedforward);
            integrate_within(self.engine_throttle_trim, rate, elapsed_s, low, high)
        } else {
            0.0
        };
        let (mut engine_power_w, mut generator_integral_n_m) = if self.engine_on_held {
            let law = self.generator_law(self.generator_feedforward_held_n_m);
            let (rise_w_s, fall_w_s) = self.engine_power_rates_w_s();
            (
                rate_limited(self.engine_power_start_w, self.engine_power_target_held_w, rise_w_s, fall_w_s, elapsed_s),
                law.advance(self.generator_integral_n_m, self.generator_error_held_rad_s, elapsed_s),
            )
        } else {
            (0.0, 0.0)
        };

        // --- the driver at the inputs now
        let v = self.vehicle_speed_m_s;
        let error_m_s = self.speed_reference_m_s - v;
        let force_max_n = self.force_of_motor_torque_n(self.motor_torque_max_n_m(v));
        // The battery's charge acceptance: an integral law on the bus
        // voltage sampled at the last communication point (so that no
        // output feeds through from the battery's voltage and no algebraic
        // loop closes through it), within 0..1; a proportional cut on a
        // sampled voltage would oscillate against a stiff battery.
        let regen_acceptance = integrate_within(
            self.regen_acceptance,
            (self.bus_voltage_max_v - self.bus_voltage_held_v) / (self.bus_voltage_band_v * self.regen_cutback_time_s),
            elapsed_s,
            0.0,
            1.0,
        );
        let regen_n = self.regen_force_max_n(v, self.battery_soc, force_max_n, regen_acceptance);
        let force_min_n =
            -(regen_n + self.brake_force_max_n).min(self.vehicle_mass_kg * self.driver_deceleration_max_m_s2);
        let halted = self.speed_reference_m_s <= self.halt_speed_m_s && v.abs() <= self.halt_speed_m_s;
        let (force_n, motor_force_n, brake) = if halted {
            driver_integral_n = 0.0;
            (0.0, 0.0, 1.0)
        } else {
            let force_n = self.driver_law(force_max_n, force_min_n).output(driver_integral_n, error_m_s);
            if force_n >= 0.0 {
                (force_n, force_n, 0.0)
            } else {
                let motor_force_n = force_n.max(-regen_n);
                let brake = if self.brake_force_max_n > 0.0 {
                    ((motor_force_n - force_n) / self.brake_force_max_n).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                (force_n, motor_force_n, brake)
            }
        };
        let motor_torque_n_m = motor_force_n * self.sprocket_radius_m / (2.0 * self.reducer_ratio);

        // --- PFN charging
        let enabled = self.pfn_hold_charged || self.weapon_trigger || time < self.pfn_engagement_end_s;
        let pfn_charging = enabled
            && if self.pfn_charging_held {
                self.pfn_soc < self.pfn_soc_stop
            } else {
                self.pfn_soc < self.pfn_soc_start
            };
        let pfn_current_a = if pfn_charging { self.pfn_current_a() } else { 0.0 };

        // --- the power demand and the engine's on/off state
        let traction_w = motor_force_n * v;
        let traction_bus_w =
            if traction_w >= 0.0 { traction_w / self.drive_efficiency } else { traction_w * self.drive_efficiency };
        let pfn_bus_w = self.pfn_voltage_v() * pfn_current_a / self.pfn_charge_efficiency;
        let demand_w = traction_bus_w + pfn_bus_w;
        // The demand's first-order average, exact for the demand held over
        // the step (the zero-order-hold solution of tau dy/dt = u - y).
        let decayed = -(-elapsed_s / self.power_averaging_time_s).exp_m1();
        let average_w = self.power_demand_average_start_w
            + (self.power_demand_held_w - self.power_demand_average_start_w) * decayed;
        let engine_on = if self.engine_on_held {
            !(self.battery_soc > self.soc_high && average_w < self.power_engine_off_w)
        } else {
            self.battery_soc < self.soc_low || average_w > self.power_engine_on_w
        };
        let cranking = self.engine_shaft_speed_rad_s < 0.9 * self.engine_speed_min_rad_s;
        let engine_power_target_w = if engine_on && !cranking {
            // The average when the demand rises (load leveling), the demand
            // itself when it falls below the average (a load that stops, or
            // regeneration, is shed at once instead of charging the battery
            // on top of the engine's power).
            let followed_w = average_w.min(demand_w.max(0.0));
            (followed_w + self.charge_power_w(self.battery_soc)).clamp(0.0, self.engine_rated_power_w)
        } else {
            0.0
        };
        if !engine_on {
            engine_power_w = 0.0;
            generator_integral_n_m = 0.0;
            throttle_trim = 0.0;
        }
        let speed_command_rad_s = self.engine_speed_command_rad_s(engine_power_w);
        let generator_feedforward_n_m = if engine_on { -engine_power_w / speed_command_rad_s } else { 0.0 };

        Commands {
            force_n,
            motor_torque_n_m,
            brake,
            halted,
            driver_integral_n,
            driver_force_max_n: force_max_n,
            driver_force_min_n: force_min_n,
            engine_on,
            engine_power_w,
            engine_power_target_w,
            generator_integral_n_m,
            generator_feedforward_n_m,
            throttle_trim,
            pfn_charging,
            pfn_current_a,
            power_demand_w: demand_w,
            power_demand_average_w: average_w,
            regen_acceptance,
        }
    }

    /// The PFN charging current while charging: the bound, the charger's
    /// power and the taper to full.
    #[inline]
    fn pfn_current_a(&self) -> f64 {
        let voltage_v = self.pfn_voltage_v();
        let power_bound_a =
            if voltage_v > 0.0 { self.pfn_power_max_w * self.pfn_charge_efficiency / voltage_v } else { f64::INFINITY };
        let missing_charge_c = self.pfn_capacitance_f * (self.pfn_voltage_rated_v - voltage_v);
        let taper_a = missing_charge_c / self.pfn_taper_time_s;
        self.pfn_current_max_a.min(power_bound_a).min(taper_a).max(0.0)
    }

    /// Writes the outputs of `c` at the inputs now.
    #[inline]
    fn write(&mut self, c: &Commands) {
        self.speed_error_m_s = self.speed_reference_m_s - self.vehicle_speed_m_s;
        self.force_command_n = c.force_n;
        self.motor_left_torque_command_n_m = c.motor_torque_n_m;
        self.motor_right_torque_command_n_m = c.motor_torque_n_m;
        self.brake_command = c.brake;
        self.halted = c.halted;
        self.engine_on = c.engine_on;
        self.engine_power_command_w = c.engine_power_w;
        let speed_command_rad_s = self.engine_speed_command_rad_s(c.engine_power_w);
        self.engine_speed_command_rad_s = speed_command_rad_s;
        if c.engine_on {
            self.engine_throttle = (self.throttle_feedforward(c.engine_power_w) + c.throttle_trim).clamp(0.0, 1.0);
            let error_rad_s = speed_command_rad_s - self.engine_shaft_speed_rad_s;
            let pi_n_m = self.generator_law(c.generator_feedforward_n_m).output(c.generator_integral_n_m, error_rad_s);
            self.generator_torque_command_n_m = c.generator_feedforward_n_m + pi_n_m;
        } else {
            self.engine_throttle = 0.0;
            self.generator_torque_command_n_m = 0.0;
        }
        self.pfn_charging = c.pfn_charging;
        self.pfn_charge_current_a = c.pfn_current_a;
        self.power_demand_w = c.power_demand_w;
        self.power_demand_average_w = c.power_demand_average_w;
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
        default_data: "Notional ~20 t series-hybrid tracked vehicle (shared/blocks.md): two 150 kW traction motors \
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
        Self::check_positive(
            "driver.naturalFrequency",
            self.driver_natural_frequency_rad_s,
            "must be > 0 (Ti = 2 damping / naturalFrequency)",
        )?;
        Self::check_positive("driver.damping", self.driver_damping, "must be > 0 (Ti = 2 damping / naturalFrequency)")?;
        Self::check_positive(
            "engine.powerRiseTime",
            self.engine_power_rise_time_s,
            "must be > 0 (the rate limit is ratedPower / powerRiseTime)",
        )?;
        Self::check_positive(
            "engine.powerFallTime",
            self.engine_power_fall_time_s,
            "must be > 0 (the rate limit is ratedPower / powerFallTime)",
        )?;
        Self::check_positive(
            "reducer.ratio",
            self.reducer_ratio,
            "must be > 0 (motor speed = ratio * sprocket speed)",
        )?;
        Self::check_positive("sprocketRadius", self.sprocket_radius_m, "must be > 0 (force = torque / radius)")?;
        Self::check_positive("motor.ratedSpeed", self.motor_rated_speed_rad_s, "must be > 0 (the envelope's corner)")?;
        Self::check_positive(
            "drive.efficiency",
            self.drive_efficiency,
            "must be > 0 (the power demand divides by it)",
        )?;
        Self::check_positive(
            "engine.ratedPower",
            self.engine_rated_power_w,
            "must be > 0 (the throttle divides by the rated torque)",
        )?;
        Self::check_positive(
            "engine.ratedSpeed",
            self.engine_rated_speed_rad_s,
            "must be > 0 (the rated torque is ratedPower / ratedSpeed)",
        )?;
        Self::check_positive(
            "engine.speedMin",
            self.engine_speed_min_rad_s,
            "must be > 0 (the generator feedforward divides by the speed command)",
        )?;
        Self::check_positive(
            "bus.voltageBand",
            self.bus_voltage_band_v,
            "must be > 0 (the cutback's rate divides by it)",
        )?;
        Self::check_positive(
            "regen.cutbackTime",
            self.regen_cutback_time_s,
            "must be > 0 (the cutback's rate divides by it)",
        )?;
        Self::check_positive(
            "power.averagingTime",
            self.power_averaging_time_s,
            "must be > 0 (the average's time constant)",
        )?;
        Self::check_positive(
            "engine.trimTime",
            self.engine_trim_time_s,
            "must be > 0 (the trim's rate divides by it)",
        )?;
        Self::check_positive(
            "generator.bandwidth",
            self.generator_bandwidth_rad_s,
            "must be > 0 (Tg = 4 / bandwidth)",
        )?;
        Self::check_positive("pfn.capacitance", self.pfn_capacitance_f, "must be > 0 (q = C v)")?;
        Self::check_positive("pfn.voltageRated", self.pfn_voltage_rated_v, "must be > 0 (soc = (v / voltageRated)^2)")?;
        Self::check_positive(
            "pfn.chargeEfficiency",
            self.pfn_charge_efficiency,
            "must be > 0 (the charger's bus power divides by it)",
        )?;
        Self::check_positive("pfn.taperTime", self.pfn_taper_time_s, "must be > 0 (the taper current divides by it)")?;
        if self.soc_low >= self.soc_high {
            return Err(BlockError::InvalidParameter {
                name: "soc.low",
                value: self.soc_low,
                reason: "must be below soc.high (the energy manager's hysteresis band)",
            });
        }
        if self.power_engine_off_w > self.power_engine_on_w {
            return Err(BlockError::InvalidParameter {
                name: "power.engineOff",
                value: self.power_engine_off_w,
                reason: "must not exceed power.engineOn (the hysteresis on the power demand)",
            });
        }
        if self.pfn_soc_start > self.pfn_soc_stop {
            return Err(BlockError::InvalidParameter {
                name: "pfn.socStart",
                value: self.pfn_soc_start,
                reason: "must not exceed pfn.socStop (the charging hysteresis)",
            });
        }
        if self.engine_speed_min_rad_s > self.engine_rated_speed_rad_s {
            return Err(BlockError::InvalidParameter {
                name: "engine.speedMin",
                value: self.engine_speed_min_rad_s,
                reason: "must not exceed engine.ratedSpeed (the speed line rises with the power)",
            });
        }
        Ok(())
    }

    fn initialize(&mut self, _: &()) {
        self.step_started = false;
        self.step_time_start_s = 0.0;
        self.driver_integral_n = 0.0;
        self.driver_error_held_m_s = 0.0;
        self.halted_held = false;
        self.engine_on_held = false;
        self.engine_power_start_w = 0.0;
        self.engine_power_target_held_w = 0.0;
        self.generator_integral_n_m = 0.0;
        self.generator_error_held_rad_s = 0.0;
        self.generator_feedforward_held_n_m = 0.0;
        self.engine_throttle_trim = 0.0;
        self.power_demand_average_start_w = 0.0;
        self.power_demand_held_w = 0.0;
        self.pfn_charging_held = false;
        self.pfn_engagement_end_s = f64::MIN;
        self.bus_voltage_held_v = self.bus_voltage_v;
        self.regen_acceptance = 1.0;
        let c = self.commands(0.0);
        self.driver_force_max_held_n = c.driver_force_max_n;
        self.driver_force_min_held_n = c.driver_force_min_n;
        self.write(&c);
    }

    fn discrete_update(&mut self, time: f64, _: &(), _log: &mut dyn fmu_runtime::Log) -> Result<(), BlockError> {
        // A weapon event opens the engagement window for the charger.
        if self.weapon_trigger {
            self.pfn_engagement_end_s = time + self.pfn_engagement_time_s;
        }
        let c = self.commands(time);
        // Commit the states at this point and hold what the step needs.
        self.step_started = true;
        self.step_time_start_s = time;
        self.bus_voltage_held_v = self.bus_voltage_v;
        self.regen_acceptance = c.regen_acceptance;
        self.driver_integral_n = c.driver_integral_n;
        self.driver_error_held_m_s = self.speed_reference_m_s - self.vehicle_speed_m_s;
        self.driver_force_max_held_n = c.driver_force_max_n;
        self.driver_force_min_held_n = c.driver_force_min_n;
        self.halted_held = c.halted;
        self.engine_on_held = c.engine_on;
        self.engine_power_start_w = c.engine_power_w;
        self.engine_power_target_held_w = c.engine_power_target_w;
        self.generator_integral_n_m = c.generator_integral_n_m;
        self.generator_error_held_rad_s =
            self.engine_speed_command_rad_s(c.engine_power_w) - self.engine_shaft_speed_rad_s;
        self.generator_feedforward_held_n_m = c.generator_feedforward_n_m;
        self.engine_throttle_trim = c.throttle_trim;
        self.power_demand_average_start_w = c.power_demand_average_w;
        self.power_demand_held_w = c.power_demand_w;
        self.pfn_charging_held = c.pfn_charging;
        Ok(())
    }

    fn outputs(&mut self, time: f64, _: &()) {
        let c = self.commands(time);
        self.write(&c);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{Harness, assert_close};

    type C = Harness<HybridController>;

    const K: f64 = DRIVER_GAIN_N_S_M;
    const TI: f64 = DRIVER_INTEGRAL_TIME_S;
    const M: f64 = VEHICLE_MASS_KG;
    const G: f64 = REDUCER_RATIO;
    const R: f64 = SPROCKET_RADIUS_M;
    const H: f64 = 0.01;

    /// A controller with the PFN full and the battery in the band (engine off).
    fn quiet(more: &[(&str, f64)]) -> C {
        let mut setup = vec![("pfn.soc", 1.0), ("battery.soc", 0.7)];
        setup.extend_from_slice(more);
        C::init(&setup)
    }

    /// The sprocket force the commands apply: both motors through the
    /// reducers, and the brake against the motion.
    fn applied_force_n(c: &mut C, v: f64) -> f64 {
        let motors = (c.get("motorLeft.torque.command") + c.get("motorRight.torque.command")) * G / R;
        motors - c.get("brake.command") * BRAKE_FORCE_MAX_N * v.signum()
    }

    /// Both motors' envelope at the sprockets at this speed, written
    /// independently of the block's.
    fn motor_force_max_n(v: f64) -> f64 {
        let w = G * v.abs() / R;
        let torque = if w <= MOTOR_RATED_SPEED_RAD_S { MOTOR_RATED_TORQUE_N_M } else { 150.0e3 / w };
        2.0 * G * torque / R
    }

    /// The controller closed around a mass m dv/dt = F - resistance, the
    /// force held over each step (the master's zero-order hold), v exact
    /// for it. Returns the speed after each step.
    fn closed_loop(c: &mut C, v0: f64, reference: f64, resistance_n: f64, steps: usize) -> Vec<f64> {
        let mut v = v0;
        let mut speeds = Vec::with_capacity(steps);
        c.set("speed.reference", reference);
        for _ in 0..steps {
            c.set("vehicle.speed", v);
            let f = applied_force_n(c, v);
            c.step(H);
            v += (f - resistance_n) * H / M;
            speeds.push(v);
        }
        speeds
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
    fn pi_step_response_is_k_e_times_one_plus_t_over_ti_for_any_step_size() {
        // Open loop, unsaturated: the speed held at 5 m/s, the reference 0.1 m/s above.
        let e = 0.1;
        for h in [0.01, 0.05, 0.25] {
            let mut c = quiet(&[("vehicle.speed", 5.0), ("speed.reference", 5.0 + e)]);
            assert_close(c.get("force.command"), K * e, 1e-12);
            let steps = (5.0 / h) as usize;
            for n in 1..=steps {
                c.step(h);
                let t = n as f64 * h;
                // The closed form of the PI's step response (Astrom and Hagglund, section 3.2).
                assert_close(c.get("force.command"), K * e * (1.0 + t / TI), 1e-12);
            }
            // Motor torques: the force through the reducers, shared by the two sides.
            let f = K * e * (1.0 + 5.0 / TI);
            assert_close(c.get("motorLeft.torque.command"), f * R / (2.0 * G), 1e-12);
            assert_eq!(c.get("motorLeft.torque.command"), c.get("motorRight.torque.command"));
            assert_eq!(c.get("brake.command"), 0.0);
        }
    }

    #[test]
    fn pi_closed_around_the_mass_follows_its_closed_form_to_order_h() {
        // Unsaturated (K r = 20 kN < 31.8 kN): m s^2 + K s + K/Ti with the
        // defaults has a double pole at -wn, and the step response is
        // v(t) = r (1 - (1 - wn t) e^(-wn t)) (overshoot e^-2 = 13.5 % at t = 2 / wn).
        let r = 0.5;
        let mut c = quiet(&[("speed.reference", 0.0), ("vehicle.speed", 0.0)]);
        let speeds = closed_loop(&mut c, 0.0, r, 0.0, 1000);
        let wn = DRIVER_NATURAL_FREQUENCY_RAD_S;
        let mut worst: f64 = 0.0;
        for (n, &v) in speeds.iter().enumerate() {
            let t = (n + 1) as f64 * H;
            let exact = r * (1.0 - (1.0 - wn * t) * (-wn * t).exp());
            worst = worst.max((v - exact).abs());
        }
        // The sampled loop (force held, speed seen at each point) departs
        // from the continuous one by O(h): here below 1 % of r at h = 10 ms.
        assert!(worst < 0.01 * r, "worst deviation {worst} m/s");
        let peak = speeds.iter().cloned().fold(0.0, f64::max);
        assert!((peak / r - (1.0 + (-2.0f64).exp())).abs() < 0.01, "peak {peak}");
    }

    #[test]
    fn anti_windup_holds_the_integral_while_saturated_and_recovers_without_overshoot() {
        // A 10 m/s step from rest against 8 kN of resistance: K e = 400 kN,
        // far beyond the motors' 31.8 kN, so the output saturates for
        // seconds. A naive integral would reach K/Ti int e dt of some
        // hundreds of kN and overshoot by metres per second.
        let r = 10.0;
        let resistance = 8.0e3;
        let mut c = quiet(&[("speed.reference", 0.0), ("vehicle.speed", 0.0)]);
        let mut v: f64 = 0.0;
        c.set("speed.reference", r);
        let mut saturated_steps = 0;
        let mut peak: f64 = 0.0;
        for _ in 0..6000 {
            c.set("vehicle.speed", v);
            let f = applied_force_n(&mut c, v);
            let limit = motor_force_max_n(v);
            if c.get("force.command") >= limit {
                saturated_steps += 1;
                // Conditional integration: the integral never grows past u_max - K e.
                assert!(c.get("driver.integral") <= limit - K * (r - v) + 1e-9 || c.get("driver.integral") <= 0.0);
            }
            c.step(H);
            v += (f - resistance) * H / M;
            peak = peak.max(v);
        }
        assert!(saturated_steps > 300, "saturated for {saturated_steps} steps only");
        // Stated bound: the overshoot stays below 2 % of the step.
        assert!(peak < r * 1.02, "peak {peak} m/s for a {r} m/s step");
        assert!((v - r).abs() < 1e-3, "settled at {v}");
        // The integral holds the resistance at the end.
        assert_close(c.get("driver.integral"), resistance, 1e-3);

        // The same loop with the integral left to wind up (no anti-windup), for contrast.
        let (mut v2, mut integral, mut peak2) = (0.0f64, 0.0f64, 0.0f64);
        for _ in 0..6000 {
            let limit = motor_force_max_n(v2);
            let f = (K * (r - v2) + integral).clamp(-limit - BRAKE_FORCE_MAX_N, limit);
            integral += K / TI * (r - v2) * H;
            v2 += (f - resistance) * H / M;
            peak2 = peak2.max(v2);
        }
        assert!(peak2 > r * 1.1, "the windup run peaks at {peak2}: the contrast is real");
    }

    #[test]
    fn at_a_halt_the_brake_holds_and_the_integral_is_reset() {
        // 0.5 m/s of error: 20 kN, inside the motors' 31.8 kN, so the integral grows.
        let mut c = quiet(&[("speed.reference", 2.5), ("vehicle.speed", 2.0)]);
        c.run(1.0, H);
        assert!(c.get("driver.integral") > 0.0);
        c.set("speed.reference", 0.0);
        c.set("vehicle.speed", 0.05);
        assert!(c.get_bool("halted"));
        assert_eq!(c.get("brake.command"), 1.0);
        assert_eq!(c.get("motorLeft.torque.command"), 0.0);
        c.step(H);
        assert_eq!(c.get("driver.integral"), 0.0);
        // Braking from speed (1 m/s, reference 0: 40 kN asked, inside the
        // 50 kN of driver.decelerationMax): regeneration first, the brake for the rest.
        c.set("vehicle.speed", 1.0);
        let f = c.get("force.command");
        assert_close(f, -K * 1.0, 1e-12);
        let regen = 2.0 * G * MOTOR_RATED_TORQUE_N_M / R;
        assert_close(c.get("motorLeft.torque.command"), -regen * R / (2.0 * G), 1e-12);
        assert_close(c.get("brake.command"), (K * 1.0 - regen) / BRAKE_FORCE_MAX_N, 1e-12);
        // Below regen.speedMin regeneration fades linearly.
        c.set("vehicle.speed", 0.5);
        assert_close(c.get("motorLeft.torque.command"), -0.5 * regen * R / (2.0 * G), 1e-12);
        // Battery above socMax: no regeneration, all on the brake.
        c.set("vehicle.speed", 1.0);
        c.set("battery.soc", 0.95);
        assert_eq!(c.get("motorLeft.torque.command"), 0.0);
        assert_close(c.get("brake.command"), K * 1.0 / BRAKE_FORCE_MAX_N, 1e-12);
        // The bus above its ceiling: regeneration cut back from the next step
        // on, at (V - 690 V) / (20 V * 0.1 s) per second, and restored below it.
        c.set("battery.soc", 0.7);
        c.set("bus.voltage", 700.0);
        assert_close(c.get("motorLeft.torque.command"), -regen * R / (2.0 * G), 1e-12);
        c.step(H);
        assert_close(c.get("regen.acceptance"), 1.0, 1e-15);
        assert_close(c.get("motorLeft.torque.command"), -(1.0 - 5.0 * H) * regen * R / (2.0 * G), 1e-12);
        c.run(0.5, H);
        assert_eq!(c.get("motorLeft.torque.command"), 0.0);
        assert_close(c.get("brake.command"), -c.get("force.command") / BRAKE_FORCE_MAX_N, 1e-12);
        c.set("bus.voltage", 600.0);
        c.run(0.5, H);
        assert_close(c.get("motorLeft.torque.command"), -regen * R / (2.0 * G), 1e-12);
        // Asked for more than the deceleration limit: saturated at mass * decelerationMax.
        c.set("battery.soc", 0.7);
        c.set("vehicle.speed", 5.0);
        assert_close(c.get("force.command"), -M * 2.5, 1e-12);
        assert_close(c.get("brake.command"), (M * 2.5 - regen) / BRAKE_FORCE_MAX_N, 1e-12);
        // And with the limit raised, at regeneration and brake together.
        let mut c = quiet(&[("speed.reference", 0.0), ("vehicle.speed", 5.0), ("driver.decelerationMax", 100.0)]);
        assert_close(c.get("force.command"), -(regen + BRAKE_FORCE_MAX_N), 1e-12);
        assert_close(c.get("brake.command"), 1.0, 1e-15);
    }

    #[test]
    fn energy_manager_switches_on_the_soc_band_with_hysteresis() {
        // At rest, PFN full: the demand is 0.
        let mut c = quiet(&[("battery.soc", 0.65), ("engine.shaft.speed", ENGINE_SPEED_MIN_RAD_S)]);
        assert!(!c.get_bool("engine.on"));
        for (soc, on) in [
            (0.61, false),
            (0.59, true),
            (0.65, true),
            (0.749, true),
            (0.751, false),
            (0.7, false),
            (0.601, false),
            (0.599, true),
        ] {
            c.set("battery.soc", soc);
            assert_eq!(c.get_bool("engine.on"), on, "soc {soc}");
            c.step(H);
            assert_eq!(c.get_bool("engine.on"), on, "soc {soc}, after the step");
        }
    }

    #[test]
    fn energy_manager_switches_on_the_average_power_demand_with_hysteresis() {
        let tau = 30.0;
        let mut c = quiet(&[("battery.soc", 0.8), ("engine.shaft.speed", ENGINE_SPEED_MIN_RAD_S)]);
        // At 5 m/s with 1 m/s of error the drive saturates at the motors'
        // 31.8 kN (the integral held at 0): a constant demand F v / 0.9.
        c.set("vehicle.speed", 5.0);
        c.set("speed.reference", 6.0);
        let demand = motor_force_max_n(5.0) * 5.0 / 0.9;
        assert_close(c.get("power.demand"), demand, 1e-12);
        assert!(!c.get_bool("engine.on"), "a burst alone does not start the engine");
        // The average P (1 - e^(-t/tau)) crosses power.engineOn at t_on = -tau ln(1 - P_on / P).
        let t_on = -tau * (1.0 - 100.0e3 / demand).ln();
        c.run_to((t_on / H).floor() * H, H);
        assert_close(c.get("power.demandAverage"), demand * -(-c.instance.time() / tau).exp_m1(), 1e-12);
        assert!(!c.get_bool("engine.on"), "off just before t_on = {t_on}");
        c.step(H);
        assert!(c.get_bool("engine.on"), "on just after t_on = {t_on}");
        // The demand stops (the error closed): on while the average is above power.engineOff.
        c.set("speed.reference", 5.0);
        assert_eq!(c.get("power.demand"), 0.0);
        let a0 = c.get("power.demandAverage");
        let t_off = tau * (a0 / 40.0e3).ln();
        let t0 = c.instance.time();
        c.run_to(t0 + (t_off / H).floor() * H, H);
        assert!(c.get_bool("engine.on"), "on just before t_off = {t_off}");
        c.step(H);
        assert!(!c.get_bool("engine.on"), "off just after t_off = {t_off} (soc above soc.high)");
    }

    #[test]
    fn the_engine_is_cranked_then_loaded_at_the_rate_limit_on_its_speed_line() {
        let w_min = ENGINE_SPEED_MIN_RAD_S;
        let t_rated = ENGINE_RATED_POWER_W / ENGINE_RATED_SPEED_RAD_S;
        // The demand's average made instantaneous (tau = 0.1 ms) for the PFN's burst below.
        let mut c = quiet(&[("battery.soc", 0.55), ("engine.shaft.speed", 0.0), ("power.averagingTime", 1.0e-4)]);
        // At rest: cranked by the generator at its motoring limit, no power asked.
        assert!(c.get_bool("engine.on"));
        assert_eq!(c.get("generator.torque.command"), 300.0);
        assert_eq!(c.get("engine.power.command"), 0.0);
        c.step(H);
        assert_eq!(c.get("engine.power.command"), 0.0, "no power while cranking");
        // Up to speed: from this point on the power rises at 100 kW/s
        // towards the demand (0) plus the charging power at soc 0.55 (60 kW).
        c.set("engine.shaft.speed", w_min);
        c.step(H);
        assert_close(c.get("engine.power.command"), 1.0e3, 1e-9);
        for n in 2..=150 {
            let w_cmd = c.get("engine.speed.command");
            // The engine held on its speed line (the speed the generator holds).
            c.set("engine.shaft.speed", w_cmd);
            c.step(H);
            let p = (100.0e3 * n as f64 * H).min(60.0e3);
            assert_close(c.get("engine.power.command"), p, 1e-9);
        }
        let p = 60.0e3;
        let w_cmd = w_min + (ENGINE_RATED_SPEED_RAD_S - w_min) * p / ENGINE_RATED_POWER_W;
        assert_close(c.get("engine.speed.command"), w_cmd, 1e-12);
        assert_close(c.get("engine.throttle"), (p / w_cmd + 40.0 + 0.25 * w_cmd) / t_rated, 1e-12);
        // The generator brakes with the power's torque plus the speed loop's correction.
        let error = w_cmd - c.get("engine.shaft.speed");
        let torque = c.get("generator.torque.command");
        assert!((torque + p / w_cmd).abs() < 25.0 * error.abs() + 50.0, "{torque}");
        // A slow engine: the speed loop eases the braking.
        c.set("engine.shaft.speed", w_cmd - 10.0);
        assert!(c.get("generator.torque.command") > torque);
        // The PFN asks for 400 kW: the power rises to the rated 300 kW at
        // 100 kW/s; when the PFN is full it falls back to 60 kW at 600 kW/s.
        c.set("engine.shaft.speed", w_cmd);
        c.set("pfn.soc", 0.5);
        c.run(3.0, H);
        assert_close(c.get("engine.power.command"), 300.0e3, 1e-9);
        c.set("pfn.soc", 1.0);
        for n in 1..=60 {
            c.step(H);
            assert_close(c.get("engine.power.command"), (300.0e3 - 600.0e3 * n as f64 * H).max(60.0e3), 1e-9);
        }
        // Off: everything to 0.
        c.set("battery.soc", 0.8);
        c.step(H);
        assert!(!c.get_bool("engine.on"));
        assert_eq!(c.get("engine.throttle"), 0.0);
        assert_eq!(c.get("generator.torque.command"), 0.0);
        assert_eq!(c.get("engine.power.command"), 0.0);
    }

    #[test]
    fn pfn_charging_starts_below_soc_start_and_stops_at_soc_stop() {
        let mut c = quiet(&[("pfn.soc", 0.97)]);
        assert!(!c.get_bool("pfn.charging"), "0.97 is inside the hysteresis band, not charging from the start");
        assert_eq!(c.get("pfn.charge.current"), 0.0);
        // After a shot: empty, full current.
        c.set("pfn.soc", 0.0);
        assert!(c.get_bool("pfn.charging"));
        assert_eq!(c.get("pfn.charge.current"), 100.0);
        c.step(H);
        // Half charged: the charger's power bound, 400 kW * 0.95 / (10 kV sqrt(0.5)).
        c.set("pfn.soc", 0.5);
        assert_close(c.get("pfn.charge.current"), 400.0e3 * 0.95 / (10.0e3 * 0.5f64.sqrt()), 1e-12);
        assert_close(c.get("power.demand"), 400.0e3, 1e-12);
        c.step(H);
        // Near full: the taper, C (V_rated - V) / taperTime.
        c.set("pfn.soc", 0.98);
        assert!(c.get_bool("pfn.charging"), "charging goes on above socStart until socStop");
        assert_close(c.get("pfn.charge.current"), 0.04 * 10.0e3 * (1.0 - 0.98f64.sqrt()) / 0.2, 1e-12);
        c.step(H);
        c.set("pfn.soc", 0.995);
        assert!(!c.get_bool("pfn.charging"));
        assert_eq!(c.get("pfn.charge.current"), 0.0);
        c.step(H);
        c.set("pfn.soc", 0.96);
        assert!(!c.get_bool("pfn.charging"), "stopped: restarts only below socStart");
        c.step(H);
        c.set("pfn.soc", 0.94);
        assert!(c.get_bool("pfn.charging"));
    }

    #[test]
    fn the_taper_charges_a_capacitor_to_full_without_overshoot() {
        // The controller closed around a linear capacitor, the current held over each step.
        let (cap, v_rated, eta) = (PFN_CAPACITANCE_F, PFN_VOLTAGE_RATED_V, PFN_CHARGE_EFFICIENCY);
        let mut c = quiet(&[("pfn.soc", 0.0)]);
        let mut q = 0.0;
        let mut t = 0.0;
        let mut peak_power: f64 = 0.0;
        while t < 20.0 {
            let v = q / cap;
            c.set("pfn.soc", (v / v_rated).powi(2));
            let i = c.get("pfn.charge.current");
            peak_power = peak_power.max(v * i / eta);
            c.step(H);
            q += i * H;
            t += H;
            assert!(q <= cap * v_rated * (1.0 + 1e-12), "overshoot at t = {t}");
            if !c.get_bool("pfn.charging") && t > 1.0 {
                break;
            }
        }
        let soc = (q / (cap * v_rated)).powi(2);
        assert!((0.995..=1.0).contains(&soc), "stopped at soc {soc}");
        // 2 MJ at <= 400 kW through 0.95: in about 6 s, in time for a shot every 8 s.
        assert!(t < 7.0, "charged in {t} s");
        assert!(peak_power <= 400.0e3 * (1.0 + 0.02), "peak bus power {peak_power}");
    }

    #[test]
    fn without_hold_charged_the_pfn_is_charged_only_after_a_weapon_trigger() {
        let mut c = C::init_with(&[
            ("pfn.holdCharged", fmu_runtime::testing::Value::Boolean(false)),
            ("pfn.soc", fmu_runtime::testing::Value::Real(0.0)),
            ("battery.soc", fmu_runtime::testing::Value::Real(0.7)),
        ]);
        assert!(!c.get_bool("pfn.charging"));
        c.run(1.0, H);
        c.set_bool("weapon.trigger", true);
        assert!(c.get_bool("pfn.charging"));
        c.step(H);
        c.set_bool("weapon.trigger", false);
        assert!(c.get_bool("pfn.charging"));
        // 60 s of engagement from the trigger at t = 1 s.
        c.run_to(60.9, H);
        assert!(c.get_bool("pfn.charging"));
        c.run_to(61.1, H);
        assert!(!c.get_bool("pfn.charging"));
        assert_eq!(c.get("pfn.charge.current"), 0.0);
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
