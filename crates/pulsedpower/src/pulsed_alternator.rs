//! Pulsed Alternator (IMPACT Toolbox v3.00 summary, section 8): the kinetic
//! energy of a flywheel, spun up by a permanent-magnet charging motor from
//! the DC bus with a net charging efficiency and given up in discharges,
//! each a step in speed within the communication step it is triggered in.
//!
//! The stored energy is the continuous state (so charging at constant power
//! from standstill is well defined): dE/dt = eta P_bus - b w^2 with
//! w = sqrt(2 E / J), the flywheel of `loads::mechanical::rotor` (Newton's
//! second law for rotation multiplied by w, and E = J w^2 / 2). A discharge
//! is the flywheel reset of the Loads library's FlywheelReset, on that
//! energy: E' = E - dE.
//!
//! The charging power is fixed at each communication point for the step
//! that follows (the bus sees a current held over the step, the current the
//! block reports there): charge.command * chargerPower below speedMax; at
//! speedMax the charger only makes up the drag, holding the speed (charging
//! stops there).

use fmu_runtime::block_variables;
use fmu_runtime::{Block, BlockError, DefaultExperiment, Documentation, Equation, Log};
use loads::mechanical::rotor::kinetic_energy;

use crate::storage;

/// Default inertia: a notional steel rotor of 20 kg.m2 (about 300 kg, 0.9 m
/// diameter), 10 MJ at speedMax.
pub const INERTIA_KG_M2: f64 = 20.0;
/// Default top speed 1000 rad/s (9549 rpm).
pub const SPEED_MAX_RAD_S: f64 = 1000.0;
/// Default charger rating: 500 kW drawn from the bus at charge.command 1.
pub const CHARGER_POWER_W: f64 = 500.0e3;
/// Default net charging efficiency of the PM charging machine and its drive.
pub const CHARGE_EFFICIENCY: f64 = 0.9;
/// Default viscous drag: 10 kW at 1000 rad/s; the stored energy decays with
/// the time constant J / (2 b) = 1000 s.
pub const VISCOUS_DRAG_N_M_S_RAD: f64 = 0.01;
/// Default energy of one discharge: a notional 2 MJ shot, a fifth of the
/// energy at speedMax.
pub const DISCHARGE_ENERGY_J: f64 = 2.0e6;

