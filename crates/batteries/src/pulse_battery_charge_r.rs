//! Pulse Battery with Charge Resistor (IMPACT Toolbox v3.00, seed section 4,
//! figure 12): the pulse battery of figure 11 with a resistor Rc in series
//! with the capacitor, so that a current step sees Re + Rt Rc / (Rt + Rc)
//! at once and the RC branch relaxes with C (Rt + Rc). Shared physics in
//! [`crate::cell`], [`crate::circuit`] and [`crate::pulse`].

use fmu_runtime::block_variables;
use fmu_runtime::{Block, BlockError, DefaultExperiment, Documentation, Log, Resource, Resources};

use crate::cell::{self, PulseData, StringSize};
use crate::pulse::{self, PulseString};

block_variables! {
    /// V0(SOC), Re in series, C in series with Rc, parallel to Rt (figure 12), scaled to a string.
    pub struct PulseBatteryChargeR {
        #[input(name = "bus.current", unit = "A")]
        /// Current drawn from the battery: positive discharging, negative charging
        current_a: f64 = 0.0,
        #[input(name = "temperature", unit = "K", display_unit = "degC",
                min = cell::TEMPERATURE_MIN_K, max = cell::TEMPERATURE_MAX_K)]
        /// Cell temperature (the resistance tables are clamped outside their temperature axis)
        temperature_k: f64 = cell::TEMPERATURE_K,

        #[parameter(name = "cellsSeries", min = 1.0, max = cell::MAX_CELLS)]
        /// Units (cells or modules) in series in each parallel path
        cells_series: i32 = cell::CELLS_SERIES,
        #[parameter(name = "cellsParallel", min = 1.0, max = cell::MAX_CELLS)]
        /// Parallel paths of cellsSeries units each
        cells_parallel: i32 = cell::CELLS_PARALLEL,
        #[parameter(name = "capacity", unit = "C", display_unit = "A.h", min = 0.0)]
        /// Charge capacity of one unit (the string holds cellsParallel times this)
        capacity_c: f64 = cell::CAPACITY_C,
        #[parameter(name = "socInitial", unit = "1", display_unit = "%", min = 0.0, max = 1.0)]
        /// State of charge at the start (the capacitor starts uncharged, at rest)
        soc_initial: f64 = cell::SOC_INITIAL,
        #[parameter(name = "capacitance", unit = "F", min = 0.0)]
        /// Capacitance C of one unit, parallel to Rt
        capacitance_f: f64 = pulse::CAPACITANCE_F,
        #[parameter(name = "chargeResistance", unit = "Ohm", display_unit = "mOhm", min = 0.0)]
        /// Resistance Rc of one unit in series with its capacitor
        charge_resistance_ohm: f64 = pulse::CHARGE_RESISTANCE_OHM,
        #[parameter(name = "cellFile")]
        /// Unit data: tables ocv (V over SOC), re and rt (Ohm over temperature and V0); JSON, relative names are in the FMU's resources/
        cell_file: String = cell::DEFAULT_CELL_FILE,
        #[parameter(name = "integrator.maxStep", unit = "s", min = 1e-9)]
        /// Largest internal RK4 step (checked against the fastest RC time constant of the data)
        max_step_s: f64 = pulse::MAX_STEP_S,

        #[output(name = "bus.voltage", unit = "V", display_unit = "kV")]
        #[depends(current_a, temperature_k, soc, rc_charge_c)]
        /// Terminal voltage of the string
        voltage_v: f64 = 0.0,
        #[output(name = "soc", unit = "1", display_unit = "%", min = 0.0, max = 1.0)]
        #[depends(soc)]
        /// State of charge (a continuous state, held in [0, 1])
        soc: f64 = cell::SOC_INITIAL,
        #[output(name = "ocv", unit = "V", display_unit = "kV")]
        #[depends(soc)]
        /// Open-circuit voltage of the string, cellsSeries * V0(soc)
        ocv_v: f64 = 0.0,
        #[output(name = "power.loss", unit = "W", display_unit = "kW")]
        #[depends(current_a, temperature_k, soc, rc_charge_c)]
        /// Power dissipated in Re, Rt and Rc
        power_loss_w: f64 = 0.0,
        #[output(name = "energy.stored", unit = "J", display_unit = "kWh")]
        #[depends(soc, rc_charge_c)]
        /// Energy stored above empty: the integral of the string OCV over the charge held, plus the capacitor's energy
        energy_j: f64 = 0.0,
        #[output(name = "rc.voltage", unit = "V")]
        #[depends(rc_charge_c)]
        /// Voltage of the string's capacitor, positive after discharging
        vc_v: f64 = 0.0,
        #[output(name = "empty")]
        #[depends(soc)]
        /// True at soc = 0: no more discharge
        empty: bool = false,
        #[output(name = "full")]
        #[depends(soc)]
        /// True at soc = 1: no more charge
        full: bool = false,

        #[local(name = "rc.charge", unit = "C")]
        /// Charge on the string's capacitor, C_string * rc.voltage (a continuous state)
        rc_charge_c: f64 = 0.0,
        #[local(name = "der(soc)", unit = "1/s", derivative_of = "soc")]
        /// Rate of change of the state of charge
        der_soc: f64 = 0.0,
        #[local(name = "der(rc.charge)", unit = "A", derivative_of = "rc.charge")]
        /// Capacitor current
        der_rc_charge_a: f64 = 0.0,
        #[local(name = "resistance.series", unit = "Ohm", display_unit = "mOhm")]
        /// String series resistance Re
        re_ohm: f64 = 0.0,
        #[local(name = "resistance.parallel", unit = "Ohm", display_unit = "mOhm")]
        /// String resistance Rt parallel to the capacitor
        rt_ohm: f64 = 0.0,
        #[local(name = "rc.timeConstant", unit = "s")]
        /// Time constant C (Rt + Rc) of the RC branch at the present temperature and SOC
        time_constant_s: f64 = 0.0,
        #[local(name = "soc.emptyWarned")]
        /// True once the empty warning has been sent (re-armed above soc 0.01)
        empty_warned: bool = false,
        #[local(name = "soc.fullWarned")]
        /// True once the full warning has been sent (re-armed below soc 0.99)
        full_warned: bool = false,
    }
}

