//! Pulse Forming Network (IMPACT Toolbox v3.00 summary, section 8): the
//! capacitor of a PFN and its charging electronics. The commanded capacitor
//! current, bounded by currentMax, charges a linear capacitor; the charger
//! transforms the voltage with an efficiency and draws the equivalent
//! current from the DC bus; a shot discharges the capacitor completely
//! within the communication step it is fired in.
//!
//! The capacitor's charge is the state: dq/dt = i with the current held
//! over a step, so q and v = q / C are linear in time within a step and the
//! RK4 step is exact, as is the energy drawn from the bus, whose rate
//! v i / eta is linear in time.

use fmu_runtime::block_variables;
use fmu_runtime::{Block, BlockError, DefaultExperiment, Documentation, Equation, Log};

use crate::storage;

/// Default capacitance: 40 mF, 2 MJ at the rated 10 kV (a notional shot).
pub const CAPACITANCE_F: f64 = 0.04;
/// Default rated voltage: 10 kV.
pub const VOLTAGE_RATED_V: f64 = 10.0e3;
/// Default charging current bound: 100 A, so a full charge takes C V / I = 4 s.
pub const CURRENT_MAX_A: f64 = 100.0;
/// Default charging efficiency of the step-up charger.
pub const CHARGE_EFFICIENCY: f64 = 0.95;

/// Relative margin above soc = 1 before `overcharged` is set: a few ulps of
/// q / C at the rated voltage are rounding, not a charge beyond the rating.
const OVERCHARGE_TOLERANCE: f64 = 1e-12;

block_variables! {
    /// A capacitor charged from the bus by a bounded current and emptied by a shot.
    pub struct PulseFormingNetwork {
        /// Commanded capacitor charging current, bounded to 0..currentMax
        #[input(name = "charge.current", unit = "A", min = 0.0)]
        charge_current_a: f64 = 0.0,
        /// Trigger: at a communication point where it is true, the capacitor is emptied within that step
        #[input(name = "fire")]
        fire: bool = false,
        /// DC bus voltage, from the block that holds it
        #[input(name = "bus.voltage", unit = "V", min = 0.0)]
        bus_voltage_v: f64 = 600.0,

        /// Capacitance of the pulse forming network
        #[parameter(name = "capacitance", unit = "F", min = 0.0)]
        capacitance_f: f64 = CAPACITANCE_F,
        /// Rated capacitor voltage (soc = 1)
        #[parameter(name = "voltageRated", unit = "V", display_unit = "kV", min = 0.0)]
        voltage_rated_v: f64 = VOLTAGE_RATED_V,
        /// Largest charging current, whatever the command
        #[parameter(name = "currentMax", unit = "A", min = 0.0)]
        current_max_a: f64 = CURRENT_MAX_A,
        /// Efficiency of the charging electronics, bus to capacitor
        #[parameter(name = "chargeEfficiency", unit = "1", min = 0.0, max = 1.0)]
        charge_efficiency: f64 = CHARGE_EFFICIENCY,
        /// Capacitor voltage at the start
        #[parameter(name = "voltageInitial", unit = "V", display_unit = "kV", min = 0.0)]
        voltage_initial_v: f64 = 0.0,

        /// Capacitor voltage, charge / capacitance (0 after a shot)
        #[output(name = "voltage", unit = "V", display_unit = "kV", min = 0.0)]
        #[depends(charge_c)]
        voltage_v: f64 = 0.0,
        /// State of charge, energy / (capacitance * voltageRated^2 / 2)
        #[output(name = "soc", unit = "1")]
        #[depends(charge_c)]
        soc: f64 = 0.0,
        /// Stored energy, capacitance * voltage^2 / 2
        #[output(name = "energy", unit = "J", display_unit = "MJ")]
        #[depends(charge_c)]
        energy_j: f64 = 0.0,
        /// Current drawn from the bus, voltage * current / (chargeEfficiency * bus.voltage), at the voltage from this point on (0 when a shot is fired here)
        #[output(name = "bus.current", unit = "A")]
        #[depends(charge_current_a, fire, bus_voltage_v, charge_c)]
        bus_current_a: f64 = 0.0,
        /// Energy released by the shot fired at the last communication point (for that one step), else 0
        #[output(name = "shot.energy", unit = "J", display_unit = "MJ",
                 variability = Some(fmu_runtime::variables::Variability::Discrete))]
        #[depends()]
        shot_energy_j: f64 = 0.0,
        /// True while soc > 1 (the block does not stop charging there; the controller must)
        #[output(name = "overcharged")]
        #[depends(charge_c)]
        overcharged: bool = false,

        /// Charge held by the capacitor, capacitance * voltage (the continuous state)
        #[local(name = "charge", unit = "C", min = 0.0)]
        charge_c: f64 = 0.0,
        /// Capacitor charging current applied: charge.current bounded to 0..currentMax
        #[local(name = "der(charge)", unit = "A", derivative_of = "charge")]
        current_a: f64 = 0.0,
        /// Power drawn from the bus, voltage * current / chargeEfficiency (0 at a point where a shot is fired)
        #[local(name = "power.bus", unit = "W", display_unit = "kW")]
        power_bus_w: f64 = 0.0,
        /// Energy drawn from the bus since the start (a continuous state)
        #[local(name = "energy.fromBus", unit = "J", display_unit = "MJ")]
        energy_from_bus_j: f64 = 0.0,
        /// Power drawn from the bus, power.bus
        #[local(name = "der(energy.fromBus)", unit = "W", derivative_of = "energy.fromBus")]
        der_energy_from_bus_w: f64 = 0.0,
        /// Sum of the energy of every shot so far
        #[local(name = "energy.shots", unit = "J", display_unit = "MJ",
                variability = Some(fmu_runtime::variables::Variability::Discrete))]
        energy_shots_j: f64 = 0.0,
    }
}