block_variables! {
    /// A flywheel charged from the bus by a PM motor and discharged in shots.
    pub struct PulsedAlternator {
        /// Charge command, 0..1 of chargerPower (values outside are taken at the nearer end)
        #[input(name = "charge.command", unit = "1", min = 0.0, max = 1.0)]
        charge_command: f64 = 0.0,
        /// Trigger: at a communication point where it is true, discharge.energy leaves within that step
        #[input(name = "discharge")]
        discharge: bool = false,
        /// Energy taken out by one discharge (more than is stored is an error)
        #[input(name = "discharge.energy", unit = "J", display_unit = "MJ", min = 0.0)]
        discharge_energy_j: f64 = DISCHARGE_ENERGY_J,
        /// DC bus voltage, from the block that holds it
        #[input(name = "bus.voltage", unit = "V", min = 0.0)]
        bus_voltage_v: f64 = 600.0,

        /// Rotating inertia of the flywheel and the charging machine's rotor
        #[parameter(name = "inertia", unit = "kg.m2", min = 0.0)]
        inertia_kg_m2: f64 = INERTIA_KG_M2,
        /// Power drawn from the bus at charge.command = 1
        #[parameter(name = "chargerPower", unit = "W", display_unit = "kW", min = 0.0)]
        charger_power_w: f64 = CHARGER_POWER_W,
        /// Net charging efficiency of the PM machine: the flywheel gains this share of the bus power
        #[parameter(name = "chargeEfficiency", unit = "1", min = 0.0, max = 1.0)]
        charge_efficiency: f64 = CHARGE_EFFICIENCY,
        /// Speed at which charging stops (the charger then only makes up the drag)
        #[parameter(name = "speedMax", unit = "rad/s", display_unit = "rpm", min = 0.0)]
        speed_max_rad_s: f64 = SPEED_MAX_RAD_S,
        /// Shaft speed at the start
        #[parameter(name = "speedInitial", unit = "rad/s", display_unit = "rpm", min = 0.0)]
        speed_initial_rad_s: f64 = SPEED_MAX_RAD_S,
        /// Internal viscous drag coefficient (drag torque per unit speed)
        #[parameter(name = "viscousDrag", unit = "N.m.s/rad", min = 0.0)]
        viscous_drag_n_m_s_rad: f64 = VISCOUS_DRAG_N_M_S_RAD,
        /// Largest internal RK4 step
        #[parameter(name = "integrator.maxStep", unit = "s", min = 1e-9)]
        max_step_s: f64 = 0.01,

        /// Flywheel speed, sqrt(2 energy / inertia) (stepped down by a discharge)
        #[output(name = "shaft.speed", unit = "rad/s", display_unit = "rpm", min = 0.0)]
        #[depends(energy_j)]
        shaft_speed_rad_s: f64 = 0.0,
        /// Stored kinetic energy, inertia * speed^2 / 2 (the continuous state)
        #[output(name = "energy", unit = "J", display_unit = "MJ", min = 0.0)]
        #[depends(energy_j)]
        energy_j: f64 = 0.0,
        /// Current drawn from the bus by the charger, power.charge / bus.voltage
        #[output(name = "bus.current", unit = "A")]
        #[depends(charge_command, discharge, discharge_energy_j, bus_voltage_v, energy_j)]
        bus_current_a: f64 = 0.0,
        /// Power the charger draws from the bus from this communication point on (after a discharge triggered here)
        #[output(name = "power.charge", unit = "W", display_unit = "kW")]
        #[depends(charge_command, discharge, discharge_energy_j, energy_j)]
        power_charge_w: f64 = 0.0,

        /// Rate of change of the stored energy, chargeEfficiency * power.held - power.drag
        #[local(name = "der(energy)", unit = "W", derivative_of = "energy")]
        der_energy_w: f64 = 0.0,
        /// Charging power drawn from the bus over the present step, fixed at its communication point
        #[local(name = "power.held", unit = "W", display_unit = "kW",
                variability = Some(fmu_runtime::variables::Variability::Discrete))]
        power_held_w: f64 = 0.0,
        /// Power lost to the viscous drag, viscousDrag * speed^2
        #[local(name = "power.drag", unit = "W", display_unit = "kW")]
        power_drag_w: f64 = 0.0,
        /// Energy drawn from the bus since the start (a continuous state)
        #[local(name = "energy.fromBus", unit = "J", display_unit = "MJ")]
        energy_from_bus_j: f64 = 0.0,
        /// Power drawn from the bus, power.held
        #[local(name = "der(energy.fromBus)", unit = "W", derivative_of = "energy.fromBus")]
        der_energy_from_bus_w: f64 = 0.0,
        /// Energy lost to the viscous drag since the start (a continuous state)
        #[local(name = "energy.drag", unit = "J", display_unit = "MJ")]
        energy_drag_j: f64 = 0.0,
        /// Drag power, power.drag
        #[local(name = "der(energy.drag)", unit = "W", derivative_of = "energy.drag")]
        der_energy_drag_w: f64 = 0.0,
        /// Sum of the energy of every discharge so far
        #[local(name = "energy.discharged", unit = "J", display_unit = "MJ",
                variability = Some(fmu_runtime::variables::Variability::Discrete))]
        energy_discharged_j: f64 = 0.0,
    }
}

const EQ_ENERGY: Equation = Equation {
    text: "energy = inertia * shaft.speed^2 / 2; d(energy)/dt = chargeEfficiency * P_held - viscousDrag * shaft.speed^2",
    source: "kinetic energy of a rigid rotor and Newton's second law for rotation times the speed, J w dw/dt = \
             T_motor w - b w^2 (Meriam & Kraige, Engineering Mechanics: Dynamics, ch. 6); IMPACT summary section 8 (a net \
             charging efficiency applied to the PM machine)",
};
const EQ_CHARGE: Equation = Equation {
    text: "P = clamp(charge.command, 0, 1) * chargerPower while energy < inertia * speedMax^2 / 2, else \
           min(that, viscousDrag * shaft.speed^2 / chargeEfficiency) (the speed held at speedMax); P_held = P at \
           each communication point, for the step that follows; bus.current = P / bus.voltage",
    source: "IMPACT summary section 8 (the charge command 0..1 scaled by the charger rating); the efficiency in the direction \
             of power flow (IMPACT summary section 7, converters)",
};
const EQ_DISCHARGE: Equation = Equation {
    text: "at a communication point with discharge = true: energy' = energy - discharge.energy (more than stored is \
           an error), shaft.speed = sqrt(2 energy' / inertia); the integration continues from there",
    source: "IMPACT summary section 8 (the discharge a step change of the speed, correlated with the energy of the shot); the \
             Loads library's flywheel reset (IMPACT summary section 7)",
};
const EQ_BALANCE: Equation = Equation {
    text: "chargeEfficiency * energy.fromBus = (energy - energy(0)) + energy.discharged + energy.drag",
    source: "conservation of energy (the three are integrated with the state, so the balance holds to rounding)",
};

