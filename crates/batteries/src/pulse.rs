//! What the three pulse batteries (IMPACT summary figures 11 and 12) share: the
//! string's elements looked up at the present temperature and SOC, the
//! whole operating point from the two states, and the parameter checks;
//! their variables, declared once as groups (over those of [`crate::cell`]),
//! with the equations over them; their limitations. Each block builds its
//! [`PulseString`] (figure 11 without the charge resistor, figure 12 with
//! it) and hands it to `evaluate_pulse` with its inputs. Equations in
//! [`crate::cell`] and [`crate::circuit`].

use fmu_runtime::{BlockError, DefaultExperiment, Equation};

use crate::cell::{self, StringSize};
use crate::cell_file::PulseData;
use crate::circuit::{RcBranch, RcPoint};
use crate::documentation::{self, Joined, joined_len};

/// Default unit capacitance: 20 kF, a time constant C Rt of about 12.6 s at
/// mid charge and 25 degC with the shipped cell (Rt = 0.63 mOhm there).
pub const CAPACITANCE_F: f64 = 20.0e3;
/// Default unit charge resistor (figure 12): 0.25 mOhm.
pub const CHARGE_RESISTANCE_OHM: f64 = 0.25e-3;
/// Default largest internal step: 0.1 s, under 1/40 of the fastest time
/// constant of the shipped data (C Rt_min = 20 kF x 0.2189 mOhm = 4.4 s).
pub const MAX_STEP_S: f64 = 0.1;

pub const DEFAULT_EXPERIMENT: DefaultExperiment =
    DefaultExperiment { start_time: 0.0, stop_time: 120.0, step_size: 0.1 };

/// What one RC pair cannot show, the first limitation of every pulse battery.
pub const ONE_RC_PAIR: &str = "One RC pair: one time constant of relaxation. The elements follow the temperature \
     and V0 at once; the capacitor starts uncharged (at rest). ";

/// The limitations of a pulse battery with none of its own: one RC pair,
/// then those of every battery ([`documentation::LIMITATIONS`]).
const LIMITATION_PARTS: &[&str] = &[ONE_RC_PAIR, documentation::LIMITATIONS];
pub const LIMITATIONS: Joined<{ joined_len(LIMITATION_PARTS) }> = Joined::new(LIMITATION_PARTS);

/// The equations of a pulse battery around the circuit of its figure
/// (EQ_FIGURE_11 or EQ_FIGURE_12), in the order the documentation shows them.
pub const fn equations(figure: Equation) -> [Equation; 7] {
    [cell::EQ_STRING, cell::EQ_OCV, EQ_ELEMENTS, figure, cell::EQ_SOC, EQ_PULSE_ENERGY, cell::EQ_LIMITS]
}

// The variables the pulse batteries declare, as groups (over those of
// [`crate::cell`]), and the equations over them.

fmu_runtime::variable_group! {
    /// The current the bus draws, and the cell temperature the Re and Rt
    /// tables are read at.
    pub(crate) group inputs {
        use crate::cell::bus_current;
        use crate::cell::temperature {
            temperature_doc: "Cell temperature (the resistance tables are clamped outside their temperature axis)",
        };
    }
}

fmu_runtime::variable_group! {
    /// The string, the SOC it starts at, and the unit capacitance.
    pub(crate) group string {
        use crate::cell::string_size {
            soc_initial_doc: "State of charge at the start (the capacitor starts uncharged, at rest)",
        };
        /// Capacitance C of one unit, parallel to Rt
        #[parameter(name = "capacitance", unit = "F", min = 0.0)]
        capacitance_f: f64 = crate::pulse::CAPACITANCE_F,
    }
    impl {
        /// The string and its capacitor branch, with the block's unit charge
        /// resistor (Ohm; 0 for figure 11).
        fn pulse_string(&self, unit_charge_resistance_ohm: f64) -> crate::pulse::PulseString {
            crate::pulse::PulseString {
                size: self.string_size(),
                capacitance_f: self.capacitance_f,
                charge_resistance_ohm: unit_charge_resistance_ohm,
            }
        }
    }
}

fmu_runtime::variable_group! {
    /// The charge resistor of figure 12, in series with the capacitor.
    pub(crate) group charge_resistor {
        /// Resistance Rc of one unit in series with its capacitor
        #[parameter(name = "chargeResistance", unit = "Ohm", display_unit = "mOhm", min = 0.0)]
        charge_resistance_ohm: f64 = crate::pulse::CHARGE_RESISTANCE_OHM,
    }
}

