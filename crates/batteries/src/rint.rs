//! What the two batteries of the IMPACT summary's figure 10 (Battery, BatteryThermalR)
//! share: V0(SOC) behind one resistance, their parameters and variables
//! declared once as groups, and the equations over them. Each block looks
//! up its own unit resistance (R(SOC), or R(T, SOC)) and hands it to
//! `evaluate_rint` with its string and current. Equations in
//! [`crate::cell`] and [`crate::circuit`].

use fmu_runtime::{DefaultExperiment, Equation};

use crate::cell;

pub const DEFAULT_EXPERIMENT: DefaultExperiment =
    DefaultExperiment { start_time: 0.0, stop_time: 600.0, step_size: 1.0 };

/// The equations of a generic battery around its resistance `eq_r` (R(SOC)
/// or R(T, SOC)), in the order the documentation shows them.
pub const fn equations(eq_r: Equation) -> [Equation; 7] {
    [cell::EQ_STRING, cell::EQ_OCV, eq_r, EQ_RINT, cell::EQ_SOC, cell::EQ_ENERGY, cell::EQ_LIMITS]
}

pub const EQ_RINT: Equation = Equation {
    text: "bus.voltage = ocv - R_string * bus.current; power.loss = R_string * bus.current^2",
    source: "IMPACT summary figure 10 (V0(SOC) behind R(SOC)); Kirchhoff's voltage law; Joule's law",
};

fmu_runtime::variable_group! {
    /// The string, the SOC it starts at, the unit data file
    /// (`cell_file_doc` names its tables) and the internal step.
    pub(crate) group parameters(cell_file_doc) {
        use crate::cell::string_size { soc_initial_doc: "State of charge at the start" };
        use crate::cell::file_and_step {
            cell_file_doc: $cell_file_doc,
            max_step: 1.0,
            max_step_doc: "Largest internal RK4 step (coulomb counting at a held current is exact for any step)",
        };
    }
}

fmu_runtime::variable_group! {
    /// The outputs and locals of figure 10: the voltage and the loss depend
    /// on `voltage_depends`; `resistance_doc` says what R is over.
    pub(crate) group variables(voltage_depends, resistance_doc) {
        use crate::cell::terminal {
            voltage_depends: $voltage_depends,
            loss_doc: "Power dissipated in the string resistance",
            energy_depends: (soc),
            energy_doc: "Energy stored above empty: the integral of the string OCV over the charge held",
        };
        use crate::cell::empty_full;
        use crate::cell::soc_rate;
        #[doc = $resistance_doc]
        #[local(name = "resistance", unit = "Ohm", display_unit = "mOhm")]
        resistance_ohm: f64 = 0.0,
        use crate::cell::warnings;
    }
    impl {
        /// The state at the start: the SOC at `soc_initial` (the block's
        /// socInitial), both warnings armed.
        fn start_rint(&mut self, soc_initial: f64) {
            self.soc = soc_initial;
            self.arm_warnings();
        }

        /// Every algebraic variable and the derivative from the SOC and what
        /// the block provides: its `string` (cellsSeries, cellsParallel,
        /// capacity), the current drawn, and the resistance of one unit at
        /// the present state (R(soc), or R(temperature, soc)); allocation-free.
        /// Equations in [`crate::cell`] and [`crate::circuit`], with their sources.
        fn evaluate_rint(
            &mut self,
            ocv: &crate::cell::Ocv,
            string: crate::cell::StringSize,
            current_a: f64,
            unit_resistance_ohm: f64,
        ) {
            self.ocv_v = string.voltage(ocv.eval(self.soc));
            self.resistance_ohm = string.resistance(unit_resistance_ohm);
            let p = crate::circuit::rint(self.ocv_v, self.resistance_ohm, current_a);
            self.voltage_v = p.voltage_v;
            self.power_loss_w = p.loss_w;
            self.energy_j = string.stored_energy(ocv, self.soc);
            self.set_empty_full(self.soc);
            self.der_soc = string.soc_derivative(self.soc, current_a);
        }
    }
}