impl PulsedAlternator {
    /// The energy at speedMax, where charging stops.
    #[inline]
    fn energy_max_j(&self) -> f64 {
        kinetic_energy(self.inertia_kg_m2, self.speed_max_rad_s)
    }

    /// The viscous drag power b w^2 at the stored energy `energy_j`
    /// (w^2 = 2 E / J, so this is 2 b E / J).
    #[inline]
    fn drag_power_w(&self, energy_j: f64) -> f64 {
        2.0 * self.viscous_drag_n_m_s_rad * energy_j.max(0.0) / self.inertia_kg_m2
    }

    /// The power the charger draws from the bus at the stored energy
    /// `energy_j` (IMPACT summary section 8): the command times the rating, and at
    /// speedMax no more than holds the speed against the drag.
    #[inline]
    fn charging_power_w(&self, energy_j: f64) -> f64 {
        let requested_w = self.charge_command.clamp(0.0, 1.0) * self.charger_power_w;
        if energy_j < self.energy_max_j() * (1.0 - storage::ENERGY_TOLERANCE) {
            requested_w
        } else {
            requested_w.min(self.drag_power_w(energy_j) / self.charge_efficiency)
        }
    }

    /// The stored energy from this communication point on: after the
    /// discharge of discharge.energy when `discharge` is true (IMPACT summary section
    /// 8), or the error of a request for more than is stored.
    #[inline]
    fn energy_from_now(&self) -> Result<f64, BlockError> {
        if self.discharge {
            storage::energy_after_discharge_j("discharge.energy", self.energy_j, self.discharge_energy_j)
        } else {
            Ok(self.energy_j)
        }
    }
}

impl Block for PulsedAlternator {
    const IDENTIFIER: &'static str = "PulsedAlternator";
    const DESCRIPTION: &'static str =
        "Pulsed alternator: a flywheel charged from the DC bus by a PM motor, discharged in shots as steps in speed";
    const DOCUMENTATION: Documentation = Documentation {
        impact_name: "Pulsed Alternator",
        purpose: "The kinetic energy stored in the rotating mass of a pulsed alternator: a permanent-magnet charging \
            motor with a net charging efficiency spins up a flywheel from the DC bus, at the power \
            charge.command (0..1) times chargerPower, until speedMax, where charging stops (the charger then only \
            makes up the drag, holding the speed). At a communication point where `discharge` is true the energy \
            discharge.energy leaves within that step, as a step down in speed, and the integration continues from \
            there. The stored energy is the state, so charging at constant power from standstill is well defined. \
            Bus convention: bus.voltage in from the block that holds it, bus.current out, positive drawing; \
            the charging power is fixed at each communication point for the step that follows (after a \
            discharge triggered there), so the bus current reported there, inputs set, is the one drawn over that \
            step.",
        equations: &[EQ_ENERGY, EQ_CHARGE, EQ_DISCHARGE, EQ_BALANCE, storage::EQ_BUS],
        default_data: "Notional pulsed alternator of a ~20 t hybrid-electric tracked vehicle with a pulsed weapon: \
            inertia 20 kg.m2 (a steel rotor of about 300 kg, 0.9 m diameter), speedMax = speedInitial = 1000 rad/s \
            (9549 rpm, 10 MJ stored: five notional 2 MJ shots); a 500 kW charger on the 600 V bus (833 A) with a net \
            efficiency of 0.9, so that one 2 MJ shot is recharged in 4.4 s; viscous drag 0.01 N.m.s/rad (10 kW at \
            speedMax, the stored energy decaying with the time constant inertia / (2 viscousDrag) = 1000 s). Made up \
            for this project, not measured data.",
        limitations: "The discharge is instantaneous: applied at the communication point where `discharge` is true, \
            before the step is integrated; the outputs show it at the end of that step. A trigger held true for \
            several steps discharges once per step. The alternator's electrical output, its armature reaction and \
            the shot's waveform are not modelled: the shot is an energy. The charger draws a constant power over \
            each step, decided at its start, so the speed may pass speedMax by the energy of one step's charge \
            (chargeEfficiency * chargerPower * step) before it is held; a shorter step makes that smaller. A \
            negative discharge.energy, one asking for more than is stored, or charging from a bus at 0 V is an \
            error (fmi2Error, with the variable and value in the log).",
    };
    const DEFAULT_EXPERIMENT: DefaultExperiment =
        DefaultExperiment { start_time: 0.0, stop_time: 10.0, step_size: 0.01 };

