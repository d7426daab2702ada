//! Filter Capacitor (IMPACT Toolbox v3.00 summary, section 7, electrical
//! loads): a capacitor with a parallel resistor that holds the voltage of a
//! low-impedance DC bus from the net current everything else draws from it.
//!
//! The voltage is integrated exactly, not by the runtime's RK4: for a
//! current held over a communication step, C dv/dt = -i - v/R has the
//! closed-form solution [`rc_voltage_v`]. [`Block::discrete_update`]
//! records the step's start (its voltage, the held current, the time) and
//! [`Block::outputs`] evaluates the solution at the end time, so the
//! voltage after any step is the exact one whatever the step size; the
//! block has no continuous state for the runtime to integrate. The IMPACT summary's
//! caution (the capacitance must suit the time steps and load currents) is
//! a warning through the logger, sent once, at the communication point
//! after a step that changed the voltage by more than voltageChangeMax or
//! was longer than the held-current coupling with the load it saw can
//! follow ([`coupling_unstable`]).

use fmu_runtime::block_variables;
use fmu_runtime::{Block, BlockError, DefaultExperiment, Documentation, Equation, Log};

use super::passive;

/// Default capacitance: 5 mF, a notional film DC-link capacitor bank of a
/// ~300 kW, 600 V traction drive.
pub const CAPACITANCE_F: f64 = 5.0e-3;
/// Default parallel resistance: 20 kOhm, a bleeder of 18 W at 600 V; with
/// 5 mF the time constant is 100 s, and the bus falls from 600 V below
/// 60 V in 230 s once everything else is off.
pub const RESISTANCE_OHM: f64 = 20.0e3;
/// Default initial voltage: the notional 600 V main bus.
pub const VOLTAGE_INITIAL_V: f64 = 600.0;
/// Default fraction of the voltage that one step may change it by before
/// the warning: 5 %, about the tolerance of a DC bus's steady-state voltage.
pub const VOLTAGE_CHANGE_MAX: f64 = 0.05;

block_variables! {
    /// A parallel capacitor and resistor holding the bus voltage from the net current.
    pub struct FilterCapacitor {
        /// Net current drawn from the bus by everything else (negative: fed into it); held over each step
        #[input(name = "bus.current", unit = "A")]
        bus_current_a: f64 = 0.0,

        /// Capacitance of the filter capacitor
        #[parameter(name = "capacitance", unit = "F", min = 0.0)]
        capacitance_f: f64 = CAPACITANCE_F,
        /// Resistance in parallel with the capacitor (bleeder and leakage)
        #[parameter(name = "resistance", unit = "Ohm", min = 0.0)]
        resistance_ohm: f64 = RESISTANCE_OHM,
        /// Capacitor voltage at the start
        #[parameter(name = "voltageInitial", unit = "V")]
        voltage_initial_v: f64 = VOLTAGE_INITIAL_V,
        /// A step that changes the voltage by more than this fraction of it is warned about (once)
        #[parameter(name = "voltageChangeMax", unit = "1", display_unit = "%", min = 0.0)]
        voltage_change_max: f64 = VOLTAGE_CHANGE_MAX,

        /// Bus voltage held by the capacitor (no feedthrough: it answers the current of the step before)
        #[output(name = "bus.voltage", unit = "V", display_unit = "kV")]
        #[depends()]
        bus_voltage_v: f64 = VOLTAGE_INITIAL_V,
        /// Energy stored in the capacitor, capacitance * bus.voltage^2 / 2
        #[output(name = "energy", unit = "J", display_unit = "kJ")]
        #[depends()]
        energy_j: f64 = 0.0,
        /// Power dissipated in the parallel resistor, bus.voltage^2 / resistance
        #[output(name = "power.loss", unit = "W", display_unit = "kW")]
        #[depends()]
        power_loss_w: f64 = 0.0,

        /// Voltage at the start of the present step
        #[local(name = "step.voltageStart", unit = "V")]
        step_voltage_start_v: f64 = VOLTAGE_INITIAL_V,
        /// bus.current held over the present step
        #[local(name = "step.current", unit = "A")]
        step_current_a: f64 = 0.0,
        /// Time at the start of the present step
        #[local(name = "step.timeStart", unit = "s")]
        step_time_start_s: f64 = 0.0,
        /// True once the first step has started (before it, bus.voltage is voltageInitial)
        #[local(name = "step.started")]
        step_started: bool = false,
        /// True once the step-size warning has been sent
        #[local(name = "step.warned")]
        step_warned: bool = false,
    }
}

