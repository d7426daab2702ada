//! Electromagnetic Armor with DC Bus-Based Charger (IMPACT Toolbox v3.00 summary,
//!  section 8): the armor's capacitor ([`crate::armor`]: the hit, the
//! latent voltage, the dump resistor) charged from the DC bus through a
//! DC-DC converter that delivers a constant power until the voltage
//! magnitude reaches its rating.
//!
//! The stored energy is the state, so charging at constant power from 0 V is
//! well defined: dE/dt = eta P - 2 E / (R C) while dumping. The charger's
//! power is fixed at each communication point for the step that follows.

use fmu_runtime::block_variables;
use fmu_runtime::{Block, BlockError, DefaultExperiment, Documentation, Equation, Log};

use crate::armor;
use crate::storage;

/// Default charger rating: 200 kW from the bus (333 A at 600 V), a full
/// charge of the 500 kJ capacitor in 2.6 s.
pub const CHARGER_POWER_W: f64 = 200.0e3;
/// Default efficiency of the DC-DC charger.
pub const CHARGER_EFFICIENCY: f64 = 0.95;

block_variables! {
    /// Capacitor-driven EM armor charged at constant power from the DC bus.
    pub struct EmArmorDcCharger {
        /// DC bus voltage, from the block that holds it
        #[input(name = "bus.voltage", unit = "V", min = 0.0)]
        bus_voltage_v: f64 = 600.0,
        /// While true, the charger charges the capacitor until |voltage| reaches voltageRated
        #[input(name = "charge")]
        charge: bool = false,
        // hit, dump
        use crate::armor::armor_switches;

        // capacitance, voltageRated, chargerPower, chargerEfficiency,
        // latentFraction, dumpResistance, voltageInitial, integrator.maxStep
        use crate::armor::armor_parameters {
            charger: {
                /// Power the DC-DC charger draws from the bus while charging
                #[parameter(name = "chargerPower", unit = "W", display_unit = "kW", min = 0.0)]
                charger_power_w: f64 = CHARGER_POWER_W,
                /// Efficiency of the DC-DC charger, bus to capacitor
                #[parameter(name = "chargerEfficiency", unit = "1", min = 0.0, max = 1.0)]
                charger_efficiency: f64 = CHARGER_EFFICIENCY,
            },
        };

        // voltage, energy (the state), ready, bus.current, power.dump
        use crate::armor::armor_outputs {
            state: (energy_j),
            dump_depends: (dump, energy_j),
            charger_output: {
                /// Current drawn from the bus by the DC-DC charger from this communication point on
                #[output(name = "bus.current", unit = "A")]
                #[depends(bus_voltage_v, charge, hit, energy_j)]
                bus_current_a: f64 = 0.0,
            },
        };

        /// Rate of change of the stored energy, chargerEfficiency * power.held - power.dump
        #[local(name = "der(energy)", unit = "W", derivative_of = "energy")]
        der_energy_w: f64 = 0.0,
        /// Power the charger draws from the bus over the present step, fixed at its communication point
        #[local(name = "power.held", unit = "W", display_unit = "kW",
                variability = Some(fmu_runtime::variables::Variability::Discrete))]
        power_held_w: f64 = 0.0,
        /// Energy drawn from the bus since the start (a continuous state)
        #[local(name = "energy.fromBus", unit = "J", display_unit = "kJ")]
        energy_from_bus_j: f64 = 0.0,
        /// Power drawn from the bus, power.held
        #[local(name = "der(energy.fromBus)", unit = "W", derivative_of = "energy.fromBus")]
        der_energy_from_bus_w: f64 = 0.0,
        // polarity, energy.dumped, der(energy.dumped), energy.delivered
        use crate::armor::armor_bookkeeping;
    }
}

const EQ_CHARGER: Equation = Equation {
    text: "P = chargerPower while charge and energy < capacitance * voltageRated^2 / 2, else 0; P_held = P at each \
           communication point, for the step that follows; d(energy)/dt = chargerEfficiency * P_held - power.dump; \
           bus.current = P / bus.voltage",
    source: "IMPACT summary section 8 (a DC-DC converter charging the armor from the bus); a constant-power charger with its \
             efficiency in the direction of power flow (IMPACT summary section 7, converters)",
};
const EQ_BALANCE: Equation = Equation {
    text: "chargerEfficiency * energy.fromBus = (energy - energy(0)) + energy.delivered + energy.dumped",
    source: "conservation of energy (the three are integrated with the state, so the balance holds to rounding)",
};

impl EmArmorDcCharger {
    /// The power the charger draws from the bus at the stored energy
    /// `energy_j`: its rating while charging below the rated energy.
    #[inline]
    fn charger_power_at(&self, energy_j: f64) -> f64 {
        if self.charge && energy_j < self.energy_rated_j() * (1.0 - storage::ENERGY_TOLERANCE) {
            self.charger_power_w
        } else {
            0.0
        }
    }

