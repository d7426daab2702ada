//! What the two electromagnetic-armor blocks share (IMPACT summary section 8): the
//! capacitor that drives the armor, discharged on a hit with a latent
//! negative voltage left by the inductive current late in the discharge,
//! reused by the next charge in the polarity the discharge left; the dump
//! resistor that empties it while `dump` is true; and their ports,
//! parameters and bookkeeping, declared once as variable groups that
//! EmArmorDcCharger and EmArmor splice into their declarations. The two
//! differ in how the capacitor is charged (a constant-power DC-DC charger
//! from the bus, or a current from another block) and so in their state
//! (the stored energy, or the voltage magnitude); the equations over the
//! common variables are the groups' methods, written once here.
//!
//! Sources: IMPACT summary section 8 ("Electromagnetic Armor with DC Bus-Based
//! Charger": a capacitor discharged when the armor is triggered, a latent
//! negative voltage from inductive current flow reused by reversing the
//! charger's polarity, a discharge circuit insensitive to polarity, a dump
//! resistor usable at any time; "Electromagnetic Armor": the same, the
//! charging current pulled from another model); the capacitor W = C v^2 / 2
//! and its discharge through a resistor C dv/dt = -v / R, v(t) = v0
//! exp(-t / (R C)) (Hayt, Kemmerly, Durbin, "Engineering Circuit Analysis",
//! 8th ed., 2012, sections 7.1 and 8.1).

use fmu_runtime::{BlockError, Equation, variable_group};

/// Default capacitance: 10 mF, 500 kJ at the rated 10 kV.
pub const CAPACITANCE_F: f64 = 0.01;
/// Default rated voltage: 10 kV.
pub const VOLTAGE_RATED_V: f64 = 10.0e3;
/// Default share of the voltage left, reversed, after a discharge: 0.2
/// (4 % of the energy).
pub const LATENT_FRACTION: f64 = 0.2;
/// Default dump resistance: 100 Ohm, R C = 1 s (1 MW at 10 kV).
pub const DUMP_RESISTANCE_OHM: f64 = 100.0;

/// The energy a hit delivers out of `energy_j` and the factor on the
/// voltage magnitude it leaves, latentFraction (IMPACT summary section 8): the
/// capacitor is left at -latentFraction times its voltage, so with
/// W = C v^2 / 2 it keeps latentFraction^2 of its energy.
#[inline]
pub fn hit_delivered_j(energy_j: f64, latent_fraction: f64) -> f64 {
    energy_j * (1.0 - latent_fraction * latent_fraction)
}

pub const EQ_HIT: Equation = Equation {
    text: "at a communication point with hit = true: v' = -latentFraction * v (polarity reversed), energy' = \
           latentFraction^2 * energy, energy delivered to the armor = (1 - latentFraction^2) * energy",
    source: "IMPACT summary section 8 (the capacitor discharged when the armor is triggered, a latent negative voltage left \
             by inductive current flow late in the discharge); W = C v^2 / 2 (Hayt, Kemmerly, Durbin 2012, \
             section 7.1)",
};
pub const EQ_RECHARGE: Equation = Equation {
    text: "the charge raises |v| in the polarity the last hit left (the latent energy reused); voltage = polarity * \
           |v|; ready = energy >= capacitance * voltageRated^2 / 2",
    source: "IMPACT summary section 8 (the latent voltage reused by reversing the polarity of the charging circuit, the \
             discharge circuit insensitive to polarity)",
};
pub const EQ_DUMP: Equation = Equation {
    text: "while dump: power.dump = v^2 / dumpResistance = 2 energy / (dumpResistance * capacitance), taken from \
           the stored energy (C dv/dt = -v / R)",
    source: "IMPACT summary section 8 (a dump resistor to dump the stored energy at any time); the RC discharge (Hayt, \
             Kemmerly, Durbin 2012, section 8.1)",
};
pub const LIMITATIONS: &str = "The hit is instantaneous: applied at the communication point where `hit` is true, \
    before the step is integrated, and the outputs show it at the end of that step; a trigger held true for \
    several steps discharges once per step. The discharge's waveform and the armor's launcher are not modelled: \
    the energy delivered is what the capacitor gives up. A linear capacitor without leakage; the dump resistor \
    is switched in for whole steps.";

variable_group! {
    /// The hit trigger and the dump switch.
    pub(crate) group armor_switches {
        /// Trigger: at a communication point where it is true, the capacitor discharges into the armor within that step
        #[input(name = "hit")]
        hit: bool = false,
        /// While true, the capacitor discharges through the dump resistor
        #[input(name = "dump")]
        dump: bool = false,
    }
}