/// The capacitor voltage `elapsed_s` after a start at `voltage_start_v`
/// with the current `current_a` drawn all the while: the exact solution of
/// C dv/dt = -i - v/R, v(t) = v0 e^(-t/tau) - i R (1 - e^(-t/tau)),
/// tau = R C (the first-order linear ODE's solution by an integrating
/// factor; Boyce and DiPrima, Elementary Differential Equations, section
/// 2.1), written as v0 + (v0 + i R) (e^(-t/tau) - 1) with one `exp_m1`, so
/// that for t << tau the change keeps its digits (-> -(i + v0/R) t / C)
/// and for t >> tau the result is -i R.
#[inline]
pub fn rc_voltage_v(
    voltage_start_v: f64,
    current_a: f64,
    elapsed_s: f64,
    resistance_ohm: f64,
    capacitance_f: f64,
) -> f64 {
    let decay_minus_one = (-elapsed_s / (resistance_ohm * capacitance_f)).exp_m1();
    voltage_start_v + (voltage_start_v + current_a * resistance_ohm) * decay_minus_one
}

/// Whether holding the current over a step of `step_s` cannot follow a
/// resistive load that draws `current_a` at `voltage_v` (conductance
/// g = |i| / |v|, the load the capacitor sees): with the current held from
/// the start of each step, the exact RC step gives
/// v_{n+1} = (x - g R (1 - x)) v_n, x = e^(-h/tau), whose factor falls to
/// -1 or below (an oscillation that does not decay) when
/// g R tanh(h / (2 tau)) >= 1 (for h << tau: h >= 2 C / g, forward Euler's
/// limit h < 2 tau_load of a held-input coupling; E. Hairer, G. Wanner,
/// Solving ODEs II, section IV.2, applied to the co-simulation loop). At
/// 0 V any current is too much for any step.
#[inline]
pub fn coupling_unstable(current_a: f64, voltage_v: f64, step_s: f64, resistance_ohm: f64, capacitance_f: f64) -> bool {
    let half_steps_per_tau = step_s / (2.0 * resistance_ohm * capacitance_f);
    let load_v = current_a.abs() * resistance_ohm;
    // tanh(y) <= min(y, 1): the common case is settled without the tanh.
    if load_v * half_steps_per_tau.min(1.0) < voltage_v.abs() {
        return false;
    }
    load_v * half_steps_per_tau.tanh() >= voltage_v.abs() && current_a != 0.0
}

const EQ_RC: Equation = Equation {
    text: "capacitance * d(bus.voltage)/dt = -bus.current - bus.voltage / resistance; over a step from t0 with \
           bus.current = i held: bus.voltage(t) = v(t0) exp(-(t - t0)/tau) - i resistance (1 - exp(-(t - t0)/tau)), \
           tau = resistance * capacitance, bus.voltage(start) = voltageInitial",
    source: "Kirchhoff's current law at the bus node, i_C = C dv/dt (definition of capacitance), Ohm's law in the \
             parallel resistor; the first-order linear ODE solved by an integrating factor (W. Boyce, R. DiPrima, \
             Elementary Differential Equations, section 2.1); IMPACT summary section 7 (Filter Capacitor: a parallel \
             capacitor and resistor)",
};
const EQ_ENERGY: Equation = Equation {
    text: "energy = capacitance * bus.voltage^2 / 2; power.loss = bus.voltage^2 / resistance",
    source: "definition (energy stored in a capacitor); Joule's law",
};
const EQ_WARNING: Equation = Equation {
    text: "after the step [t0, t1] of h = t1 - t0 with v0 = bus.voltage(t0), v1 = bus.voltage(t1), i held: warn once \
           if |v1 - v0| > voltageChangeMax * max(|v0|, |v1|), or if |i| resistance tanh(h / (2 tau)) >= |v0| (i != 0)",
    source: "IMPACT summary section 7 (the capacitance must be selected with the time steps and load currents to assure \
             stable voltage); the second test: a resistive load of conductance g = |i| / |v0| coupled by a current \
             held over the step gives v(n+1) = (x - g R (1 - x)) v(n), x = exp(-h/tau), unstable for \
             g R tanh(h / (2 tau)) >= 1 (for h << tau: h >= 2 C |v0| / |i|, forward Euler's stability limit; \
             Hairer, Wanner, Solving ODEs II, section IV.2)",
};