    fmu_runtime::no_tables!();

    fn validate(&self, _: &()) -> Result<(), BlockError> {
        storage::check_positive("inertia", self.inertia_kg_m2, "must be > 0 (the speed is sqrt(2 energy / inertia))")?;
        storage::check_efficiency("chargeEfficiency", self.charge_efficiency)?;
        storage::check_positive("speedMax", self.speed_max_rad_s, "must be > 0 (charging stops at speedMax)")?;
        // The energy decays at 2 b / J (dE/dt = -2 b E / J without charging).
        storage::check_rk4_step(
            self.max_step_s,
            2.0 * self.viscous_drag_n_m_s_rad / self.inertia_kg_m2,
            "too large for the drag of this inertia (RK4 needs maxStep * 2 viscousDrag / inertia <= 2); lower it",
        )
    }

    fn initialize(&mut self, tables: &()) {
        self.energy_j = kinetic_energy(self.inertia_kg_m2, self.speed_initial_rad_s);
        self.energy_from_bus_j = 0.0;
        self.energy_drag_j = 0.0;
        self.energy_discharged_j = 0.0;
        self.power_held_w = 0.0;
        self.derivatives(0.0, tables);
    }

    fn discrete_update(&mut self, time: f64, _: &(), log: &mut dyn Log) -> Result<(), BlockError> {
        // The discharge first, within this step (IMPACT summary section 8); then the
        // charging power for the rest of it, from the energy left.
        let energy_j = self.energy_from_now()?;
        let power_w = self.charging_power_w(energy_j);
        storage::check_bus_voltage(power_w > 0.0, self.bus_voltage_v)?;
        if self.discharge {
            self.energy_discharged_j += self.energy_j - energy_j;
            self.energy_j = energy_j;
            log.event(format_args!(
                "PulsedAlternator: discharge at t = {time} s, {} J taken out, {energy_j} J left",
                self.discharge_energy_j
            ));
        }
        self.power_held_w = power_w;
        Ok(())
    }

    fn derivatives(&mut self, _time: f64, _: &()) {
        self.power_drag_w = self.drag_power_w(self.energy_j);
        // J w dw/dt = eta P - b w^2, with E = J w^2 / 2.
        self.der_energy_w = self.charge_efficiency * self.power_held_w - self.power_drag_w;
        self.der_energy_from_bus_w = self.power_held_w;
        self.der_energy_drag_w = self.power_drag_w;
    }