variable_group! {
    /// The capacitor, the latent voltage, the dump resistor and the
    /// integrator; `charger` is the block's own charger parameters (spliced
    /// after voltageRated).
    pub(crate) group armor_parameters(charger) {
        /// Capacitance of the armor's capacitor
        #[parameter(name = "capacitance", unit = "F", min = 0.0)]
        capacitance_f: f64 = crate::armor::CAPACITANCE_F,
        /// Rated capacitor voltage magnitude (ready when reached)
        #[parameter(name = "voltageRated", unit = "V", display_unit = "kV", min = 0.0)]
        voltage_rated_v: f64 = crate::armor::VOLTAGE_RATED_V,
        $charger
        /// Fraction of the voltage left, reversed, after a discharge (0 <= latentFraction < 1)
        #[parameter(name = "latentFraction", unit = "1", min = 0.0, max = 1.0)]
        latent_fraction: f64 = crate::armor::LATENT_FRACTION,
        /// Resistance of the dump resistor
        #[parameter(name = "dumpResistance", unit = "Ohm", min = 0.0)]
        dump_resistance_ohm: f64 = crate::armor::DUMP_RESISTANCE_OHM,
        /// Capacitor voltage at the start (signed: negative for a latent voltage)
        #[parameter(name = "voltageInitial", unit = "V", display_unit = "kV")]
        voltage_initial_v: f64 = 0.0,
        /// Largest internal RK4 step
        #[parameter(name = "integrator.maxStep", unit = "s", min = 1e-9)]
        max_step_s: f64 = 0.01,
    }
    impl {
        /// The energy at the rated voltage, C voltageRated^2 / 2.
        #[inline]
        fn energy_rated_j(&self) -> f64 {
            crate::storage::capacitor_energy_j(self.capacitance_f, self.voltage_rated_v)
        }

        /// The checks of the capacitor, the latent fraction and the dump
        /// resistor, naming the parameter at fault.
        fn check_armor(&self) -> Result<(), fmu_runtime::BlockError> {
            crate::storage::check_positive("capacitance", self.capacitance_f, "must be > 0 (C dv/dt = i)")?;
            crate::storage::check_positive("voltageRated", self.voltage_rated_v, "must be > 0 (ready when |v| reaches it)")?;
            crate::armor::check_latent_fraction(self.latent_fraction)?;
            crate::storage::check_positive(
                "dumpResistance",
                self.dump_resistance_ohm,
                "must be > 0 (the dump power is v^2 / dumpResistance)",
            )?;
            // The stored energy decays at 2 / (R C) while dumping.
            crate::storage::check_rk4_step(
                self.max_step_s,
                2.0 / (self.dump_resistance_ohm * self.capacitance_f),
                "too large for the dump resistor's time constant (RK4 needs maxStep * 2 / (dumpResistance * \
                 capacitance) <= 2); lower it",
            )
        }

        /// The dump power at the stored energy `energy_j` with the block's
        /// `dump` switch: v^2 / R = 2 E / (R C) while dump is true.
        #[inline]
        fn dump_power_w(&self, dump: bool, energy_j: f64) -> f64 {
            if dump { 2.0 * energy_j / (self.dump_resistance_ohm * self.capacitance_f) } else { 0.0 }
        }
    }
}

/// latentFraction in [0, 1): a discharge gives up energy.
pub fn check_latent_fraction(latent_fraction: f64) -> Result<(), BlockError> {
    if (0.0..1.0).contains(&latent_fraction) {
        Ok(())
    } else {
        Err(BlockError::InvalidParameter {
            name: "latentFraction",
            value: latent_fraction,
            reason: "must be in [0, 1) (a discharge leaves less voltage than it found)",
        })
    }
}