impl FilterCapacitor {
    /// energy and power.loss from the voltage.
    #[inline]
    fn evaluate_energy(&mut self) {
        let v = self.bus_voltage_v;
        self.energy_j = 0.5 * self.capacitance_f * v * v;
        self.power_loss_w = v * v / self.resistance_ohm;
    }

    /// The IMPACT summary's caution about the step just completed, [t0, `time`]:
    /// once, through the logger.
    fn warn_about_last_step(&mut self, time: f64, log: &mut dyn Log) {
        let (v0, v1, i) = (self.step_voltage_start_v, self.bus_voltage_v, self.step_current_a);
        let step_s = time - self.step_time_start_s;
        let change_v = (v1 - v0).abs();
        let too_large_a_change = change_v > self.voltage_change_max * v0.abs().max(v1.abs());
        let unstable = coupling_unstable(i, v0, step_s, self.resistance_ohm, self.capacitance_f);
        if too_large_a_change || unstable {
            self.step_warned = true;
            log.warning(format_args!(
                "FilterCapacitor: the step from t = {} s to t = {time} s (h = {step_s} s) changed bus.voltage from \
                 {v0} V to {v1} V ({}% of it, voltageChangeMax = {}%) with bus.current = {i} A held; a resistive \
                 load drawing that current at {v0} V is stable with a held current only below h = {} s. The \
                 capacitance ({} F) is too small for this step and load current: reduce the step or raise the \
                 capacitance (warned once)",
                self.step_time_start_s,
                100.0 * change_v / v0.abs().max(v1.abs()),
                100.0 * self.voltage_change_max,
                stable_step_limit_s(i, v0, self.resistance_ohm, self.capacitance_f),
                self.capacitance_f,
            ));
        }
    }
}

/// The step below which the held-current coupling with the resistive load
/// of [`coupling_unstable`] is stable: 2 tau atanh(|v| / (|i| R)), infinite
/// when the parallel resistor alone carries more than the load
/// (|i| R <= |v|). For the warning's text only.
fn stable_step_limit_s(current_a: f64, voltage_v: f64, resistance_ohm: f64, capacitance_f: f64) -> f64 {
    let ratio = voltage_v.abs() / (current_a.abs() * resistance_ohm);
    if ratio < 1.0 { 2.0 * resistance_ohm * capacitance_f * ratio.atanh() } else { f64::INFINITY }
}

impl Block for FilterCapacitor {
    const IDENTIFIER: &'static str = "FilterCapacitor";
    const DESCRIPTION: &'static str = "Filter capacitor: a parallel capacitor and resistor holding the bus voltage from the net current, integrated exactly";
    const DOCUMENTATION: Documentation = Documentation {
        impact_name: "Filter Capacitor",
        purpose: "A capacitor with a parallel resistor (bleeder and leakage) on a DC bus: it defines the bus \
            voltage of a low-impedance DC system from the net current everything else draws from the bus (the \
            sum of the bus.current outputs of the loads and sources, positive drawing). Bus convention: it holds \
            the voltage, so bus.voltage is its output and bus.current its input. The current is held over each \
            communication step and the voltage at the end of the step is the exact solution of the RC equation \
            for it, whatever the step size; bus.voltage has no feedthrough from bus.current, so it breaks the \
            algebraic loop of a bus. As the IMPACT summary cautions, the capacitance must suit the time steps and the load \
            currents: a step that changes the voltage by more than voltageChangeMax, or is too long for the \
            coupling with the load the capacitor sees to stay stable, is warned about once through the logger, \
            at the communication point after it.",
        equations: &[EQ_RC, EQ_ENERGY, EQ_WARNING],
        default_data: "Capacitance 5 mF (a notional film DC-link capacitor bank of a ~300 kW, 600 V traction \
            drive), resistance 20 kOhm (an 18 W bleeder at 600 V: time constant 100 s, below 60 V 230 s after \
            everything else is off), voltageInitial 600 V (the notional main bus), voltageChangeMax 5 %. Made up \
            for this project, not measured data.",
        limitations: "An ideal capacitor (no series resistance or inductance, no voltage rating) and a linear \
            resistor; the current is held over each communication step, so the coupling with blocks whose \
            current depends on the voltage lags by one step (hence the warning). The warning is sent at the \
            communication point after the step it is about, and only once per run. It warns too when the first \
            step moves the voltage away from 0 V (any change is then 100 % of it).",
    };
    const DEFAULT_EXPERIMENT: DefaultExperiment =
        DefaultExperiment { start_time: 0.0, stop_time: 1.0, step_size: 0.01 };

