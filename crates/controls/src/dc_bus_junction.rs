//! DC Bus Junction (IMPACT-FMU controls library; the demonstration
//! vehicle's sample control system): the node of a DC bus. An FMI input takes one connection, so
//! the voltage-holding block of a bus (Battery, PulseBattery,
//! FilterCapacitor: `bus.current` in, `bus.voltage` out) cannot take the
//! currents of several loads itself; this block takes up to eight of them
//! and hands on their sum (Kirchhoff's current law). Every bus block's
//! `bus.current` (positive drawing, negative feeding, the convention of
//! docs/conventions.md) goes to one `loadN.current`; an unconnected input stays
//! at its start value 0. The bus voltage is not passed through: every block
//! on the bus takes it straight from the block that holds it (an output may
//! feed any number of inputs).
//!
//! No state, no parameter: the output is the sum of the inputs at every
//! point (direct feedthrough), so a junction adds no delay to the bus.

use fmu_runtime::block_variables;
use fmu_runtime::{Block, DefaultExperiment, Documentation, Equation};

block_variables! {
    /// The node of a DC bus: the sum of up to eight load currents.
    pub struct DcBusJunction {
        /// Current drawn from the bus by load 1 (its bus.current; negative when it feeds the bus)
        #[input(name = "load1.current", unit = "A")]
        load1_current_a: f64 = 0.0,
        /// Current drawn from the bus by load 2 (0 when unconnected)
        #[input(name = "load2.current", unit = "A")]
        load2_current_a: f64 = 0.0,
        /// Current drawn from the bus by load 3 (0 when unconnected)
        #[input(name = "load3.current", unit = "A")]
        load3_current_a: f64 = 0.0,
        /// Current drawn from the bus by load 4 (0 when unconnected)
        #[input(name = "load4.current", unit = "A")]
        load4_current_a: f64 = 0.0,
        /// Current drawn from the bus by load 5 (0 when unconnected)
        #[input(name = "load5.current", unit = "A")]
        load5_current_a: f64 = 0.0,
        /// Current drawn from the bus by load 6 (0 when unconnected)
        #[input(name = "load6.current", unit = "A")]
        load6_current_a: f64 = 0.0,
        /// Current drawn from the bus by load 7 (0 when unconnected)
        #[input(name = "load7.current", unit = "A")]
        load7_current_a: f64 = 0.0,
        /// Current drawn from the bus by load 8 (0 when unconnected)
        #[input(name = "load8.current", unit = "A")]
        load8_current_a: f64 = 0.0,

        /// Net current drawn from the bus by all the loads, the sum of load1.current .. load8.current (to the voltage-holding block's bus.current)
        #[output(name = "bus.current", unit = "A")]
        #[depends(load1_current_a, load2_current_a, load3_current_a, load4_current_a,
                  load5_current_a, load6_current_a, load7_current_a, load8_current_a)]
        bus_current_a: f64 = 0.0,
    }
}

const EQ_KCL: Equation = Equation {
    text: "bus.current = load1.current + load2.current + ... + load8.current (each positive drawing from the bus, \
           negative feeding it; an unconnected input is 0)",
    source: "Kirchhoff's current law at a node (C. Alexander, M. Sadiku, Fundamentals of Electric Circuits, 5th ed. \
             (2013), section 2.4); the bus convention of docs/conventions.md",
};

impl DcBusJunction {
    /// Kirchhoff's current law: what leaves the node towards the loads is
    /// what the voltage-holding block must supply. Summed left to right, so
    /// the result does not depend on anything but the inputs' order.
    #[inline]
    fn net_current_a(&self) -> f64 {
        self.load1_current_a
            + self.load2_current_a
            + self.load3_current_a
            + self.load4_current_a
            + self.load5_current_a
            + self.load6_current_a
            + self.load7_current_a
            + self.load8_current_a
    }
}

