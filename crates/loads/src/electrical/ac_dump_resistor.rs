//! Three-Phase AC Dump Resistor (IMPACT Toolbox v3.00 summary, section 7,
//! electrical loads): a power sink on a three-phase AC bus for regenerative
//! braking, three equal resistors in wye behind AC switches. The requested
//! rms current is achieved up to the largest the resistors pass with the
//! switches fully on: the phase voltage over the resistance.

use fmu_runtime::block_variables;
use fmu_runtime::{Block, BlockError, DefaultExperiment, Documentation, Equation};

use super::passive;

/// Default resistance per phase: 1.0 Ohm in wye, 160 kW and 231 A rms at
/// the notional 400 V rms line-to-line AC bus (an inverter on the 600 V DC bus).
pub const RESISTANCE_OHM: f64 = 1.0;
/// Default voltage: 400 V rms line-to-line (as AcAcConverter's high bus).
pub const VOLTAGE_V: f64 = 400.0;

/// sqrt(3): the line-to-line over the line-to-neutral voltage of a balanced
/// three-phase system.
const SQRT_3: f64 = 1.732_050_807_568_877_2;

block_variables! {
    /// Three wye resistors drawing a requested rms current from a three-phase AC bus.
    pub struct AcDumpResistor {
        /// Requested rms line current to dump from the bus (0 or less: none)
        #[input(name = "current.command", unit = "A")]
        current_command_a: f64 = 0.0,
        /// Rms line-to-line voltage of the AC bus, from the block that holds it
        #[input(name = "voltage", unit = "V", min = 0.0)]
        voltage_v: f64 = VOLTAGE_V,

        /// Resistance of each of the three resistors (per phase, wye connected)
        #[parameter(name = "resistance", unit = "Ohm", min = 0.0)]
        resistance_ohm: f64 = RESISTANCE_OHM,

        /// Rms line current drawn: the request, up to voltage / (sqrt(3) resistance) (>= 0)
        #[output(name = "current", unit = "A")]
        #[depends(current_command_a, voltage_v)]
        current_a: f64 = 0.0,
        /// Power dissipated in the three resistors, 3 current^2 resistance
        #[output(name = "power", unit = "W", display_unit = "kW")]
        #[depends(current_command_a, voltage_v)]
        power_w: f64 = 0.0,

        /// Largest rms line current, with the switches fully on: voltage / (sqrt(3) resistance)
        #[local(name = "current.limit", unit = "A")]
        current_limit_a: f64 = 0.0,
    }
}

const EQ_LIMIT: Equation = Equation {
    text: "current.limit = max(voltage, 0) / (sqrt(3) resistance); current = min(max(current.command, 0), current.limit)",
    source: "IMPACT summary section 7 (Three-Phase AC Dump Resistor: the requested rms current is achieved except above the \
             limit from the line-to-line rms voltage and the resistance); Ohm's law on each wye phase at the phase \
             voltage V_LL / sqrt(3) of a balanced system (J. Grainger, W. Stevenson, Power System Analysis, \
             McGraw-Hill 1994, section 2.9)",
};
const EQ_POWER: Equation = Equation {
    text: "power = 3 current^2 resistance (at the limit: voltage^2 / resistance = sqrt(3) voltage current)",
    source: "Joule's law in each of the three phases, with the rms current (definition of rms: the mean power in \
             R is I_rms^2 R for any waveform)",
};