    /// The stored energy from this communication point on: after the hit
    /// when `hit` is true (IMPACT summary section 8, latentFraction^2 of it left).
    #[inline]
    fn energy_from_now_j(&self) -> f64 {
        if self.hit { self.energy_j * self.latent_fraction * self.latent_fraction } else { self.energy_j }
    }

    /// Every algebraic variable and the derivatives from the state and inputs.
    #[inline]
    fn evaluate(&mut self) {
        let energy_j = self.energy_j;
        let magnitude_v = storage::capacitor_voltage_v(self.capacitance_f, energy_j);
        let power_dump_w = self.dump_power_w(self.dump, energy_j);
        self.set_armor_outputs(self.polarity, magnitude_v, energy_j, self.energy_rated_j(), power_dump_w);
        self.account_dump_power(power_dump_w);
        self.der_energy_w = self.charger_efficiency * self.power_held_w - self.power_dump_w;
        self.der_energy_from_bus_w = self.power_held_w;
    }
}

impl Block for EmArmorDcCharger {
    const IDENTIFIER: &'static str = "EmArmorDcCharger";
    const DESCRIPTION: &'static str = "Electromagnetic armor with a DC-DC charger: capacitor charged at constant power from the bus, discharged on a hit, latent voltage reused, dump resistor";
    const DOCUMENTATION: Documentation = Documentation {
        impact_name: "Electromagnetic Armor with DC Bus-Based Charger",
        purpose: "The power draw of a capacitor-driven electromagnetic armor (an inductive launcher or a capacitor \
            discharge defeat mechanism) with its DC-DC charger. While `charge` is true the charger draws \
            chargerPower from the bus and delivers chargerEfficiency of it to the capacitor until |voltage| \
            reaches voltageRated (`ready`). At a communication point where `hit` is true the capacitor \
            discharges into the armor within that step, leaving latentFraction of its voltage reversed (the \
            latent negative voltage of the inductive current late in the discharge); the next charge reverses \
            the charger's polarity and reuses that energy, so |voltage| rises back to voltageRated in the \
            polarity the discharge left. While `dump` is true the capacitor discharges through the dump \
            resistor. Bus convention: bus.voltage in, bus.current out, positive drawing; the charger's power is \
            fixed at each communication point for the step that follows (after a hit triggered there), so the \
            bus current reported there, inputs set, is the one drawn over that step.",
        equations: &[EQ_CHARGER, armor::EQ_HIT, armor::EQ_RECHARGE, armor::EQ_DUMP, EQ_BALANCE, storage::EQ_CAPACITOR],
        default_data: "Notional EM armor of a ~20 t hybrid-electric tracked vehicle: 10 mF rated 10 kV (500 kJ), \
            latentFraction 0.2 (4 % of the energy left, reversed), a 100 Ohm dump resistor (R C = 1 s, 1 MW at \
            10 kV); a 200 kW DC-DC charger on the 600 V bus (333 A) with an efficiency of 0.95: a full charge from \
            0 V in 2.6 s, from the latent voltage in 2.5 s. Made up for this project, not measured data.",
        limitations: "The charger delivers a constant power, decided at the start of each step, so the energy may \
            pass the rated energy by one step's charge (chargerEfficiency * chargerPower * step) before it stops; a \
            shorter step makes that smaller. The hit is instantaneous: applied at the communication point where \
            `hit` is true, before the step is integrated, and the outputs show it at the end of that step; a \
            trigger held true for several steps discharges once per step. The discharge's waveform and the \
            armor's launcher are not modelled: the energy delivered is what the capacitor gives up. A linear \
            capacitor without leakage; the dump resistor is switched in for whole steps. Charging from a bus at \
            0 V is an error (fmi2Error, naming bus.voltage).",
    };
    const DEFAULT_EXPERIMENT: DefaultExperiment =
        DefaultExperiment { start_time: 0.0, stop_time: 10.0, step_size: 0.01 };

    fmu_runtime::no_tables!();

    fn validate(&self, _: &()) -> Result<(), BlockError> {
        self.check_armor()?;
        storage::check_efficiency("chargerEfficiency", self.charger_efficiency)
    }

    fn initialize(&mut self, _: &()) {
        let magnitude_v = self.start_armor(self.voltage_initial_v);
        self.energy_j = storage::capacitor_energy_j(self.capacitance_f, magnitude_v);
        self.energy_from_bus_j = 0.0;
        self.power_held_w = 0.0;
        self.evaluate();
    }

    fn discrete_update(&mut self, time: f64, _: &(), log: &mut dyn Log) -> Result<(), BlockError> {
        // The charge from this point needs a bus (checked before the hit changes anything).
        let power_w = self.charger_power_at(self.energy_from_now_j());
        storage::check_bus_voltage(power_w > 0.0, self.bus_voltage_v)?;
        // The hit within this step (IMPACT summary section 8), then the charge from the energy left.
        let factor = self.hit_when_triggered(self.hit, self.latent_fraction, self.energy_j, time, log);
        self.energy_j *= factor * factor;
        self.power_held_w = power_w;
        Ok(())
    }

