//! Electromagnetic Armor (IMPACT Toolbox v3.00 summary, section 8): the
//! armor's capacitor of [`crate::armor`] (the hit, the latent voltage, the
//! dump resistor) without a DC-DC converter: the charging current is pulled
//! from another block and comes in as an input, its magnitude applied in
//! the polarity the last discharge left.
//!
//! The magnitude of the capacitor's charge is the state: d|q|/dt = i -
//! |v| / R while dumping, |v| = |q| / C, linear, so with the current held
//! over a step and no dump the RK4 step is exact.

use fmu_runtime::block_variables;
use fmu_runtime::{Block, BlockError, DefaultExperiment, Documentation, Equation, Log};

use crate::armor;
use crate::storage;

block_variables! {
    /// Capacitor-driven EM armor charged by a current from another block.
    pub struct EmArmor {
        /// Magnitude of the charging current supplied by another block, applied in the polarity the last discharge left (negative is taken as 0)
        #[input(name = "charge.current", unit = "A", min = 0.0)]
        charge_current_a: f64 = 0.0,
        // hit, dump
        use crate::armor::armor_switches;

        // capacitance, voltageRated, latentFraction, dumpResistance,
        // voltageInitial, integrator.maxStep
        use crate::armor::armor_parameters { charger: {} };

        // voltage, energy, ready, power.dump
        use crate::armor::armor_outputs {
            state: (charge_magnitude_c),
            dump_depends: (dump, charge_magnitude_c),
            charger_output: {},
        };

        /// Magnitude of the capacitor's charge, capacitance * |voltage| (the continuous state)
        #[local(name = "charge.magnitude", unit = "C", min = 0.0)]
        charge_magnitude_c: f64 = 0.0,
        /// Its rate of change, charge.current - |voltage| / dumpResistance while dump
        #[local(name = "der(charge.magnitude)", unit = "A", derivative_of = "charge.magnitude")]
        der_charge_magnitude_a: f64 = 0.0,
        /// Energy supplied by the charging current since the start (a continuous state)
        #[local(name = "energy.charged", unit = "J", display_unit = "kJ")]
        energy_charged_j: f64 = 0.0,
        /// Charging power, |voltage| * charge.current
        #[local(name = "der(energy.charged)", unit = "W", derivative_of = "energy.charged")]
        der_energy_charged_w: f64 = 0.0,
        // polarity, energy.dumped, der(energy.dumped), energy.delivered
        use crate::armor::armor_bookkeeping;
    }
}

const EQ_CHARGE: Equation = Equation {
    text: "d|q|/dt = max(charge.current, 0) - (|v| / dumpResistance while dump), |v| = |q| / capacitance; energy = \
           capacitance * |v|^2 / 2; power in = |v| * charge.current",
    source: "IMPACT summary section 8 (the charge current pulled from another model); C dv/dt = i (Hayt, Kemmerly, Durbin \
             2012, section 7.1)",
};
const EQ_BALANCE: Equation = Equation {
    text: "energy.charged = (energy - energy(0)) + energy.delivered + energy.dumped",
    source: "conservation of energy (exact without the dump, |v| being linear in time over a step; with the dump \
             to the RK4 error of the exponential)",
};

impl EmArmor {
    /// Every algebraic variable and the derivatives from the state and inputs.
    #[inline]
    fn evaluate(&mut self) {
        let magnitude_v = self.charge_magnitude_c.max(0.0) / self.capacitance_f;
        let current_a = self.charge_current_a.max(0.0);
        let energy_j = storage::capacitor_energy_j(self.capacitance_f, magnitude_v);
        let power_dump_w = self.dump_power_w(self.dump, energy_j);
        self.set_armor_outputs(self.polarity, magnitude_v, energy_j, self.energy_rated_j(), power_dump_w);
        self.account_dump_power(power_dump_w);
        // dq/dt = i - |v| / R (the dump resistor while dump is true).
        let dump_current_a = if self.dump { magnitude_v / self.dump_resistance_ohm } else { 0.0 };
        self.der_charge_magnitude_a = current_a - dump_current_a;
        self.der_energy_charged_w = magnitude_v * current_a;
    }
}