impl Block for AcDumpResistor {
    const IDENTIFIER: &'static str = "AcDumpResistor";
    const DESCRIPTION: &'static str = "Three-phase AC dump resistor: wye resistors drawing the requested rms current \
        up to voltage / (sqrt(3) resistance)";
    const DOCUMENTATION: Documentation = Documentation {
        impact_name: "Three-Phase AC Dump Resistor",
        purpose: "A power sink on a balanced three-phase AC bus, for regenerative braking: three equal resistors \
            in wye behind AC switches. The requested rms line current is achieved, except when it exceeds the \
            largest current possible, the phase voltage over the resistance with the switches fully on. The block \
            outputs the rms line current it draws and the power it dissipates.",
        equations: &[EQ_LIMIT, EQ_POWER],
        default_data: "Resistance 1.0 Ohm per phase, wye: 231 A rms and 160 kW at the notional 400 V rms \
            line-to-line AC bus (an inverter on the 600 V DC bus), about one notional 150 kW traction motor \
            braking at full power. Made up for this project, not measured data.",
        limitations: "Balanced phases; the switching that holds the current below the limit is not modelled (the \
            rms current is the request; the power then is 3 I^2 R, not sqrt(3) V I); the resistance does not \
            change with temperature, no thermal model or rating. A resistor only draws: a negative request draws \
            nothing, and so does a bus at or below 0 V.",
    };
    const DEFAULT_EXPERIMENT: DefaultExperiment =
        DefaultExperiment { start_time: 0.0, stop_time: 1.0, step_size: 0.01 };

    fmu_runtime::no_tables!();

    fn validate(&self, _: &()) -> Result<(), BlockError> {
        passive::check_resistance("resistance", self.resistance_ohm)
    }

    fn outputs(&mut self, _time: f64, _: &()) {
        // resistance > 0 (validated): the division is defined.
        self.current_limit_a = self.voltage_v.max(0.0) / (SQRT_3 * self.resistance_ohm);
        self.current_a = self.current_command_a.max(0.0).min(self.current_limit_a);
        self.power_w = 3.0 * self.current_a * self.current_a * self.resistance_ohm;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{Harness, assert_close};

    type R = Harness<AcDumpResistor>;

    #[test]
    fn the_constant_is_sqrt_3() {
        assert_eq!(SQRT_3, 3f64.sqrt());
    }

    #[test]
    fn below_the_limit_the_request_is_drawn() {
        let mut r = R::init(&[("current.command", 100.0)]);
        assert_eq!(r.get("current"), 100.0);
        assert_close(r.get("power"), 3.0 * 100.0 * 100.0 * 1.0, 1e-15);
        assert_close(r.get("current.limit"), 400.0 / 3f64.sqrt(), 1e-15);
    }

    #[test]
    fn at_the_limit_the_switches_are_fully_on_and_p_is_sqrt3_v_i() {
        let mut r = R::init(&[("current.command", 1000.0), ("voltage", 440.0), ("resistance", 0.8)]);
        let limit = 440.0 / (3f64.sqrt() * 0.8);
        assert_close(r.get("current"), limit, 1e-15);
        // Fully on: each phase sees V_LL / sqrt(3), so P = V_LL^2 / R = sqrt(3) V_LL I, to 1e-9.
        let p = r.get("power");
        assert!((p - 440.0 * 440.0 / 0.8).abs() <= 1e-9 * p);
        assert!((p - 3f64.sqrt() * 440.0 * r.get("current")).abs() <= 1e-9 * p);
    }

    #[test]
    fn p_equals_3_i2_r_and_never_above_sqrt3_v_i_over_a_sweep() {
        let mut r = R::init(&[("resistance", 2.0)]);
        for i in [-3.0, 0.0, 1e-6, 50.0, 115.0, 116.0, 5e3] {
            for v in [1e-3, 208.0, 400.0] {
                r.set("current.command", i);
                r.set("voltage", v);
                r.step(0.01);
                let (ia, p) = (r.get("current"), r.get("power"));
                assert!((p - 3.0 * ia * ia * 2.0).abs() <= 1e-9 * p.max(1e-300));
                assert!(p <= 3f64.sqrt() * v * ia * (1.0 + 1e-12), "{i} {v}");
                assert_close(ia, i.max(0.0).min(v / (3f64.sqrt() * 2.0)), 1e-15);
            }
        }
    }

    #[test]
    fn a_dead_bus_draws_nothing_and_bad_resistance_is_refused() {
        let mut r = R::init(&[("current.command", 100.0), ("voltage", 0.0)]);
        assert_eq!((r.get("current"), r.get("power")), (0.0, 0.0));
        r.set("voltage", -400.0);
        assert_eq!((r.get("current"), r.get("power")), (0.0, 0.0));
        let e = R::init_err(&[("resistance", 0.0)]);
        assert!(e.contains("\"resistance\" = 0 is invalid"), "{e}");
    }
}