    fmu_runtime::no_tables!();

    fn validate(&self, _: &()) -> Result<(), BlockError> {
        passive::check_capacitance("capacitance", self.capacitance_f)?;
        passive::check_resistance("resistance", self.resistance_ohm)?;
        if !(self.resistance_ohm * self.capacitance_f).is_finite() {
            return Err(BlockError::InvalidParameter {
                name: "resistance",
                value: self.resistance_ohm,
                reason: "times capacitance, the time constant overflows: it must be a finite number of seconds",
            });
        }
        Ok(())
    }

    fn initialize(&mut self, _: &()) {
        self.bus_voltage_v = self.voltage_initial_v;
        self.step_voltage_start_v = self.voltage_initial_v;
        self.step_current_a = 0.0;
        self.step_time_start_s = 0.0;
        self.step_started = false;
        self.step_warned = false;
        self.evaluate_energy();
    }

    fn discrete_update(&mut self, time: f64, _: &(), log: &mut dyn Log) -> Result<(), BlockError> {
        if self.step_started && !self.step_warned {
            self.warn_about_last_step(time, log);
        }
        // The step [time, time + h] starts: its voltage, and the current it holds.
        self.step_voltage_start_v = self.bus_voltage_v;
        self.step_current_a = self.bus_current_a;
        self.step_time_start_s = time;
        self.step_started = true;
        Ok(())
    }

