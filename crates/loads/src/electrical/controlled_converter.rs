//! Controlled Converter (IMPACT Toolbox v3.00 summary, section 7): the
//! full-bridge inverter/rectifier between the DC bus and a machine's dq
//! terminals, with a constant efficiency. It applies the controller's dq
//! voltage commands up to what the bus voltage allows and draws from the
//! bus the current that the machine's power, through the efficiency, takes.
//! The balance is [`super::converter`], shared with the DC-current machine
//! controllers.

use fmu_runtime::block_variables;
use fmu_runtime::{Block, BlockError, DefaultExperiment, Documentation, Equation};

use super::converter;

block_variables! {
    /// dq voltage commands limited by the bus, and the bus current of the machine's power.
    pub struct ControlledConverter {
        /// q-axis stator voltage command (peak phase, Krause's qd0 with the 2/3 factor)
        #[input(name = "vqs.command", unit = "V")]
        vqs_command_v: f64 = 0.0,
        /// d-axis stator voltage command
        #[input(name = "vds.command", unit = "V")]
        vds_command_v: f64 = 0.0,
        /// DC bus voltage, from the block that holds it
        #[input(name = "bus.voltage", unit = "V", min = 0.0)]
        bus_voltage_v: f64 = 600.0,
        /// q-axis stator current of the machine
        #[input(name = "iqs", unit = "A")]
        iqs_a: f64 = 0.0,
        /// d-axis stator current of the machine
        #[input(name = "ids", unit = "A")]
        ids_a: f64 = 0.0,

        /// Constant efficiency, applied in the direction of power flow
        #[parameter(name = "efficiency", unit = "1", min = 0.0, max = 1.0)]
        efficiency: f64 = converter::EFFICIENCY,
        /// Largest modulation as a fraction of space-vector PWM's linear range bus.voltage / sqrt(3)
        #[parameter(name = "modulationMax", unit = "1", min = 0.0, max = 1.0)]
        modulation_max: f64 = converter::MODULATION_MAX,

        /// q-axis voltage applied to the machine
        #[output(name = "vqs", unit = "V")]
        #[depends(vqs_command_v, vds_command_v, bus_voltage_v)]
        vqs_v: f64 = 0.0,
        /// d-axis voltage applied to the machine
        #[output(name = "vds", unit = "V")]
        #[depends(vqs_command_v, vds_command_v, bus_voltage_v)]
        vds_v: f64 = 0.0,
        /// True while the command's magnitude exceeds vLimit and is scaled down to it
        #[output(name = "saturated")]
        #[depends(vqs_command_v, vds_command_v, bus_voltage_v)]
        saturated: bool = false,
        /// Current drawn from the DC bus (negative while the machine feeds the bus)
        #[output(name = "bus.current", unit = "A")]
        #[depends(vqs_command_v, vds_command_v, bus_voltage_v, iqs_a, ids_a)]
        bus_current_a: f64 = 0.0,
        /// Power lost in the converter (>= 0 in both directions)
        #[output(name = "power.loss", unit = "W", display_unit = "kW")]
        #[depends(vqs_command_v, vds_command_v, bus_voltage_v, iqs_a, ids_a)]
        power_loss_w: f64 = 0.0,

        /// Power into the machine, 3/2 (vqs iqs + vds ids)
        #[local(name = "power.machine", unit = "W", display_unit = "kW")]
        machine_power_w: f64 = 0.0,
        /// Largest peak phase voltage, modulationMax * bus.voltage / sqrt(3)
        #[local(name = "voltage.limit", unit = "V")]
        voltage_limit_v: f64 = 0.0,
    }
}

const EQ_LIMIT: Equation = Equation {
    text: "|v*| = sqrt(vqs.command^2 + vds.command^2); (vqs, vds) = (vqs.command, vds.command) * min(1, vLimit / |v*|); \
           saturated = |v*| > vLimit",
    source: "IMPACT summary section 7 (Controlled Converter); the command scaled along its own direction, so the voltage \
             angle is kept (Krause, Wasynczuk, Sudhoff 2002, section 12.9: the output voltage bounded by the DC link)",
};
const EQ_POWER: Equation = Equation {
    text: "power.machine = 3/2 (vqs iqs + vds ids); power.loss = bus.voltage * bus.current - power.machine",
    source: "Krause, Wasynczuk, Sudhoff 2002, section 3.3 (instantaneous power in qd0 variables, non-power-invariant \
             transformation)",
};