impl Block for DcBusJunction {
    const IDENTIFIER: &'static str = "DcBusJunction";
    const DESCRIPTION: &'static str = "DC bus junction: the currents of up to eight loads summed into the one bus.current of the voltage-holding block";
    const DOCUMENTATION: Documentation = Documentation {
        impact_name: "none (IMPACT-FMU controls library, for the demonstration vehicle)",
        purpose: "The node of a DC bus. In a master an input takes exactly one connection, so the block that \
            holds the bus voltage (Battery, PulseBattery, FilterCapacitor: bus.current in, bus.voltage out) \
            cannot take the currents of several loads itself. Connect each bus block's bus.current output \
            (positive drawing, negative feeding the bus: a motor, the generator, the PFN charger, a converter) \
            to one of load1.current .. load8.current and this block's bus.current to the voltage-holding block's \
            bus.current. Unconnected inputs stay at 0. The bus voltage is not passed through: every block takes \
            it straight from the voltage-holding block. Junctions stack: one junction's bus.current may be \
            another's load input, for buses of more than eight loads.",
        equations: &[EQ_KCL],
        default_data: "None: the block has no parameter; every input starts at 0 A.",
        limitations: "An ideal node: no resistance, no capacitance, no current limit, no delay (direct \
            feedthrough; the sum is formed at every communication point from the currents set there). The \
            currents are summed in floating point, so the balance holds to rounding (a relative 1e-16 of the \
            largest current per term).",
    };
    const DEFAULT_EXPERIMENT: DefaultExperiment =
        DefaultExperiment { start_time: 0.0, stop_time: 10.0, step_size: 0.01 };

    fmu_runtime::no_tables!();

    fn outputs(&mut self, _time: f64, _: &()) {
        self.bus_current_a = self.net_current_a();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::Harness;

    type J = Harness<DcBusJunction>;

    const LOADS: [&str; 8] = [
        "load1.current",
        "load2.current",
        "load3.current",
        "load4.current",
        "load5.current",
        "load6.current",
        "load7.current",
        "load8.current",
    ];

    #[test]
    fn the_declaration_has_eight_load_inputs_a_real_first_and_one_output_fed_through() {
        let info = fmu_runtime::describe::<DcBusJunction>().unwrap();
        let inputs: Vec<&str> = info
            .variables
            .iter()
            .filter(|v| v.spec.causality == fmu_runtime::variables::Causality::Input)
            .map(|v| v.spec.name)
            .collect();
        assert_eq!(inputs, LOADS);
        let out = info.variable("bus.current").unwrap();
        let load_vrs: Vec<u32> = LOADS.iter().map(|n| J::vr(n)).collect();
        assert_eq!(out.depends_on, load_vrs, "direct feedthrough from every load");
        assert!(J::state_names().is_empty());
    }

    #[test]
    fn the_output_is_the_sum_of_the_loads_at_every_point() {
        let mut j = J::init(&[]);
        assert_eq!(j.get("bus.current"), 0.0);
        // Two motors drawing, the generator feeding, the PFN charger drawing.
        j.set("load1.current", 210.5);
        j.set("load2.current", 190.25);
        j.set("load3.current", -480.0);
        j.set("load4.current", 437.0);
        // Direct feedthrough: the sum is there before any step.
        assert_eq!(j.get("bus.current"), 210.5 + 190.25 - 480.0 + 437.0);
        j.step(0.01);
        assert_eq!(j.get("bus.current"), 357.75);
        for (k, name) in LOADS.iter().enumerate() {
            j.set(name, (k + 1) as f64);
        }
        assert_eq!(j.get("bus.current"), 36.0);
        j.step(0.01);
        assert_eq!(j.get("bus.current"), 36.0);
    }

    #[test]
    fn unconnected_loads_count_zero_and_junctions_stack() {
        // Twelve loads on two junctions: the second's output into the first.
        let currents: Vec<f64> = (0..12).map(|k| 10.0 * k as f64 - 35.0).collect();
        let mut inner = J::init(&[]);
        for (name, &i) in LOADS.iter().zip(&currents[8..]) {
            inner.set(name, i);
        }
        let mut outer = J::init(&[]);
        for (name, &i) in LOADS.iter().zip(&currents[..7]) {
            outer.set(name, i);
        }
        outer.set("load8.current", inner.get("bus.current"));
        let total: f64 = currents[..7].iter().sum::<f64>() + currents[8..].iter().sum::<f64>();
        assert!((outer.get("bus.current") - total).abs() <= 1e-12 * total.abs().max(1.0));
    }
}