impl PulseBatteryChargeR {
    fn string(&self) -> PulseString {
        PulseString {
            size: StringSize::new(self.cells_series, self.cells_parallel, self.capacity_c),
            capacitance_f: self.capacitance_f,
            charge_resistance_ohm: self.charge_resistance_ohm,
        }
    }

    /// Every algebraic variable and both derivatives from the states and
    /// the inputs; allocation-free.
    fn evaluate(&mut self, data: &PulseData) {
        let p = self.string().evaluate(data, self.temperature_k, self.soc, self.rc_charge_c, self.current_a);
        self.ocv_v = p.ocv_v;
        self.vc_v = p.vc_v;
        self.voltage_v = p.circuit.voltage_v;
        self.power_loss_w = p.circuit.loss_w;
        self.energy_j = p.energy_j;
        self.re_ohm = p.branch.re_ohm;
        self.rt_ohm = p.branch.rt_ohm;
        self.time_constant_s = p.branch.time_constant_s();
        self.empty = cell::is_empty(self.soc);
        self.full = cell::is_full(self.soc);
        self.der_soc = p.der_soc;
        self.der_rc_charge_a = p.circuit.capacitor_current_a;
    }
}

impl Block for PulseBatteryChargeR {
    const IDENTIFIER: &'static str = "PulseBatteryChargeR";
    const DESCRIPTION: &'static str =
        "Pulse battery with charge resistor: V0(SOC), Re(T, V0), C with Rc in series, parallel to Rt(T, V0)";
    const DOCUMENTATION: Documentation = Documentation {
        impact_name: "Pulse Battery with Charge Resistor",
        purpose: "The pulse battery (V0(SOC), a series resistance Re, a capacitor C in parallel with a \
            resistance Rt) with a resistor Rc in series with the capacitor (the seed's figure 12), which \
            lets the pulse behaviour be fitted more closely: a current step first drops the voltage by \
            (Re + Rt Rc / (Rt + Rc)) times the current, then the capacitor charges and the voltage \
            relaxes with the time constant C (Rt + Rc) towards V0 - (Re + Rt) times the current, the same \
            end point as without Rc. Re and Rt are tables over the cell temperature (an input) and the V0 \
            that the SOC gives; C and Rc are constants. Unit data are scaled to a string of cellsSeries \
            units in series and cellsParallel such paths in parallel. The block holds the bus voltage: \
            bus.current in (positive discharging), bus.voltage out. The SOC is counted from the current \
            and held in [0, 1]; reaching empty or full is said once as a warning and shown on the outputs \
            empty and full.",
        equations: &[cell::EQ_STRING, cell::EQ_OCV, pulse::EQ_ELEMENTS, pulse::EQ_FIGURE_12, cell::EQ_SOC,
            pulse::EQ_PULSE_ENERGY, cell::EQ_LIMITS],
        default_data: crate::__default_data!(),
        limitations: concat!(
            "One RC pair: one time constant of relaxation. The elements follow the temperature and V0 at \
             once; the capacitor starts uncharged (at rest). ",
            crate::__limitations!()
        ),
    };
    const DEFAULT_EXPERIMENT: DefaultExperiment =
        DefaultExperiment { start_time: 0.0, stop_time: 120.0, step_size: 0.1 };
    const RESOURCES: &'static [Resource] = &[cell::CELL_RESOURCE];