fmu_runtime::variable_group! {
    /// The unit data file (OCV, Re and Rt tables) and the internal step.
    pub(crate) group data {
        use crate::cell::file_and_step {
            cell_file_doc: "Unit data: tables ocv (V over SOC), re and rt (Ohm over temperature and V0); JSON, relative names are in the FMU's resources/",
            max_step: (crate::pulse::MAX_STEP_S),
            max_step_doc: "Largest internal RK4 step (checked against the fastest RC time constant of the data)",
        };
    }
}

fmu_runtime::variable_group! {
    /// The outputs and locals of figures 11 and 12: `loss_doc` names the
    /// resistors, `more_outputs` are the block's own outputs (spliced
    /// before empty and full), `time_constant_doc` says what tau is.
    pub(crate) group variables(loss_doc, more_outputs, time_constant_doc) {
        use crate::cell::terminal {
            voltage_depends: (current_a, temperature_k, soc, rc_charge_c),
            loss_doc: $loss_doc,
            energy_depends: (soc, rc_charge_c),
            energy_doc: "Energy stored above empty: the integral of the string OCV over the charge held, plus the capacitor's energy",
        };
        /// Voltage of the string's capacitor, positive after discharging
        #[output(name = "rc.voltage", unit = "V")]
        #[depends(rc_charge_c)]
        vc_v: f64 = 0.0,
        $more_outputs
        use crate::cell::empty_full;

        /// Charge on the string's capacitor, C_string * rc.voltage (a continuous state)
        #[local(name = "rc.charge", unit = "C")]
        rc_charge_c: f64 = 0.0,
        use crate::cell::soc_rate;
        /// Capacitor current
        #[local(name = "der(rc.charge)", unit = "A", derivative_of = "rc.charge")]
        der_rc_charge_a: f64 = 0.0,
        /// String series resistance Re
        #[local(name = "resistance.series", unit = "Ohm", display_unit = "mOhm")]
        re_ohm: f64 = 0.0,
        /// String resistance Rt parallel to the capacitor
        #[local(name = "resistance.parallel", unit = "Ohm", display_unit = "mOhm")]
        rt_ohm: f64 = 0.0,
        #[doc = $time_constant_doc]
        #[local(name = "rc.timeConstant", unit = "s")]
        time_constant_s: f64 = 0.0,
        use crate::cell::warnings;
    }
    impl {
        /// The states at the start: the SOC at `soc_initial` (the block's
        /// socInitial), the capacitor uncharged (at rest), both warnings armed.
        fn start_at_rest(&mut self, soc_initial: f64) {
            self.soc = soc_initial;
            self.rc_charge_c = 0.0;
            self.arm_warnings();
        }

        /// Every algebraic variable and both derivatives from the states and
        /// what the block provides: its `string` (with or without the charge
        /// resistor), the cell temperature and the current drawn;
        /// allocation-free ([`crate::pulse::PulseString::evaluate`]).
        fn evaluate_pulse(
            &mut self,
            string: crate::pulse::PulseString,
            data: &crate::cell_file::PulseData,
            temperature_k: f64,
            current_a: f64,
        ) {
            let p = string.evaluate(data, temperature_k, self.soc, self.rc_charge_c, current_a);
            self.ocv_v = p.ocv_v;
            self.vc_v = p.vc_v;
            self.voltage_v = p.circuit.voltage_v;
            self.power_loss_w = p.circuit.loss_w;
            self.energy_j = p.energy_j;
            self.re_ohm = p.branch.re_ohm;
            self.rt_ohm = p.branch.rt_ohm;
            self.time_constant_s = p.branch.time_constant_s();
            self.set_empty_full(self.soc);
            self.der_soc = p.der_soc;
            self.der_rc_charge_a = p.circuit.capacitor_current_a;
        }
    }
}

fmu_runtime::variable_group! {
    /// The variables of figure 12 (Rc in series with the capacitor), with
    /// the block's own outputs (`more_outputs`).
    pub(crate) group figure_12_variables(more_outputs) {
        use crate::pulse::variables {
            loss_doc: "Power dissipated in Re, Rt and Rc",
            more_outputs: $more_outputs,
            time_constant_doc: "Time constant C (Rt + Rc) of the RC branch at the present temperature and SOC",
        };
    }
}

/// The parameters that size the string and its capacitor branch.
#[derive(Clone, Copy, Debug)]
pub struct PulseString {
    pub size: StringSize,
    /// Unit capacitance (F).
    pub capacitance_f: f64,
    /// Unit charge resistor (Ohm); 0 for figure 11.
    pub charge_resistance_ohm: f64,
}