const EQ_CHARGE: Equation = Equation {
    text: "i = clamp(charge.current, 0, currentMax); d(charge)/dt = i, voltage = charge / capacitance; energy = \
           capacitance * voltage^2 / 2; soc = energy / (capacitance * voltageRated^2 / 2); overcharged = soc > 1 + 1e-12 (rounding at the rated voltage is not an overcharge)",
    source: "IMPACT summary section 8 (a linear capacitance law, a bounding current on the charge); Hayt, Kemmerly, Durbin, \
             Engineering Circuit Analysis, 8th ed. (2012), section 7.1",
};
const EQ_BUS: Equation = Equation {
    text: "P_bus = voltage * i / chargeEfficiency; bus.current = P_bus / bus.voltage",
    source: "IMPACT summary section 8 (the charger transforms the voltage with some efficiency loss and draws the equivalent \
             current from the bus, conserving energy); P = V I",
};
const EQ_SHOT: Equation = Equation {
    text: "at a communication point with fire = true: shot.energy = energy, voltage = 0 (discharged completely), \
           then the charge goes on over the step; shot.energy = 0 at every other step",
    source: "IMPACT summary section 8 (the discharge a step change at a fraction of a time step; the capacitor discharged \
             completely for each shot, its state set to zero)",
};
const EQ_BALANCE: Equation = Equation {
    text: "chargeEfficiency * energy.fromBus = (energy - energy(0)) + energy.shots",
    source: "conservation of energy (v is linear in time over a step with the current held, so RK4 integrates \
             voltage and energy.fromBus exactly)",
};

impl PulseFormingNetwork {
    /// The capacitor current the charger applies: the command within
    /// 0..currentMax (IMPACT summary section 8, the bounding current).
    #[inline]
    fn applied_current_a(&self) -> f64 {
        self.charge_current_a.clamp(0.0, self.current_max_a)
    }

    /// Every algebraic variable and the derivatives from the state and the
    /// inputs.
    #[inline]
    fn evaluate(&mut self) {
        // dq/dt = i, v = q / C (a linear capacitor).
        let v = self.charge_c.max(0.0) / self.capacitance_f;
        self.voltage_v = v;
        self.current_a = self.applied_current_a();
        // The charger draws v i / eta from the bus (IMPACT summary section 8).
        self.power_bus_w = v * self.current_a / self.charge_efficiency;
        self.der_energy_from_bus_w = self.power_bus_w;
        self.energy_j = storage::capacitor_energy_j(self.capacitance_f, v);
        self.soc = self.energy_j / storage::capacitor_energy_j(self.capacitance_f, self.voltage_rated_v);
        // Beyond the rating by more than rounding: a charge that lands on the
        // rated voltage (q / C rounds a few ulps either side) is full, not over.
        self.overcharged = self.soc > 1.0 + OVERCHARGE_TOLERANCE;
        self.bus_current_a = storage::bus_current_a(self.power_bus_w, self.bus_voltage_v);
    }
}