    fn derivatives(&mut self, _time: f64, _: &()) {
        self.evaluate();
    }

    fn outputs(&mut self, _time: f64, _: &()) {
        self.evaluate();
        // What the charger draws over the step from here, after a hit triggered here.
        self.bus_current_a =
            storage::bus_current_a(self.charger_power_at(self.energy_from_now_j()), self.bus_voltage_v);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{Harness, assert_close};

    type A = Harness<EmArmorDcCharger>;

    fn balance(a: &mut A, e0: f64) -> f64 {
        CHARGER_EFFICIENCY * a.get("energy.fromBus")
            - (a.get("energy") - e0 + a.get("energy.delivered") + a.get("energy.dumped"))
    }

    #[test]
    fn constant_power_charges_from_zero_and_stops_at_the_rating() {
        let mut a = A::init(&[]);
        a.set_bool("charge", true);
        assert_close(a.get("bus.current"), CHARGER_POWER_W / 600.0, 1e-15);
        a.run(1.0, 0.01);
        assert_close(a.get("energy"), 0.95 * CHARGER_POWER_W, 1e-12);
        assert!(!a.get_bool("ready"));
        a.run(3.0, 0.01);
        assert!(a.get_bool("ready"));
        assert!(a.get("energy") <= 500.0e3 + 0.95 * CHARGER_POWER_W * 0.01);
        assert_eq!(a.get("bus.current"), 0.0);
        assert!(a.get("voltage") >= 10.0e3);
        assert!(balance(&mut a, 0.0).abs() < 1e-9 * 500.0e3);
    }

    #[test]
    fn a_hit_leaves_the_latent_voltage_reversed_and_the_recharge_reuses_it() {
        let mut a = A::init(&[("voltageInitial", 10.0e3)]);
        assert!(a.get_bool("ready"));
        a.set_bool("hit", true);
        a.step(0.01);
        a.set_bool("hit", false);
        assert_close(a.get("voltage"), -2.0e3, 1e-14);
        assert_close(a.get("energy.delivered"), 480.0e3, 1e-14);
        // Recharging from -2 kV: |v| rises in the negative polarity, from 20 kJ.
        a.set_bool("charge", true);
        a.run(1.0, 0.01);
        assert_close(a.get("energy"), 20.0e3 + 0.95 * CHARGER_POWER_W, 1e-12);
        assert!(a.get("voltage") < -2.0e3);
        a.run(3.0, 0.01);
        assert!(a.get_bool("ready") && a.get("voltage") <= -10.0e3);
        assert!(balance(&mut a, 500.0e3).abs() < 1e-9 * 500.0e3);
    }

    #[test]
    fn a_hit_triggered_at_a_charged_point_restarts_the_draw_there() {
        let mut a = A::init(&[("voltageInitial", 10.0e3)]);
        a.set_bool("charge", true);
        assert_eq!(a.get("bus.current"), 0.0, "ready: the charger is idle");
        a.set_bool("hit", true);
        assert_close(a.get("bus.current"), CHARGER_POWER_W / 600.0, 1e-15);
        a.step(0.01);
        assert_close(a.get("energy.fromBus"), CHARGER_POWER_W * 0.01, 1e-15);
    }

    #[test]
    fn the_dump_resistor_empties_the_capacitor_with_rc() {
        let mut a = A::init(&[("voltageInitial", 10.0e3)]);
        a.set_bool("dump", true);
        assert_close(a.get("power.dump"), 1.0e8 / 100.0, 1e-14);
        a.run(1.0, 0.01);
        // v = v0 exp(-t / (R C)), R C = 1 s; RK4's error on the exponential,
        // k (k h)^4 / 120 per second with k = 2 / (R C), is 3e-9.
        assert_close(a.get("voltage"), 10.0e3 * (-1.0f64).exp(), 1e-8);
        assert!(balance(&mut a, 500.0e3).abs() < 1e-9 * 500.0e3);
    }

    #[test]
    fn charging_from_a_dead_bus_and_bad_parameters_are_refused() {
        let mut a = A::init(&[("bus.voltage", 0.0)]);
        a.step(0.01);
        a.set_bool("charge", true);
        assert!(a.step_err(0.01).contains("\"bus.voltage\" = 0"));
        assert!(A::init_err(&[("capacitance", 0.0)]).contains("\"capacitance\" = 0"));
        assert!(A::init_err(&[("dumpResistance", 0.0)]).contains("\"dumpResistance\" = 0"));
        assert!(A::init_err(&[("latentFraction", 1.0)]).contains("\"latentFraction\" = 1"));
        assert!(A::init_err(&[("chargerEfficiency", 0.0)]).contains("\"chargerEfficiency\" = 0"));
        assert!(A::init_err(&[("dumpResistance", 0.1)]).contains("integrator.maxStep"));
    }
}