impl Block for EmArmor {
    const IDENTIFIER: &'static str = "EmArmor";
    const DESCRIPTION: &'static str = "Electromagnetic armor: capacitor charged by a current from another block, discharged on a hit, latent voltage reused, dump resistor";
    const DOCUMENTATION: Documentation = Documentation {
        impact_name: "Electromagnetic Armor",
        purpose: "The capacitor of a capacitor-driven electromagnetic armor, as in EmArmorDcCharger but without its \
            DC-DC converter: the charging current is pulled from another block (the user's charger) and comes in \
            as charge.current, the magnitude of the current, applied in the polarity the last discharge left, so \
            C d|v|/dt = charge.current. At a communication point where `hit` is true the capacitor discharges into \
            the armor within that step, leaving latentFraction of its voltage reversed; the next charge reuses \
            that latent energy, |voltage| rising in the polarity the discharge left. `ready` says that |voltage| \
            has reached voltageRated; the block does not stop the current there (the supplying block's controller \
            does). While `dump` is true the capacitor discharges through the dump resistor. It draws nothing from \
            a bus itself, so it has no bus ports.",
        equations: &[EQ_CHARGE, armor::EQ_HIT, armor::EQ_RECHARGE, armor::EQ_DUMP, EQ_BALANCE],
        default_data: "The capacitor of EmArmorDcCharger: 10 mF rated 10 kV (500 kJ), latentFraction 0.2, a 100 Ohm \
            dump resistor (R C = 1 s). At a charging current of 100 A the capacitor reaches 10 kV from 0 V in C V / I \
            = 1 s. Made up for this project, not measured data.",
        limitations: armor::LIMITATIONS,
    };
    const DEFAULT_EXPERIMENT: DefaultExperiment =
        DefaultExperiment { start_time: 0.0, stop_time: 10.0, step_size: 0.01 };

    fmu_runtime::no_tables!();

    fn validate(&self, _: &()) -> Result<(), BlockError> {
        self.check_armor()
    }

    fn initialize(&mut self, _: &()) {
        self.charge_magnitude_c = self.capacitance_f * self.start_armor(self.voltage_initial_v);
        self.energy_charged_j = 0.0;
        self.evaluate();
    }

    fn discrete_update(&mut self, time: f64, _: &(), log: &mut dyn Log) -> Result<(), BlockError> {
        // The hit within this step (IMPACT summary section 8): |v| -> latentFraction |v|, reversed.
        let magnitude_v = self.charge_magnitude_c.max(0.0) / self.capacitance_f;
        let energy_j = storage::capacitor_energy_j(self.capacitance_f, magnitude_v);
        let factor = self.hit_when_triggered(self.hit, self.latent_fraction, energy_j, time, log);
        self.charge_magnitude_c *= factor;
        Ok(())
    }

    fn derivatives(&mut self, _time: f64, _: &()) {
        self.evaluate();
    }

    fn outputs(&mut self, _time: f64, _: &()) {
        self.evaluate();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{Harness, assert_close};

    type A = Harness<EmArmor>;

    fn balance(a: &mut A, e0: f64) -> f64 {
        a.get("energy.charged") - (a.get("energy") - e0 + a.get("energy.delivered") + a.get("energy.dumped"))
    }

    #[test]
    fn a_current_charges_linearly_and_the_latent_voltage_is_reused() {
        let mut a = A::init(&[]);
        a.set("charge.current", 100.0);
        a.run(1.0, 0.01);
        assert_close(a.get("voltage"), 10.0e3, 1e-13);
        assert!(a.get_bool("ready"));
        a.set("charge.current", 0.0);
        a.set_bool("hit", true);
        a.step(0.01);
        a.set_bool("hit", false);
        assert_close(a.get("voltage"), -2.0e3, 1e-13);
        // 0.8 s at 100 A brings |v| from 2 kV back to 10 kV, negative.
        a.set("charge.current", 100.0);
        a.run(0.8, 0.01);
        assert_close(a.get("voltage"), -10.0e3, 1e-12);
        assert!(a.get_bool("ready"));
        assert!(balance(&mut a, 0.0).abs() < 1e-9 * 500.0e3);
    }

    #[test]
    fn the_dump_resistor_empties_the_capacitor_with_rc() {
        let mut a = A::init(&[("voltageInitial", -10.0e3)]);
        assert_eq!(a.get("voltage"), -10.0e3);
        a.set_bool("dump", true);
        a.run(1.0, 0.01);
        // v = v0 exp(-t / (R C)) to RK4's error on the exponential.
        assert_close(a.get("voltage"), -10.0e3 * (-1.0f64).exp(), 1e-8);
        assert!(balance(&mut a, 500.0e3).abs() < 1e-9 * 500.0e3);
    }

    #[test]
    fn a_negative_current_is_taken_as_zero_and_bad_parameters_are_refused() {
        let mut a = A::init(&[("charge.current", -5.0)]);
        a.step(0.01);
        assert_eq!(a.get("voltage"), 0.0);
        assert!(A::init_err(&[("capacitance", 0.0)]).contains("\"capacitance\" = 0"));
        assert!(A::init_err(&[("voltageRated", 0.0)]).contains("\"voltageRated\" = 0"));
        assert!(A::init_err(&[("latentFraction", 1.0)]).contains("\"latentFraction\" = 1"));
    }
}
