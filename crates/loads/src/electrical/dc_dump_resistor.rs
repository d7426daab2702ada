//! DC Dump Resistor (IMPACT Toolbox v3.00 summary, section 7, electrical
//! loads): a power sink that dumps energy from a DC bus through a resistor
//! switched by a chopper. The requested average current is achieved up to
//! the largest the resistor can pass, bus.voltage / resistance at a duty
//! cycle of 1.

use fmu_runtime::block_variables;
use fmu_runtime::{Block, BlockError, DefaultExperiment, Documentation, Equation};

use super::passive;

/// Default resistance: 1.2 Ohm, 300 kW at the notional 600 V bus (500 A at
/// duty cycle 1): both notional 150 kW traction motors braking at full power.
pub const RESISTANCE_OHM: f64 = 1.2;

block_variables! {
    /// A chopper-switched resistor drawing a requested average current from a DC bus.
    pub struct DcDumpResistor {
        /// Requested average current to dump from the bus (0 or less: none)
        #[input(name = "current.command", unit = "A")]
        current_command_a: f64 = 0.0,
        /// DC bus voltage, from the block that holds it
        #[input(name = "bus.voltage", unit = "V", min = 0.0)]
        bus_voltage_v: f64 = 600.0,

        /// Resistance of the dump resistor
        #[parameter(name = "resistance", unit = "Ohm", min = 0.0)]
        resistance_ohm: f64 = RESISTANCE_OHM,

        /// Average current drawn from the bus: the request, up to bus.voltage / resistance (>= 0)
        #[output(name = "bus.current", unit = "A")]
        #[depends(current_command_a, bus_voltage_v)]
        bus_current_a: f64 = 0.0,
        /// Fraction of the time the chopper connects the resistor to the bus (1: the current limit)
        #[output(name = "dutyCycle", unit = "1", display_unit = "%", min = 0.0, max = 1.0)]
        #[depends(current_command_a, bus_voltage_v)]
        duty_cycle: f64 = 0.0,
        /// Power dissipated in the resistor, bus.current * bus.voltage
        #[output(name = "power", unit = "W", display_unit = "kW")]
        #[depends(current_command_a, bus_voltage_v)]
        power_w: f64 = 0.0,
    }
}

const EQ_CHOPPER: Equation = Equation {
    text: "V = max(bus.voltage, 0); dutyCycle = 0 and bus.current = 0 if current.command <= 0; dutyCycle = 1 and \
           bus.current = V / resistance if current.command * resistance >= V (the limit); else \
           dutyCycle = current.command * resistance / V and bus.current = current.command",
    source: "IMPACT summary section 7 (DC Dump Resistor: the requested average current is achieved except above the limit, \
             the current at a duty cycle of 1.0); the average current of a resistor switched onto V for a fraction \
             D of the period, D V / R (Mohan, Undeland, Robbins, Power Electronics, 3rd ed. 2003, section 7-3, \
             the step-down chopper's averaged output)",
};
const EQ_POWER: Equation = Equation {
    text: "power = bus.current * V (= dutyCycle * V^2 / resistance)",
    source: "Joule's law averaged over the switching period: the resistor dissipates V^2 / R while connected, for a \
             fraction dutyCycle of the time; P = V I at the bus (definition of electric power)",
};

impl Block for DcDumpResistor {
    const IDENTIFIER: &'static str = "DcDumpResistor";
    const DESCRIPTION: &'static str =
        "DC dump resistor: a chopper-switched resistor drawing the requested current up to bus.voltage / resistance";
    const DOCUMENTATION: Documentation = Documentation {
        impact_name: "DC Dump Resistor",
        purpose: "A power sink for dumping energy from a DC bus (regenerative braking, a full battery). A chopper \
            switch connects the resistor to the bus for the fraction dutyCycle of each period, so the requested \
            average current is achieved, except when it exceeds the largest current possible, bus.voltage / \
            resistance at a duty cycle of 1. The block outputs the current it draws (bus convention: positive \
            drawing), the duty cycle and the power dissipated.",
        equations: &[EQ_CHOPPER, EQ_POWER],
        default_data: "Resistance 1.2 Ohm: 300 kW and 500 A at duty cycle 1 on the notional 600 V bus, enough to \
            absorb both notional 150 kW traction motors braking at full power. Made up for this project, not \
            measured data.",
        limitations: "Averaged over the switching period (no ripple); the resistance does not change with \
            temperature and there is no thermal model or energy rating. A resistor only draws: a negative \
            current.command draws nothing, and so does a bus at or below 0 V (dutyCycle 1 while a current is \
            asked for there, the chopper fully on).",
    };
    const DEFAULT_EXPERIMENT: DefaultExperiment =
        DefaultExperiment { start_time: 0.0, stop_time: 1.0, step_size: 0.01 };