impl Block for PulseFormingNetwork {
    const IDENTIFIER: &'static str = "PulseFormingNetwork";
    const DESCRIPTION: &'static str = "Pulse forming network: a capacitor charged from the DC bus by a bounded current, discharged completely on a shot";
    const DOCUMENTATION: Documentation = Documentation {
        impact_name: "Pulse Forming Network",
        purpose: "The capacitive element of a pulse forming network and its charging electronics: the desired \
            capacitor charging current (charge.command, bounded to 0..currentMax so that an uncompensated \
            controller cannot impose a damaging current) charges a linear capacitor; the charger performs the \
            step-up transformation with an efficiency and draws the equivalent current from the DC bus. At a \
            communication point where `fire` is true the capacitor is discharged completely within that step and \
            shot.energy reports the energy released for that one step. The state of charge and the voltage are \
            outputs for the controller and the weapon's triggers. The block does not stop charging at full charge \
            (the IMPACT summary leaves that to the controller); soc > 1 is flagged by `overcharged`. Bus convention: \
            bus.voltage in, bus.current out, positive drawing.",
        equations: &[EQ_CHARGE, EQ_BUS, EQ_SHOT, EQ_BALANCE, storage::EQ_BUS],
        default_data: "Notional PFN of the pulsed weapon of a ~20 t hybrid-electric tracked vehicle: 40 mF rated \
            10 kV (2 MJ per shot), charged at up to 100 A (a full charge in C V / I = 4 s, 1 MW at the end of it) \
            with an efficiency of 0.95 from the 600 V bus (1.75 kA at the end of a full charge); empty at the \
            start. Made up for this project, not measured data.",
        limitations: "A linear capacitor (nonlinear capacitors are not modelled, as in the IMPACT summary); no leakage; the \
            charging electronics are an ideal current source with a constant efficiency, charging only (a \
            negative command is taken as 0). The shot is instantaneous and complete: applied at the \
            communication point where `fire` is true, before the step is integrated, so charging goes on over \
            that step from 0 V; a trigger held true for several steps fires once per step. Charging from a bus \
            at 0 V is an error (fmi2Error, naming bus.voltage).",
    };
    const DEFAULT_EXPERIMENT: DefaultExperiment =
        DefaultExperiment { start_time: 0.0, stop_time: 10.0, step_size: 0.01 };

    fmu_runtime::no_tables!();

    fn validate(&self, _: &()) -> Result<(), BlockError> {
        storage::check_positive("capacitance", self.capacitance_f, "must be > 0 (C dv/dt = i)")?;
        storage::check_positive(
            "voltageRated",
            self.voltage_rated_v,
            "must be > 0 (soc is the energy over the rated energy)",
        )?;
        storage::check_efficiency("chargeEfficiency", self.charge_efficiency)
    }

    fn initialize(&mut self, _: &()) {
        self.charge_c = self.capacitance_f * self.voltage_initial_v;
        self.energy_from_bus_j = 0.0;
        self.energy_shots_j = 0.0;
        self.shot_energy_j = 0.0;
        self.evaluate();
    }

    fn discrete_update(&mut self, time: f64, _: &(), log: &mut dyn Log) -> Result<(), BlockError> {
        // The charge needs a bus to draw from, from the start of the step.
        storage::check_bus_voltage(self.applied_current_a() > 0.0, self.bus_voltage_v)?;
        if self.fire {
            // Discharged completely within this step (IMPACT summary section 8).
            let voltage_v = self.charge_c.max(0.0) / self.capacitance_f;
            self.shot_energy_j = storage::capacitor_energy_j(self.capacitance_f, voltage_v);
            self.energy_shots_j += self.shot_energy_j;
            self.charge_c = 0.0;
            log.event(format_args!("PulseFormingNetwork: shot at t = {time} s, {} J released", self.shot_energy_j));
        } else {
            self.shot_energy_j = 0.0;
        }
        Ok(())
    }

    fn derivatives(&mut self, _time: f64, _: &()) {
        self.evaluate();
    }