/// The operating point of a pulse battery.
#[derive(Clone, Copy, Debug)]
pub struct PulsePoint {
    /// String OCV (V).
    pub ocv_v: f64,
    /// String capacitor voltage vC = q / C_string (V).
    pub vc_v: f64,
    /// String elements.
    pub branch: RcBranch,
    pub circuit: RcPoint,
    /// Energy stored above empty, chemical plus capacitor (J).
    pub energy_j: f64,
    pub der_soc: f64,
}

impl PulseString {
    /// The string's OCV and elements at `soc` and `temperature_k`: Re and Rt
    /// from the tables at the unit's V0(soc) (the IMPACT summary: "Re, Rt lookup tables
    /// as a function of temperature and V0 resulting from SOC calculations"),
    /// scaled to the string (Kirchhoff, [`StringSize`]).
    #[inline]
    pub fn at(&self, data: &PulseData, temperature_k: f64, soc: f64) -> (f64, RcBranch) {
        let v0 = data.ocv.eval(soc);
        let r = &data.resistance;
        let s = &self.size;
        let branch = RcBranch {
            re_ohm: s.resistance(r.re.eval(temperature_k, v0)),
            rt_ohm: s.resistance(r.rt.eval(temperature_k, v0)),
            rc_ohm: s.resistance(self.charge_resistance_ohm),
            c_f: s.capacitance(self.capacitance_f),
        };
        (s.voltage(v0), branch)
    }

    /// String capacitance C Np / Ns (F).
    #[inline]
    pub fn capacitance_f(&self) -> f64 {
        self.size.capacitance(self.capacitance_f)
    }

    /// Everything at the states `soc` and `rc_charge_c` (the capacitor's
    /// charge, q = C_string vC) and the inputs; allocation-free. Always
    /// inlined into the block's `evaluate`: the step path's body, which must
    /// not depend on how the compiler happens to group modules.
    #[inline(always)]
    pub fn evaluate(
        &self,
        data: &PulseData,
        temperature_k: f64,
        soc: f64,
        rc_charge_c: f64,
        current_a: f64,
    ) -> PulsePoint {
        let (ocv_v, branch) = self.at(data, temperature_k, soc);
        let c_f = branch.c_f;
        // Definition of capacitance: vC = q / C.
        let vc_v = rc_charge_c / c_f;
        let circuit = branch.evaluate(ocv_v, current_a, vc_v);
        // Chemical energy (cell::StringSize::stored_energy) plus the
        // capacitor's C vC^2 / 2 (definition).
        let energy_j = self.size.stored_energy(&data.ocv, soc) + 0.5 * c_f * vc_v * vc_v;
        let der_soc = self.size.soc_derivative(soc, current_a);
        PulsePoint { ocv_v, vc_v, branch, circuit, energy_j, der_soc }
    }

    /// The checks a min/max cannot say: capacitance > 0, and an internal step
    /// inside the RK4 stability interval for the fastest time constant
    /// anywhere in the table, C (Rt_min + Rc) (scale-free: C Np / Ns times
    /// (Rt + Rc) Ns / Np).
    pub fn validate(&self, data: &PulseData, max_step_s: f64) -> Result<(), BlockError> {
        cell::validate_common(self.size.capacity_c)?;
        if self.capacitance_f <= 0.0 {
            return Err(BlockError::InvalidParameter {
                name: "capacitance",
                value: self.capacitance_f,
                reason: "must be > 0 (the RC branch needs a capacitor)",
            });
        }
        let tau_min_s = self.capacitance_f * (data.min_rt() + self.charge_resistance_ohm);
        if max_step_s > cell::RK4_STABILITY_LIMIT * tau_min_s {
            return Err(BlockError::InvalidParameter {
                name: "integrator.maxStep",
                value: max_step_s,
                reason: "too large for the fastest RC time constant C (Rt_min + Rc) of this cell data \
                         (RK4 needs maxStep <= 2 tau); lower it",
            });
        }
        Ok(())
    }
}