impl Block for ControlledConverter {
    const IDENTIFIER: &'static str = "ControlledConverter";
    const DESCRIPTION: &'static str = "Controlled converter: dq voltage commands limited by the DC bus, bus current from the machine power and a constant efficiency";
    const DOCUMENTATION: Documentation = Documentation {
        impact_name: "Controlled Converter",
        purpose: "The full-bridge inverter/rectifier hardware between the DC bus and a machine given in dq \
            quantities (PmsmDq, InductionDq): it applies the dq voltage commands of a machine controller, scaled \
            down along their own direction when their magnitude exceeds what the bus voltage allows (space-vector \
            PWM's linear range times modulationMax), and draws from the bus the current that the machine's power \
            takes through a constant efficiency, applied in the direction of power flow. Harmonics and switching \
            are neglected (steady state, averaged). Bus convention: bus.voltage in from the block that holds it, \
            bus.current out, positive drawing.",
        equations: &[converter::EQ_VOLTAGE_LIMIT, EQ_LIMIT, EQ_POWER, converter::EQ_BALANCE],
        default_data: "Efficiency 0.97 (a notional IGBT bridge of a ~150 kW traction drive at its rated point), \
            modulationMax 0.95; with the notional 600 V bus vLimit = 329.1 V peak phase.",
        limitations: "Constant efficiency, independent of load and switching frequency; averaged (no ripple or \
            harmonics); the machine's currents are inputs, so the machine closes the loop. At bus.voltage = 0 no \
            voltage is applied and no current drawn.",
    };
    const DEFAULT_EXPERIMENT: DefaultExperiment =
        DefaultExperiment { start_time: 0.0, stop_time: 1.0, step_size: 0.01 };

    fmu_runtime::no_tables!();

    fn validate(&self, _: &()) -> Result<(), BlockError> {
        converter::check_efficiency("efficiency", self.efficiency)?;
        converter::check_modulation("modulationMax", self.modulation_max)
    }

    fn outputs(&mut self, _time: f64, _: &()) {
        self.voltage_limit_v = converter::voltage_limit_v(self.modulation_max, self.bus_voltage_v);
        let magnitude_v = self.vqs_command_v.hypot(self.vds_command_v);
        self.saturated = magnitude_v > self.voltage_limit_v;
        let scale = if self.saturated { self.voltage_limit_v / magnitude_v } else { 1.0 };
        self.vqs_v = self.vqs_command_v * scale;
        self.vds_v = self.vds_command_v * scale;
        self.machine_power_w = 1.5 * (self.vqs_v * self.iqs_a + self.vds_v * self.ids_a);
        let dc_power_w = converter::dc_power_w(self.machine_power_w, self.efficiency);
        self.bus_current_a = if self.bus_voltage_v > 0.0 { dc_power_w / self.bus_voltage_v } else { 0.0 };
        self.power_loss_w = dc_power_w - self.machine_power_w;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{Harness, Value};

    type B = Harness<ControlledConverter>;

    #[test]
    fn below_the_limit_the_command_passes_and_the_bus_pays_p_over_eta() {
        let mut b = B::init(&[("vqs.command", 200.0), ("vds.command", -80.0), ("iqs", 300.0), ("ids", -50.0)]);
        assert_eq!((b.get("vqs"), b.get("vds")), (200.0, -80.0));
        assert!(!b.get_bool("saturated"));
        let p = 1.5 * (200.0 * 300.0 + 80.0 * 50.0);
        assert!((b.get("bus.current") - p / 0.97 / 600.0).abs() < 1e-12);
        assert!((b.get("power.loss") - p * (1.0 / 0.97 - 1.0)).abs() < 1e-9);
        // Generating: the bus receives eta P.
        b.set("iqs", -300.0);
        b.set("ids", 50.0);
        assert!((b.get("bus.current") + 0.97 * p / 600.0).abs() < 1e-12);
        assert!(b.get("power.loss") > 0.0);
        assert!((b.get("power.loss") - 0.03 * p).abs() < 1e-9);
    }

    #[test]
    fn beyond_the_limit_the_command_is_scaled_to_it_along_its_direction() {
        let vlim = 0.95 * 600.0 / 3f64.sqrt();
        let mut b = B::init(&[("vqs.command", 400.0), ("vds.command", -300.0)]);
        assert!(b.get_bool("saturated"));
        assert!((b.get("vqs").hypot(b.get("vds")) - vlim).abs() < 1e-12);
        assert!((b.get("vqs") / b.get("vds") - 400.0 / -300.0).abs() < 1e-14);
        assert!((b.get("voltage.limit") - vlim).abs() < 1e-12);
        b.set("bus.voltage", 0.0);
        assert_eq!((b.get("vqs"), b.get("vds"), b.get("bus.current")), (0.0, 0.0, 0.0));
    }

    #[test]
    fn bad_parameters_are_refused_with_their_names() {
        let e = B::init_err_with(&[("efficiency", Value::Real(0.0))]);
        assert!(e.contains("efficiency") && e.contains("(0, 1]"), "{e}");
        let e = B::init_err_with(&[("modulationMax", Value::Real(0.0))]);
        assert!(e.contains("modulationMax"), "{e}");
    }
}