    type Tables = PulseData;

    fn load_tables(&self, resources: &Resources<'_>) -> Result<PulseData, BlockError> {
        PulseData::load(resources, &self.cell_file)
    }

    fn validate(&self, data: &PulseData) -> Result<(), BlockError> {
        self.string().validate(data, self.max_step_s)
    }

    fn initialize(&mut self, data: &PulseData) {
        self.soc = self.soc_initial;
        self.rc_charge_c = 0.0;
        self.empty_warned = false;
        self.full_warned = false;
        self.evaluate(data);
    }


    fn discrete_update(&mut self, time: f64, _: &PulseData, log: &mut dyn Log) -> Result<(), BlockError> {
        cell::warn_at_limits(Self::IDENTIFIER, time, self.soc, &mut self.empty_warned, &mut self.full_warned, log);
        Ok(())
    }

    fn derivatives(&mut self, _time: f64, data: &PulseData) {
        self.evaluate(data);
    }

    fn outputs(&mut self, _time: f64, data: &PulseData) {
        self.evaluate(data);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pulse_battery::PulseBattery;
    use crate::testing::{Harness, Value, WarningCount};
    use fmu_runtime::Model;

    type B = Harness<PulseBatteryChargeR>;

    fn data() -> PulseData {
        PulseData::load_path(&std::path::Path::new(crate::testing::RESOURCES_DIR).join(cell::DEFAULT_CELL_FILE))
            .unwrap()
    }

    const NS: f64 = cell::CELLS_SERIES as f64;
    const NP: f64 = cell::CELLS_PARALLEL as f64;

    #[test]
    fn the_declaration_is_valid() {
        let info = fmu_runtime::describe::<PulseBatteryChargeR>().unwrap();
        let states: Vec<_> = info.states.iter().map(|&(s, _)| info.variables[s as usize].spec.name).collect();
        assert_eq!(states, ["soc", "rc.charge"]);
        assert_eq!(info.variable("chargeResistance").unwrap().spec.unit, "Ohm");
    }

    #[test]
    fn a_current_step_sees_re_plus_rt_parallel_rc_then_relaxes_with_c_rt_plus_rc() {
        let d = data();
        let (i, soc, t_k) = (120.0, 0.45, 288.15);
        let mut b = B::init(&[("socInitial", soc), ("temperature", t_k), ("capacity", 1e15)]);
        let rest = b.get("bus.voltage");
        assert_eq!(rest, b.get("ocv"));
        b.set("bus.current", i);
        let v0 = d.ocv.eval(soc);
        let re = d.resistance.re.eval(t_k, v0) * NS / NP;
        let rt = d.resistance.rt.eval(t_k, v0) * NS / NP;
        let rc = pulse::CHARGE_RESISTANCE_OHM * NS / NP;
        let r_inst = re + rt * rc / (rt + rc);
        assert!((rest - b.get("bus.voltage") - i * r_inst).abs() < 1e-9);
        let tau = pulse::CAPACITANCE_F * (d.resistance.rt.eval(t_k, v0) + pulse::CHARGE_RESISTANCE_OHM);
        assert!((b.get("rc.timeConstant") - tau).abs() < 1e-12);
        // vC(t) = Rt i (1 - exp(-t / tau)), vp = Rt (Rc i + vC) / (Rt + Rc):
        // drop(t) = Re i + Rt (Rc i + Rt i (1 - exp(-t / tau))) / (Rt + Rc).
        for k in 1..=80 {
            b.run(0.5, 0.1);
            let t = 0.5 * k as f64;
            let vc = rt * i * (1.0 - (-t / tau).exp());
            let exact = re * i + rt * (rc * i + vc) / (rt + rc);
            let drop = b.get("ocv") - b.get("bus.voltage");
            assert!((drop - exact).abs() < 1e-9, "t = {t}: {drop} vs {exact}");
            assert!((b.get("rc.voltage") - vc).abs() < 1e-9);
        }
    }

    #[test]
    fn the_time_constant_measured_from_the_response_is_c_times_rt_plus_rc() {
        // The drop approaches its end value exponentially: ln of the remaining
        // gap falls with slope -1 / tau. Measured between 5 s and 25 s.
        let mut b = B::init(&[("socInitial", 0.7), ("capacity", 1e15), ("bus.current", 200.0)]);
        let gap = |b: &mut B| {
            let (re, rt) = (b.get("resistance.series"), b.get("resistance.parallel"));
            (b.get("ocv") - b.get("bus.voltage")) - 200.0 * (re + rt)
        };
        b.run(5.0, 0.1);
        let g5 = gap(&mut b);
        b.run(20.0, 0.1);
        let g25 = gap(&mut b);
        let tau_measured = 20.0 / (g5 / g25).ln();
        let tau = pulse::CAPACITANCE_F * (0.63e-3 + pulse::CHARGE_RESISTANCE_OHM);
        assert!((tau_measured - tau).abs() < 1e-6 * tau, "{tau_measured} vs {tau}");
    }

    #[test]
    fn with_no_charge_resistor_it_is_the_pulse_battery() {
        let values = [("socInitial", 0.55), ("temperature", 278.15)];
        let mut a = B::init(&[values[0], values[1], ("chargeResistance", 0.0)]);
        let mut p = Harness::<PulseBattery>::init(&values);
        for (i, n) in [(250.0, 30), (-80.0, 50), (0.0, 40)] {
            a.set("bus.current", i);
            p.set("bus.current", i);
            for _ in 0..n {
                a.run(0.1, 0.1);
                p.run(0.1, 0.1);
                for name in ["bus.voltage", "soc", "rc.voltage", "power.loss", "energy.stored"] {
                    assert_eq!(a.get(name), p.get(name), "{name}");
                }
            }
        }
    }

    #[test]
    fn power_loss_is_the_joule_sum_and_energy_balances() {
        let mut b = B::init(&[("socInitial", 0.85)]);
        let e0 = b.get("energy.stored");
        let rc = pulse::CHARGE_RESISTANCE_OHM * NS / NP;
        let (mut terminal, mut losses) = (0.0, 0.0);
        let h = 0.1;
        let profile: [(f64, f64); 4] = [(500.0, 1.5), (0.0, 2.5), (-200.0, 1.0), (60.0, 5.0)];
        for _ in 0..4 {
            for (i, duration) in profile {
                b.set("bus.current", i);
                for _ in 0..(duration / h).round() as usize {
                    let (v0, l0) = (b.get("bus.voltage"), b.get("power.loss"));
                    // Joule in the three resistors, the currents from KCL.
                    let (re, rt, vc) = (b.get("resistance.series"), b.get("resistance.parallel"), b.get("rc.voltage"));
                    let i_c = b.get("der(rc.charge)");
                    let i_t = i - i_c;
                    assert!((vc + rc * i_c - rt * i_t).abs() < 1e-9, "the two branches share one voltage");
                    assert!((l0 - (re * i * i + rt * i_t * i_t + rc * i_c * i_c)).abs() < 1e-9 * l0.max(1.0));
                    b.run(h, h);
                    terminal += 0.5 * h * (v0 + b.get("bus.voltage")) * i;
                    losses += 0.5 * h * (l0 + b.get("power.loss"));
                }
            }
        }
        let drop = e0 - b.get("energy.stored");
        assert!((terminal + losses - drop).abs() < 1e-5 * drop, "{terminal} + {losses} vs {drop}");
    }

    #[test]
    fn full_holds_the_soc_at_one_and_warns_once() {
        let mut b = B::init(&[("socInitial", 0.9999), ("bus.current", -100.0)]);
        let mut log = WarningCount::default();
        for _ in 0..20 {
            b.step_logged(0.1, &mut log);
        }
        assert_eq!(b.get("soc"), 1.0);
        assert!(b.get_bool("full"));
        assert_eq!(log.messages.len(), 1, "{:?}", log.messages);
        assert!(log.messages[0].starts_with("PulseBatteryChargeR: full"));
    }

    #[test]
    fn bad_parameters_are_refused_with_their_names() {
        let mut i = B::fresh();
        let e = i.set_real(&[B::vr("chargeResistance")], &[-1e-3]).unwrap_err().to_string();
        assert!(e.contains("chargeResistance") && e.contains("outside its range"), "{e}");
        let e = B::init_err_with(&[("cellsSeries", Value::Integer(0))]);
        assert!(e.contains("cellsSeries"), "{e}");
        let e = B::init_err_with(&[("cellFile", Value::String("nowhere.json"))]);
        assert!(e.contains("nowhere.json"), "{e}");
    }

    #[test]
    fn runs_out_of_the_box_with_its_default_experiment() {
        let mut b = B::init_with(&[]);
        let d = PulseBatteryChargeR::DEFAULT_EXPERIMENT;
        b.run(d.stop_time - d.start_time, d.step_size);
        assert_eq!(b.get("bus.voltage"), b.get("ocv"));
    }
}