variable_group! {
    /// The outputs: `state` is the block's state, `dump_depends` what the
    /// dump power depends on, `charger_output` the block's own outputs
    /// (spliced before power.dump).
    pub(crate) group armor_outputs(state, dump_depends, charger_output) {
        /// Capacitor voltage, signed: negative after a discharge from a positive one (the latent voltage)
        #[output(name = "voltage", unit = "V", display_unit = "kV")]
        #[depends $state]
        voltage_v: f64 = 0.0,
        /// Stored energy, capacitance * voltage^2 / 2
        #[output(name = "energy", unit = "J", display_unit = "kJ", min = 0.0)]
        #[depends $state]
        energy_j: f64 = 0.0,
        /// True once |voltage| has reached voltageRated
        #[output(name = "ready")]
        #[depends $state]
        ready: bool = false,
        $charger_output
        /// Power dissipated in the dump resistor, voltage^2 / dumpResistance while dump is true
        #[output(name = "power.dump", unit = "W", display_unit = "kW")]
        #[depends $dump_depends]
        power_dump_w: f64 = 0.0,
    }
    impl {
        /// The common outputs from the voltage magnitude `magnitude_v` and
        /// the stored energy `energy_j` (the two are C |v|^2 / 2 apart; each
        /// block passes its state and the other from it), in the
        /// bookkeeping's `polarity`, ready at the parameters'
        /// `energy_rated_j`, with the dump power `power_dump_w`.
        #[inline]
        fn set_armor_outputs(
            &mut self,
            polarity: f64,
            magnitude_v: f64,
            energy_j: f64,
            energy_rated_j: f64,
            power_dump_w: f64,
        ) {
            self.voltage_v = polarity * magnitude_v;
            self.energy_j = energy_j;
            self.ready = energy_j >= energy_rated_j * (1.0 - crate::storage::ENERGY_TOLERANCE);
            self.power_dump_w = power_dump_w;
        }
    }
}

variable_group! {
    /// The polarity and the energy bookkeeping, with the equations the two
    /// blocks share.
    pub(crate) group armor_bookkeeping {
        /// Sign of the voltage the charge raises: reversed by every discharge of a charged capacitor
        #[local(name = "polarity", unit = "1", variability = Some(fmu_runtime::variables::Variability::Discrete))]
        polarity: f64 = 1.0,
        /// Energy dissipated in the dump resistor since the start (a continuous state)
        #[local(name = "energy.dumped", unit = "J", display_unit = "kJ")]
        energy_dumped_j: f64 = 0.0,
        /// Dump power, power.dump
        #[local(name = "der(energy.dumped)", unit = "W", derivative_of = "energy.dumped")]
        der_energy_dumped_w: f64 = 0.0,
        /// Sum of the energy delivered to the armor by every hit so far
        #[local(name = "energy.delivered", unit = "J", display_unit = "kJ",
                variability = Some(fmu_runtime::variables::Variability::Discrete))]
        energy_delivered_j: f64 = 0.0,
    }
    impl {
        /// The start at the block's voltageInitial `voltage_initial_v`: its
        /// polarity, nothing delivered or dumped yet; returns the voltage
        /// magnitude at the start.
        #[inline]
        fn start_armor(&mut self, voltage_initial_v: f64) -> f64 {
            self.polarity = if voltage_initial_v < 0.0 { -1.0 } else { 1.0 };
            self.energy_dumped_j = 0.0;
            self.energy_delivered_j = 0.0;
            voltage_initial_v.abs()
        }

        /// At a communication point where the block's `hit` is true (IMPACT
        /// summary section 8): the capacitor holding `energy_j` discharges
        /// into the armor, leaving `latent_fraction` (latentFraction) of its
        /// voltage reversed. Returns the factor on the voltage magnitude (1
        /// without a hit), for the block to apply to its state.
        #[inline]
        fn hit_when_triggered(
            &mut self,
            hit: bool,
            latent_fraction: f64,
            energy_j: f64,
            time: f64,
            log: &mut dyn fmu_runtime::Log,
        ) -> f64 {
            if !hit {
                return 1.0;
            }
            let delivered_j = crate::armor::hit_delivered_j(energy_j, latent_fraction);
            self.energy_delivered_j += delivered_j;
            if energy_j > 0.0 {
                // The latent voltage is of the opposite sign; the next charge reuses it.
                self.polarity = -self.polarity;
            }
            log.event(format_args!(
                "{}: hit at t = {time} s, {delivered_j} J delivered to the armor",
                <Self as fmu_runtime::Block>::IDENTIFIER
            ));
            latent_fraction
        }

        /// The dump power `power_dump_w` (power.dump) is the rate the
        /// dumped energy grows at.
        #[inline]
        fn account_dump_power(&mut self, power_dump_w: f64) {
            self.der_energy_dumped_w = power_dump_w;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_hit_delivers_all_but_the_latent_energy() {
        assert!((hit_delivered_j(500.0e3, 0.2) - 480.0e3).abs() < 1e-9);
        assert_eq!(hit_delivered_j(500.0e3, 0.0), 500.0e3);
    }

    #[test]
    fn the_latent_fraction_is_checked() {
        check_latent_fraction(0.0).unwrap();
        assert!(check_latent_fraction(1.0).unwrap_err().to_string().contains("\"latentFraction\" = 1"));
    }
}