pub const EQ_ELEMENTS: Equation = Equation {
    text: "V0 = V0(soc) of one unit; Re_string = Re(temperature, V0) * cellsSeries / cellsParallel, \
           Rt_string = Rt(temperature, V0) * cellsSeries / cellsParallel (tables \"re\" and \"rt\" of cellFile, \
           x = temperature in K, y = V0 in V); C_string = capacitance * cellsParallel / cellsSeries",
    source: "IMPACT summary section 4 (Pulse Battery: C constant, Re and Rt tables over temperature and V0); \
             Kirchhoff's laws for the string",
};
pub const EQ_FIGURE_11: Equation = Equation {
    text: "rc.voltage = vC = rc.charge / C_string; d(rc.charge)/dt = iC = bus.current - vC / Rt; \
           bus.voltage = ocv - Re * bus.current - vC; \
           power.loss = Re * bus.current^2 + vC^2 / Rt; tau = C * Rt",
    source: "IMPACT summary figure 11 (V0, Re in series, C parallel to Rt); Kirchhoff's current and voltage laws; \
             Joule's law; Plett 2015, vol. I, ch. 2 (one RC pair: R0 = Re, R1 = Rt, C1 = C)",
};
pub const EQ_FIGURE_12: Equation = Equation {
    text: "vC = rc.charge / C_string; vp = Rt (Rc * bus.current + vC) / (Rt + Rc); \
           d(rc.charge)/dt = iC = (Rt * bus.current - vC) / (Rt + Rc); bus.voltage = ocv - Re * bus.current - vp; \
           power.loss = Re * bus.current^2 + vp^2 / Rt + Rc * iC^2; tau = C (Rt + Rc); \
           a current step sees Re + Rt Rc / (Rt + Rc) before the capacitor moves \
           (Rc = chargeResistance * cellsSeries / cellsParallel)",
    source: "IMPACT summary figure 12 (a resistor in series with the capacitor); Kirchhoff's current law at the \
             parallel node and the voltage law around the loop; Joule's law",
};
pub const EQ_PULSE_ENERGY: Equation = Equation {
    text: "energy.stored = cellsSeries * cellsParallel * capacity * integral_0^soc V0(s) ds + C_string vC^2 / 2; \
           over any interval: integral(bus.voltage * bus.current) + integral(power.loss) = drop of energy.stored",
    source: "definition (dE = V0 dQ; capacitor energy C v^2 / 2); conservation of energy in the circuit",
};

#[cfg(test)]
mod tests {
    use super::*;

    fn string(rc: f64) -> PulseString {
        PulseString {
            size: StringSize::new(cell::CELLS_SERIES, cell::CELLS_PARALLEL, cell::CAPACITY_C),
            capacitance_f: CAPACITANCE_F,
            charge_resistance_ohm: rc,
        }
    }

    #[test]
    fn the_elements_come_from_the_tables_at_v0_and_scale_to_the_string() {
        let d = PulseData::shipped();
        let (ocv, b) = string(CHARGE_RESISTANCE_OHM).at(&d, 298.15, 0.5);
        assert!((ocv - 168.0 * 3.715).abs() < 1e-9);
        assert!((b.re_ohm - 0.00077 * 84.0).abs() < 1e-15);
        assert!((b.rt_ohm - 0.00063 * 84.0).abs() < 1e-15);
        assert!((b.rc_ohm - 0.25e-3 * 84.0).abs() < 1e-15);
        assert!((b.c_f - 20e3 / 84.0).abs() < 1e-12);
        // The time constant is the unit's: 20 kF x (0.63 + 0.25) mOhm.
        assert!((b.time_constant_s() - 20e3 * 0.88e-3).abs() < 1e-12);
    }

    #[test]
    fn the_stored_energy_adds_the_capacitor() {
        let d = PulseData::shipped();
        let s = string(0.0);
        let p = s.evaluate(&d, 298.15, 0.5, 100.0, 0.0);
        let c = s.capacitance_f();
        assert!((p.vc_v - 100.0 / c).abs() < 1e-12);
        let chemical = s.size.stored_energy(&d.ocv, 0.5);
        assert!((p.energy_j - chemical - 0.5 * 100.0 * 100.0 / c).abs() < 1e-6);
    }

    #[test]
    fn the_step_and_the_capacitance_are_checked() {
        let d = PulseData::shipped();
        string(0.0).validate(&d, MAX_STEP_S).unwrap();
        let e = string(0.0).validate(&d, 9.0).unwrap_err().to_string();
        assert!(e.contains("integrator.maxStep") && e.contains("RC time constant"), "{e}");
        // 2 tau_min = 2 x 20 kF x 0.2189 mOhm = 8.756 s.
        string(0.0).validate(&d, 8.75).unwrap();
        let s = PulseString { capacitance_f: 0.0, ..string(0.0) };
        assert!(s.validate(&d, 0.1).unwrap_err().to_string().contains("\"capacitance\" = 0"));
    }
}