    fn outputs(&mut self, _time: f64, _: &()) {
        self.evaluate();
        if self.fire {
            // A shot fired here empties the capacitor first: the draw from
            // this point on starts at 0 V.
            self.power_bus_w = 0.0;
            self.bus_current_a = 0.0;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{Harness, assert_close};

    type N = Harness<PulseFormingNetwork>;

    #[test]
    fn a_bounded_current_charges_linearly_and_the_bus_pays_v_i_over_eta() {
        let mut n = N::init(&[]);
        n.set("charge.current", 500.0);
        n.run(1.0, 0.01);
        // Bounded at 100 A: v = I t / C = 2500 V after 1 s.
        assert_close(n.get("voltage"), 2500.0, 1e-13);
        assert_eq!(n.get("der(charge)"), 100.0);
        assert_close(n.get("bus.current"), 2500.0 * 100.0 / 0.95 / 600.0, 1e-13);
        // Bus energy: the integral of v i / eta = I^2 t^2 / (2 C eta).
        assert_close(n.get("energy.fromBus"), 100.0 * 100.0 / (2.0 * 0.04 * 0.95), 1e-13);
        assert_close(0.95 * n.get("energy.fromBus"), n.get("energy"), 1e-13);
    }

    #[test]
    fn a_shot_discharges_completely_for_one_step() {
        let mut n = N::init(&[("voltageInitial", 10.0e3)]);
        assert_close(n.get("soc"), 1.0, 1e-15);
        assert!(!n.get_bool("overcharged"));
        n.set_bool("fire", true);
        n.step(0.01);
        assert_eq!(n.get("shot.energy"), 2.0e6);
        assert_eq!(n.get("voltage"), 0.0);
        assert_eq!(n.get("energy"), 0.0);
        n.set_bool("fire", false);
        n.step(0.01);
        assert_eq!(n.get("shot.energy"), 0.0);
        assert_eq!(n.get("energy.shots"), 2.0e6);
    }

    #[test]
    fn at_a_shot_the_draw_from_then_on_starts_at_zero_volts() {
        let mut n = N::init(&[("voltageInitial", 5.0e3)]);
        n.set("charge.current", 50.0);
        assert_close(n.get("bus.current"), 5.0e3 * 50.0 / 0.95 / 600.0, 1e-14);
        n.set_bool("fire", true);
        assert_eq!(n.get("bus.current"), 0.0);
        assert_eq!(n.get("voltage"), 5.0e3, "the shot happens in the step");
        n.step(0.01);
        assert_close(n.get("voltage"), 50.0 * 0.01 / 0.04, 1e-14);
    }

    #[test]
    fn a_charge_that_lands_on_the_rating_is_full_not_over() {
        // The rated 10 kV a few ulps high, as a charge q = C v rounds: soc 1 + 2e-15.
        let mut n = N::init(&[("voltageInitial", 10.0e3 * (1.0 + 1e-15))]);
        assert!(n.get("soc") > 1.0);
        assert!((n.get("soc") - 1.0).abs() < 1e-14);
        assert!(!n.get_bool("overcharged"));
    }

    #[test]
    fn charging_goes_on_past_full_and_is_flagged() {
        let mut n = N::init(&[("voltageInitial", 10.0e3)]);
        n.set("charge.current", 10.0);
        n.step(0.01);
        assert!(n.get("soc") > 1.0 && n.get_bool("overcharged"));
    }

    #[test]
    fn charging_from_a_dead_bus_is_an_error_and_bad_parameters_are_refused() {
        let mut n = N::init(&[("bus.voltage", 0.0)]);
        n.step(0.01);
        n.set("charge.current", 1.0);
        assert!(n.step_err(0.01).contains("\"bus.voltage\" = 0"));
        assert!(N::init_err(&[("capacitance", 0.0)]).contains("\"capacitance\" = 0"));
        assert!(N::init_err(&[("capacitance", -1.0)]).contains("\"capacitance\" set to -1"));
        assert!(N::init_err(&[("voltageRated", 0.0)]).contains("\"voltageRated\" = 0"));
        assert!(N::init_err(&[("chargeEfficiency", 0.0)]).contains("\"chargeEfficiency\" = 0"));
        assert!(N::init_err(&[("chargeEfficiency", 1.5)]).contains("\"chargeEfficiency\" set to 1.5"));
    }
}