    fn outputs(&mut self, _time: f64, _: &()) {
        // w = sqrt(2 E / J), the inverse of E = J w^2 / 2.
        self.shaft_speed_rad_s = (2.0 * self.energy_j.max(0.0) / self.inertia_kg_m2).sqrt();
        // What the charger draws over the step from here: after a discharge
        // triggered here (the step will refuse one larger than stored).
        self.power_charge_w = self.charging_power_w(self.energy_from_now().unwrap_or(self.energy_j));
        self.bus_current_a = storage::bus_current_a(self.power_charge_w, self.bus_voltage_v);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{Harness, assert_close};

    type P = Harness<PulsedAlternator>;

    fn balance(p: &mut P, e0: f64) -> f64 {
        CHARGE_EFFICIENCY * p.get("energy.fromBus")
            - (p.get("energy") - e0 + p.get("energy.discharged") + p.get("energy.drag"))
    }

    #[test]
    fn a_discharge_takes_exactly_its_energy_within_the_step() {
        let mut p = P::init(&[("viscousDrag", 0.0)]);
        assert_close(p.get("energy"), 10.0e6, 1e-15);
        p.set_bool("discharge", true);
        p.step(0.01);
        assert_close(p.get("energy"), 8.0e6, 1e-15);
        assert_close(p.get("shaft.speed"), (2.0 * 8.0e6 / 20.0f64).sqrt(), 1e-15);
        p.set_bool("discharge", false);
        p.run(1.0, 0.01);
        assert_close(p.get("energy"), 8.0e6, 1e-15);
        assert_eq!(p.get("energy.discharged"), 2.0e6);
    }

    #[test]
    fn charging_gains_eta_p_and_stops_at_speed_max() {
        let mut p = P::init(&[("viscousDrag", 0.0), ("speedInitial", 0.0)]);
        p.set("charge.command", 0.5);
        assert_close(p.get("bus.current"), 0.5 * CHARGER_POWER_W / 600.0, 1e-15);
        p.run(1.0, 0.01);
        assert_close(p.get("energy"), 0.9 * 0.5 * CHARGER_POWER_W * 1.0, 1e-12);
        assert_close(p.get("energy.fromBus"), 0.5 * CHARGER_POWER_W, 1e-12);
        // From rest to speedMax: 10 MJ at 450 kW takes 22.2 s; then held.
        p.set("charge.command", 1.0);
        p.run(30.0, 0.01);
        let e_max = 10.0e6;
        assert!(p.get("energy") >= e_max && p.get("energy") <= e_max + 0.9 * CHARGER_POWER_W * 0.01);
        assert_eq!(p.get("power.charge"), 0.0, "no drag: nothing to make up");
        assert_eq!(p.get("bus.current"), 0.0);
        assert!(balance(&mut p, 0.0).abs() < 1e-9 * e_max);
    }

    #[test]
    fn at_speed_max_the_charger_makes_up_the_drag() {
        let mut p = P::init(&[]);
        p.set("charge.command", 1.0);
        let drag = 0.01 * 1000.0 * 1000.0;
        assert_close(p.get("power.charge"), drag / 0.9, 1e-12);
        p.run(5.0, 0.01);
        assert_close(p.get("shaft.speed"), 1000.0, 1e-12);
        assert_close(p.get("energy.drag"), 5.0 * drag, 1e-12);
        assert!(balance(&mut p, 10.0e6).abs() < 1e-9 * 10.0e6);
    }

    #[test]
    fn the_bus_current_reported_is_the_one_drawn_over_the_next_step() {
        // At speedMax without drag nothing is drawn; a discharge triggered
        // here brings it below, so the step that follows charges at full power.
        let mut p = P::init(&[("viscousDrag", 0.0)]);
        p.set("charge.command", 1.0);
        assert_eq!(p.get("bus.current"), 0.0);
        p.set_bool("discharge", true);
        let reported_a = p.get("bus.current");
        assert_close(reported_a, CHARGER_POWER_W / 600.0, 1e-15);
        let before = p.get("energy.fromBus");
        p.step(0.01);
        assert_close(p.get("energy.fromBus") - before, 600.0 * reported_a * 0.01, 1e-12);
    }

    #[test]
    fn the_drag_alone_decays_the_energy_exponentially() {
        let mut p = P::init(&[("viscousDrag", 0.5)]);
        p.run(2.0, 0.01);
        assert_close(p.get("energy"), 10.0e6 * (-2.0 * 0.5 * 2.0 / 20.0f64).exp(), 1e-11);
        assert!(balance(&mut p, 10.0e6).abs() < 1e-9 * 10.0e6);
    }

    #[test]
    fn a_discharge_larger_than_stored_is_an_error_and_leaves_the_state() {
        let mut p = P::init(&[("viscousDrag", 0.0)]);
        p.set("discharge.energy", 11.0e6);
        p.set_bool("discharge", true);
        let e = p.step_err(0.01);
        assert!(e.contains("\"discharge.energy\" = 11000000") && e.contains("more energy than is stored"), "{e}");
        assert_eq!(p.instance.block.energy_j, 10.0e6);
        // Exactly everything stops the flywheel.
        let mut p = P::init(&[("viscousDrag", 0.0)]);
        p.set("discharge.energy", 10.0e6);
        p.set_bool("discharge", true);
        p.step(0.01);
        assert_eq!(p.get("shaft.speed"), 0.0);
        // A negative one is refused too.
        let mut p = P::init(&[]);
        p.set("discharge.energy", -1.0);
        p.set_bool("discharge", true);
        assert!(p.step_err(0.01).contains("\"discharge.energy\" = -1"));
    }

    #[test]
    fn charging_from_a_dead_bus_is_an_error() {
        let mut p = P::init(&[("speedInitial", 0.0)]);
        p.set("bus.voltage", 0.0);
        p.step(0.01);
        p.set("charge.command", 1.0);
        assert_eq!(p.get("bus.current"), 0.0, "never a division by zero");
        let e = p.step_err(0.01);
        assert!(e.contains("\"bus.voltage\" = 0"), "{e}");
    }

    #[test]
    fn bad_parameters_are_refused_with_their_names() {
        assert!(P::init_err(&[("inertia", 0.0)]).contains("\"inertia\" = 0"));
        assert!(P::init_err(&[("chargeEfficiency", 0.0)]).contains("\"chargeEfficiency\" = 0"));
        assert!(P::init_err(&[("speedMax", 0.0)]).contains("\"speedMax\" = 0"));
        assert!(P::init_err(&[("viscousDrag", 3000.0)]).contains("integrator.maxStep"));
        assert!(P::init_err(&[("inertia", -1.0)]).contains("\"inertia\" set to -1"));
    }
}