    fn outputs(&mut self, time: f64, _: &()) {
        if self.step_started {
            // Exact for the held current (EQ_RC); at the step's own start
            // (outputs asked again after a new bus.current is set) elapsed is
            // 0 and the voltage stays what it was.
            self.bus_voltage_v = rc_voltage_v(
                self.step_voltage_start_v,
                self.step_current_a,
                time - self.step_time_start_s,
                self.resistance_ohm,
                self.capacitance_f,
            );
        }
        self.evaluate_energy();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{Harness, WarningCount, assert_close};
    use fmu_runtime::Model;

    type F = Harness<FilterCapacitor>;

    /// The RC solution, written out separately from [`rc_voltage_v`].
    fn exact(v0: f64, i: f64, t: f64, r: f64, c: f64) -> f64 {
        let v_inf = -i * r;
        v_inf + (v0 - v_inf) * (-t / (r * c)).exp()
    }

    #[test]
    fn the_declaration_has_no_state_and_no_feedthrough() {
        let info = fmu_runtime::describe::<FilterCapacitor>().unwrap();
        assert!(info.states.is_empty(), "integrated exactly, not by the runtime's RK4");
        assert!(info.variable("bus.voltage").unwrap().depends_on.is_empty());
    }

    #[test]
    fn a_held_current_follows_the_closed_form_at_every_step() {
        let (c, r, v0, i) = (2.0e-3, 500.0, 600.0, 40.0);
        let mut f = F::init(&[("capacitance", c), ("resistance", r), ("voltageInitial", v0), ("bus.current", 40.0)]);
        assert_eq!(f.get("bus.voltage"), v0);
        let h = 0.01;
        for k in 1..=300 {
            f.step(h);
            let t = k as f64 * h;
            let v = f.get("bus.voltage");
            // tau = 1 s: the voltage goes from 600 V towards -R i = -20000 V.
            assert!((v - exact(v0, i, t, r, c)).abs() <= 1e-9 * v.abs().max(1.0), "{k}: {v}");
            assert_close(f.get("energy"), 0.5 * c * v * v, 1e-14);
            assert_close(f.get("power.loss"), v * v / r, 1e-14);
        }
    }

    #[test]
    fn the_result_does_not_depend_on_the_step_size() {
        let params = [("bus.current", -25.0), ("capacitance", 0.01), ("resistance", 100.0), ("voltageInitial", 28.0)];
        let mut one = F::init(&params);
        one.step(2.0);
        let mut many = F::init(&params);
        many.run(2.0, 0.001);
        let expected = exact(28.0, -25.0, 2.0, 100.0, 0.01);
        assert!((one.get("bus.voltage") - expected).abs() <= 1e-12 * expected.abs());
        assert!((many.get("bus.voltage") - expected).abs() <= 1e-9 * expected.abs());
    }

    #[test]
    fn a_changing_current_is_followed_step_by_step_and_setting_it_does_not_move_the_voltage() {
        let (c, r) = (CAPACITANCE_F, RESISTANCE_OHM);
        let mut f = F::init(&[]);
        let mut v = VOLTAGE_INITIAL_V;
        let h = 0.002;
        for k in 0..200 {
            let i = 30.0 * (k as f64 * 0.1).sin();
            let before = f.get("bus.voltage");
            f.set("bus.current", i);
            // No feedthrough: the new current does not change the voltage now.
            assert_eq!(f.get("bus.voltage").to_bits(), before.to_bits());
            f.step(h);
            v = exact(v, i, h, r, c);
            assert!((f.get("bus.voltage") - v).abs() <= 1e-9 * v.abs());
        }
    }

    #[test]
    fn energy_balances_over_a_step() {
        // d(C v^2 / 2)/dt = -i v - v^2 / R: over a step, the stored energy falls
        // by what the current takes out and what the resistor dissipates,
        // integrated here by Simpson's rule on the closed form.
        let (c, r, v0, i, h) = (1.0e-3, 50.0, 600.0, 10.0, 0.02);
        let mut f = F::init(&[("capacitance", c), ("resistance", r), ("voltageInitial", v0), ("bus.current", i)]);
        let e0 = f.get("energy");
        f.step(h);
        let n = 2000;
        let dt = h / n as f64;
        let power = |t: f64| {
            let v = exact(v0, i, t, r, c);
            i * v + v * v / r
        };
        let mut integral = power(0.0) + power(h);
        for k in 1..n {
            integral += if k % 2 == 1 { 4.0 } else { 2.0 } * power(k as f64 * dt);
        }
        integral *= dt / 3.0;
        let de = e0 - f.get("energy");
        assert!((de - integral).abs() <= 1e-9 * de.abs(), "{de} vs {integral}");
    }

    #[test]
    fn the_closed_form_keeps_its_digits_for_a_short_step_and_a_large_resistor() {
        // t << tau: v0 - i t / C to first order.
        let v = rc_voltage_v(600.0, 10.0, 1e-6, 1e12, 1e-3);
        assert!((v - (600.0 - 10.0 * 1e-6 / 1e-3)).abs() <= 1e-12 * 600.0);
        assert_eq!(rc_voltage_v(600.0, 10.0, 0.0, 1e3, 1e-3), 600.0);
        // t >> tau: the resistor's voltage -i R.
        assert_eq!(rc_voltage_v(600.0, 10.0, 1e6, 1e3, 1e-3), -1.0e4);
    }

    #[test]
    fn a_large_voltage_change_is_warned_about_once_after_the_step() {
        let mut f = F::init(&[("bus.current", 100.0)]);
        let mut log = WarningCount::default();
        // 100 A from 5 mF for 10 ms: about 200 V, a third of 600 V.
        f.step_logged(0.01, &mut log);
        assert_eq!(log.warnings, 0, "said at the next communication point");
        f.step_logged(0.01, &mut log);
        assert_eq!(log.warnings, 1, "{:?}", log.messages);
        let m = &log.messages[0];
        assert!(m.starts_with("FilterCapacitor: the step from t = 0 s to t = 0.01 s"), "{m}");
        assert!(m.contains("voltageChangeMax = 5%") && m.contains("reduce the step"), "{m}");
        f.run(0.1, 0.01);
        // Once only: the later steps say nothing more.
        let mut later = WarningCount::default();
        f.step_logged(0.01, &mut later);
        assert_eq!(later.warnings, 0);
    }

    #[test]
    fn small_steps_and_small_currents_say_nothing() {
        let mut f = F::init(&[("bus.current", 10.0)]);
        let mut log = WarningCount::default();
        for _ in 0..200 {
            f.step_logged(0.001, &mut log);
        }
        assert_eq!(log.warnings, 0, "{:?}", log.messages);
    }

    #[test]
    fn a_step_too_long_for_the_load_is_warned_about_even_below_voltage_change_max() {
        // 50 A at 100 V, a resistive load of 2 Ohm, with 1 mF: the held-current
        // coupling needs h < 2 tau atanh(100 / 500) = 4.05 ms; 10 ms changes
        // the voltage by less than voltageChangeMax = 1000 % but is too long.
        let (c, r, v0, i) = (1.0e-3, 10.0, 100.0, 50.0);
        let start = [("capacitance", c), ("resistance", r), ("voltageInitial", v0), ("bus.current", i)];
        let mut f = F::init(&[start.as_slice(), &[("voltageChangeMax", 10.0)]].concat());
        let mut log = WarningCount::default();
        f.step_logged(0.01, &mut log);
        f.step_logged(0.01, &mut log);
        assert_eq!(log.warnings, 1, "{:?}", log.messages);
        let limit = 2.0 * r * c * (v0 / (i * r)).atanh();
        assert!(log.messages[0].contains(&format!("only below h = {limit} s")), "{:?}", log.messages);
        assert!(coupling_unstable(i, v0, 0.01, r, c) && coupling_unstable(-i, v0, 0.01, r, c));
        assert!(!coupling_unstable(i, v0, 0.004, r, c));
        assert!(coupling_unstable(1e-9, 0.0, 1e-9, r, c), "at 0 V any current is too much");
        assert!(!coupling_unstable(0.0, 0.0, 1.0, r, c));
        // The bleeder alone carrying more than the load: no step is too long.
        assert_eq!(stable_step_limit_s(5.0, v0, r, c), f64::INFINITY);
        assert!(!coupling_unstable(5.0, v0, 1e9, r, c));
    }

    #[test]
    fn the_stability_test_matches_the_coupled_loop() {
        // Drive the capacitor with a resistive load i = v / R_load held over
        // each step: the loop is stable exactly when coupling_unstable says so.
        let (c, r, r_load) = (1.0e-3, 10.0, 0.5);
        for (h, stable) in [(0.0009, true), (0.00115, false)] {
            assert_eq!(!coupling_unstable(600.0 / r_load, 600.0, h, r, c), stable);
            let mut f = F::init(&[("capacitance", c), ("resistance", r), ("voltageInitial", 600.0)]);
            for _ in 0..200 {
                let v = f.get("bus.voltage");
                f.set("bus.current", v / r_load);
                f.step(h);
            }
            assert_eq!(f.get("bus.voltage").abs() < 600.0, stable, "h = {h}");
        }
    }

    #[test]
    fn bad_parameters_are_refused_with_their_names() {
        let e = F::init_err(&[("capacitance", 0.0)]);
        assert!(e.contains("\"capacitance\" = 0 is invalid") && e.contains("> 0 F"), "{e}");
        let e = F::init_err(&[("resistance", 0.0)]);
        assert!(e.contains("\"resistance\" = 0 is invalid"), "{e}");
        let mut i = F::fresh();
        let e = i.set_real(&[F::vr("capacitance")], &[-1.0]).unwrap_err().to_string();
        assert!(e.contains("capacitance"), "{e}");
        let e = F::init_err(&[("capacitance", 1e200), ("resistance", 1e200)]);
        assert!(e.contains("\"resistance\"") && e.contains("time constant overflows"), "{e}");
    }
}