    fmu_runtime::no_tables!();

    fn validate(&self, _: &()) -> Result<(), BlockError> {
        passive::check_resistance("resistance", self.resistance_ohm)
    }

    fn outputs(&mut self, _time: f64, _: &()) {
        let voltage_v = self.bus_voltage_v.max(0.0);
        if self.current_command_a <= 0.0 {
            self.duty_cycle = 0.0;
            self.bus_current_a = 0.0;
        } else if self.current_command_a * self.resistance_ohm >= voltage_v {
            // At the limit (also every request on a dead bus): the chopper fully on.
            self.duty_cycle = 1.0;
            self.bus_current_a = voltage_v / self.resistance_ohm;
        } else {
            // Here voltage_v > current.command * resistance > 0: the division is defined.
            self.duty_cycle = self.current_command_a * self.resistance_ohm / voltage_v;
            self.bus_current_a = self.current_command_a;
        }
        self.power_w = self.bus_current_a * voltage_v;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{Harness, assert_close};

    type R = Harness<DcDumpResistor>;

    #[test]
    fn below_the_limit_the_request_is_drawn_at_a_partial_duty_cycle() {
        let mut r = R::init(&[("current.command", 200.0)]);
        assert_eq!(r.get("bus.current"), 200.0);
        assert_close(r.get("dutyCycle"), 200.0 * 1.2 / 600.0, 1e-15);
        assert_close(r.get("power"), 200.0 * 600.0, 1e-15);
        // The averaged chopper: D V^2 / R is the same power.
        assert_close(r.get("dutyCycle") * 600.0 * 600.0 / 1.2, r.get("power"), 1e-14);
    }

    #[test]
    fn above_the_limit_the_current_is_v_over_r_at_duty_cycle_1() {
        let mut r = R::init(&[("current.command", 900.0), ("bus.voltage", 540.0)]);
        assert_eq!(r.get("dutyCycle"), 1.0);
        assert_close(r.get("bus.current"), 540.0 / 1.2, 1e-15);
        assert_close(r.get("power"), 540.0 * 540.0 / 1.2, 1e-14);
        // Exactly at the limit: duty cycle 1, the request.
        r.set("current.command", 450.0);
        assert_eq!(r.get("dutyCycle"), 1.0);
        assert_close(r.get("bus.current"), 450.0, 1e-15);
    }

    #[test]
    fn p_equals_i_v_to_1e_9_over_a_sweep() {
        let mut r = R::init(&[("resistance", 2.7)]);
        for i in [-10.0, 0.0, 1e-9, 3.0, 150.0, 222.2, 1e4] {
            for v in [1e-6, 28.0, 600.0, 800.0] {
                r.set("current.command", i);
                r.set("bus.voltage", v);
                r.step(0.01);
                let (ib, d, p) = (r.get("bus.current"), r.get("dutyCycle"), r.get("power"));
                assert!((p - ib * v).abs() <= 1e-9 * p.abs().max(1e-300), "{i} {v}");
                assert!((0.0..=1.0).contains(&d) && ib >= 0.0 && ib <= v / 2.7 * (1.0 + 1e-15));
                assert!((ib - d * v / 2.7).abs() <= 1e-9 * ib.max(1e-300), "{i} {v}: I = D V / R");
                if i > 0.0 {
                    assert_close(ib, i.min(v / 2.7), 1e-15);
                }
            }
        }
    }

    #[test]
    fn a_dead_bus_and_a_negative_request_draw_nothing() {
        let mut r = R::init(&[("current.command", 100.0), ("bus.voltage", 0.0)]);
        assert_eq!((r.get("bus.current"), r.get("dutyCycle"), r.get("power")), (0.0, 1.0, 0.0));
        r.set("bus.voltage", -20.0);
        assert_eq!((r.get("bus.current"), r.get("power")), (0.0, 0.0));
        r.set("current.command", -5.0);
        r.set("bus.voltage", 600.0);
        assert_eq!((r.get("bus.current"), r.get("dutyCycle"), r.get("power")), (0.0, 0.0, 0.0));
    }

    #[test]
    fn bad_resistances_are_refused_with_their_names() {
        let e = R::init_err(&[("resistance", 0.0)]);
        assert!(e.contains("\"resistance\" = 0 is invalid") && e.contains("> 0 Ohm"), "{e}");
        let e = R::init_err(&[("resistance", -1.0)]);
        assert!(e.contains("resistance"), "{e}");
    }
}
