//! High Powered Microwave (IMPACT Toolbox v3.00 summary, section 8): the power
//! supply draw of an HPM weapon on a high-voltage DC source. While
//! triggered, and only while the source voltage is inside its band, it draws
//! the current that keeps its peak pulsed power over a duty cycle of onTime
//! on, offTime off, repeated, the cycle starting when the trigger rises.
//!
//! The draw is sampled at communication points: the power at a point is the
//! one drawn over the step that follows it. The phase in the cycle is
//! computed from the time since the trigger rose with a tolerance of the
//! runtime's (1e-9 relative), so a switching instant that falls on a
//! communication point switches there, never one step late through the
//! rounding of sums of steps: with steps that divide onTime and offTime,
//! every period radiates for exactly onTime.

use fmu_runtime::block_variables;
use fmu_runtime::{Block, BlockError, DefaultExperiment, Documentation, Equation, Log};

use crate::storage;

/// Default peak power drawn while radiating: a notional 1 MW HPM (10 A from 100 kV).
pub const PEAK_POWER_W: f64 = 1.0e6;
/// The IMPACT summary's duty cycle: 0.5 s at peak power...
pub const ON_TIME_S: f64 = 0.5;
/// ... then 1 s at zero power, repeated.
pub const OFF_TIME_S: f64 = 1.0;
/// The IMPACT summary's source voltage band: 80 kV ...
pub const VOLTAGE_MIN_V: f64 = 80.0e3;
/// ... to 113 kV.
pub const VOLTAGE_MAX_V: f64 = 113.0e3;
/// Relative tolerance on times, the runtime's on communication points.
pub const TIME_TOLERANCE: f64 = 1e-9;

/// Where `elapsed_s` (time since the cycle started, >= 0) falls in a cycle
/// of `period_s`: the phase in [0, period), with an instant within the
/// tolerance `tolerance_s` of a period boundary taken as that boundary.
#[inline]
pub fn cycle_phase_s(elapsed_s: f64, period_s: f64, tolerance_s: f64) -> f64 {
    let periods = ((elapsed_s + tolerance_s) / period_s).floor();
    (elapsed_s - periods * period_s).max(0.0)
}

/// Whether the phase `phase_s` is in the on part [0, onTime) of the cycle,
/// an instant within `tolerance_s` of onTime being already off.
#[inline]
pub fn in_on_window(phase_s: f64, on_time_s: f64, tolerance_s: f64) -> bool {
    phase_s < on_time_s - tolerance_s
}

block_variables! {
    /// A pulsed load on a high-voltage source: peak power on a duty cycle while triggered and inside the band.
    pub struct HighPowerMicrowave {
        /// Voltage of the high-voltage DC source (the range a source for the 80 to 113 kV band spans)
        #[input(name = "bus.voltage", unit = "V", display_unit = "kV", min = 0.0, max = 150.0e3)]
        bus_voltage_v: f64 = 100.0e3,
        /// Operate: while true the duty cycle runs, starting when it rises
        #[input(name = "trigger")]
        trigger: bool = false,

        /// Power drawn while radiating
        #[parameter(name = "peakPower", unit = "W", display_unit = "kW", min = 0.0)]
        peak_power_w: f64 = PEAK_POWER_W,
        /// Time at peak power in each cycle
        #[parameter(name = "onTime", unit = "s", min = 0.0)]
        on_time_s: f64 = ON_TIME_S,
        /// Time at zero power in each cycle, after the on time
        #[parameter(name = "offTime", unit = "s", min = 0.0)]
        off_time_s: f64 = OFF_TIME_S,
        /// Lowest source voltage at which the HPM draws current
        #[parameter(name = "voltageMin", unit = "V", display_unit = "kV", min = 0.0)]
        voltage_min_v: f64 = VOLTAGE_MIN_V,
        /// Highest source voltage at which the HPM draws current
        #[parameter(name = "voltageMax", unit = "V", display_unit = "kV", min = 0.0)]
        voltage_max_v: f64 = VOLTAGE_MAX_V,

        /// Current drawn from the source, power / bus.voltage
        #[output(name = "bus.current", unit = "A")]
        #[depends(bus_voltage_v, trigger)]
        bus_current_a: f64 = 0.0,
        /// Power drawn from the source: peakPower while radiating, else 0
        #[output(name = "power", unit = "W", display_unit = "kW")]
        #[depends(bus_voltage_v, trigger)]
        power_w: f64 = 0.0,
        /// True while triggered, in the on part of the cycle and inside the voltage band
        #[output(name = "radiating")]
        #[depends(bus_voltage_v, trigger)]
        radiating: bool = false,

        /// The trigger at the last communication point (its rise starts a cycle)
        #[local(name = "trigger.previous")]
        trigger_previous: bool = false,
        /// Time at which the trigger last rose
        #[local(name = "cycle.start", unit = "s",
                variability = Some(fmu_runtime::variables::Variability::Discrete))]
        cycle_start_s: f64 = 0.0,
        /// Time into the present cycle (0 while not triggered)
        #[local(name = "cycle.phase", unit = "s")]
        cycle_phase_s: f64 = 0.0,
        /// Power drawn over the present step, fixed at its communication point
        #[local(name = "power.held", unit = "W", display_unit = "kW",
                variability = Some(fmu_runtime::variables::Variability::Discrete))]
        power_held_w: f64 = 0.0,
        /// Energy drawn from the source since the start (a continuous state)
        #[local(name = "energy.fromBus", unit = "J", display_unit = "MJ")]
        energy_from_bus_j: f64 = 0.0,
        /// Power drawn, power.held
        #[local(name = "der(energy.fromBus)", unit = "W", derivative_of = "energy.fromBus")]
        der_energy_from_bus_w: f64 = 0.0,
    }
}

const EQ_CYCLE: Equation = Equation {
    text: "phase = (t - t_rise) mod (onTime + offTime), t_rise the communication point where trigger rose; on = \
           trigger and phase < onTime (instants within 1e-9 * max(1, |t|) of a switching instant taken as it)",
    source: "IMPACT summary section 8 (HPM: 0.5 s at peak power, then 1 s at zero power, repeated, while the trigger signals \
             operation)",
};
const EQ_BAND: Equation = Equation {
    text: "radiating = on and voltageMin <= bus.voltage <= voltageMax; power = peakPower if radiating else 0; \
           bus.current = power / bus.voltage",
    source: "IMPACT summary section 8 (current drawn only inside the 80 to 113 kV band, at the level of the peak pulsed \
             power); P = V I",
};

impl HighPowerMicrowave {
    /// The phase in the cycle at `time`, and whether the cycle is on: a
    /// trigger that is true but was not at the last communication point
    /// rises now.
    #[inline]
    fn cycle_at(&self, time: f64) -> (f64, bool) {
        if !self.trigger {
            return (0.0, false);
        }
        let start_s = if self.trigger_previous { self.cycle_start_s } else { time };
        let tolerance_s = TIME_TOLERANCE * time.abs().max(1.0);
        let phase_s = cycle_phase_s(time - start_s, self.on_time_s + self.off_time_s, tolerance_s);
        (phase_s, in_on_window(phase_s, self.on_time_s, tolerance_s))
    }

    /// Every output at `time` (IMPACT summary section 8: peak power while on and inside the band).
    #[inline]
    fn evaluate(&mut self, time: f64) {
        let (phase_s, on) = self.cycle_at(time);
        self.cycle_phase_s = phase_s;
        let in_band = self.bus_voltage_v >= self.voltage_min_v && self.bus_voltage_v <= self.voltage_max_v;
        self.radiating = on && in_band;
        self.power_w = if self.radiating { self.peak_power_w } else { 0.0 };
        self.bus_current_a = storage::bus_current_a(self.power_w, self.bus_voltage_v);
    }
}

impl Block for HighPowerMicrowave {
    const IDENTIFIER: &'static str = "HighPowerMicrowave";
    const DESCRIPTION: &'static str = "High powered microwave: peak power drawn from a high-voltage source on a 0.5 s on, 1 s off duty cycle inside 80..113 kV";
    const DOCUMENTATION: Documentation = Documentation {
        impact_name: "High Powered Microwave",
        purpose: "The power supply draw of a high powered microwave weapon, driven from a high-voltage DC source on \
            which it imposes pulsed current loads. While `trigger` is true it runs a duty cycle that starts when \
            the trigger rises: peakPower for onTime, nothing for offTime, repeated; it draws the current \
            peakPower / bus.voltage that keeps the peak pulsed power, and only while the source voltage is inside \
            [voltageMin, voltageMax] (80 to 113 kV in the IMPACT summary); outside the band it draws nothing (the cycle's \
            timing runs on). It is the user's responsibility that the source can deliver these pulses and hold its \
            voltage. The draw is sampled at communication points: the power at a point is the one drawn over the \
            step that follows, and the phase is computed from the time since the rise with a tolerance, so that \
            switching instants on communication points are exact and the duty cycle over many periods has no \
            drift.",
        equations: &[EQ_CYCLE, EQ_BAND],
        default_data: "The IMPACT summary's duty cycle (onTime 0.5 s, offTime 1 s) and voltage band (80 to 113 kV); a notional \
            1 MW peak power (10 A at 100 kV, 0.33 MW on average over the cycle) on its own high-voltage supply of the \
            ~20 t hybrid-electric tracked vehicle. Made up for this project, not measured data.",
        limitations: "The supply draw only: no microwave output, no pulse shape within the on time (the peak power \
            is drawn as a constant), no losses of its own. The switching follows communication points: when a \
            step does not divide onTime and offTime, the draw switches at the first communication point at or \
            after each switching instant (in Model Exchange each switching instant is a time event, exact). A trigger that falls stops the draw at once; a new rise starts a new \
            cycle.",
    };
    const DEFAULT_EXPERIMENT: DefaultExperiment =
        DefaultExperiment { start_time: 0.0, stop_time: 5.0, step_size: 0.01 };

    fmu_runtime::no_tables!();

    fn validate(&self, _: &()) -> Result<(), BlockError> {
        storage::check_positive("onTime", self.on_time_s, "must be > 0 (the time at peak power in each cycle)")?;
        storage::check_positive(
            "voltageMin",
            self.voltage_min_v,
            "must be > 0 (the current drawn is peakPower / bus.voltage inside the band)",
        )?;
        if self.voltage_max_v < self.voltage_min_v {
            return Err(BlockError::InvalidParameter {
                name: "voltageMax",
                value: self.voltage_max_v,
                reason: "must be >= voltageMin (the band in which the HPM draws current)",
            });
        }
        Ok(())
    }

    fn initialize(&mut self, _: &()) {
        self.trigger_previous = false;
        self.cycle_start_s = 0.0;
        self.power_held_w = 0.0;
        self.energy_from_bus_j = 0.0;
        self.der_energy_from_bus_w = 0.0;
    }

    fn discrete_update(&mut self, time: f64, _: &(), log: &mut dyn Log) -> Result<(), BlockError> {
        if self.trigger && !self.trigger_previous {
            // The trigger rose: a cycle starts at this communication point.
            self.cycle_start_s = time;
            log.event(format_args!("HighPowerMicrowave: trigger rose at t = {time} s, duty cycle started"));
        }
        self.trigger_previous = self.trigger;
        // The power at this point is drawn over the step that follows it.
        self.evaluate(time);
        self.power_held_w = self.power_w;
        Ok(())
    }

    fn derivatives(&mut self, _time: f64, _: &()) {
        self.der_energy_from_bus_w = self.power_held_w;
    }

    /// Model Exchange: the duty cycle's next switching instant (the end of
    /// the on time, or the next period's start) is a time event, so that
    /// the draw switches exactly there and not at the integrator's next step.
    fn next_event_time(&self, time: f64, _: &()) -> Option<f64> {
        if !self.trigger || !self.trigger_previous {
            return None;
        }
        let period_s = self.on_time_s + self.off_time_s;
        let (phase_s, on) = self.cycle_at(time);
        let period_start_s = time - phase_s;
        Some(if on { period_start_s + self.on_time_s } else { period_start_s + period_s })
    }

    fn outputs(&mut self, time: f64, _: &()) {
        self.evaluate(time);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{Harness, assert_close};

    type H = Harness<HighPowerMicrowave>;

    #[test]
    fn the_next_switching_instant_is_the_next_time_event() {
        let mut m = H::init(&[]);
        let next = |m: &H, t: f64| m.instance.block.next_event_time(t, m.tables());
        assert_eq!(next(&m, 0.0), None, "no cycle runs before a trigger");
        m.step(0.2);
        m.set_bool("trigger", true);
        m.step(0.1); // the cycle started at 0.2: on until 0.7, off until 1.7
        assert!((next(&m, 0.3).unwrap() - 0.7).abs() < 1e-12);
        assert!((next(&m, 0.7).unwrap() - 1.7).abs() < 1e-12, "at the switch off, the next period's start");
        assert!((next(&m, 1.7).unwrap() - 2.2).abs() < 1e-12);
        m.set_bool("trigger", false);
        m.step(0.1);
        assert_eq!(next(&m, 0.4), None, "a fallen trigger stops the cycle");
    }

    #[test]
    fn the_duty_cycle_is_exact_over_many_periods() {
        let mut m = H::init(&[]);
        m.step(0.01);
        m.set_bool("trigger", true);
        assert!(m.get_bool("radiating"), "the rise is seen at once");
        let mut on_steps = Vec::new();
        for period in 0..10 {
            let mut on = 0;
            for _ in 0..150 {
                if m.get_bool("radiating") {
                    on += 1;
                }
                m.step(0.01);
            }
            on_steps.push((period, on));
        }
        assert!(on_steps.iter().all(|&(_, on)| on == 50), "{on_steps:?}");
        assert_close(m.get("energy.fromBus"), 10.0 * PEAK_POWER_W * ON_TIME_S, 1e-12);
    }

    #[test]
    fn outside_the_band_it_draws_nothing() {
        let mut m = H::init(&[]);
        m.set_bool("trigger", true);
        for (v, on) in [(79_999.0, false), (80.0e3, true), (113.0e3, true), (113_001.0, false), (0.0, false)] {
            m.set("bus.voltage", v);
            assert_eq!(m.get_bool("radiating"), on, "{v}");
            let p = if on { PEAK_POWER_W } else { 0.0 };
            assert_eq!(m.get("power"), p);
            assert_eq!(m.get("bus.current"), if on { p / v } else { 0.0 });
        }
    }

    #[test]
    fn a_new_rise_restarts_the_cycle() {
        let mut m = H::init(&[]);
        m.set_bool("trigger", true);
        m.run(0.7, 0.01);
        assert!(!m.get_bool("radiating"));
        m.set_bool("trigger", false);
        m.step(0.01);
        m.set_bool("trigger", true);
        m.step(0.01);
        assert!(m.get_bool("radiating"));
        assert_close(m.get("cycle.phase"), 0.01, 1e-9);
    }

    #[test]
    fn bad_parameters_are_refused_with_their_names() {
        assert!(H::init_err(&[("onTime", 0.0)]).contains("\"onTime\" = 0"));
        assert!(H::init_err(&[("voltageMin", 0.0)]).contains("\"voltageMin\" = 0"));
        assert!(H::init_err(&[("voltageMax", 70.0e3)]).contains("\"voltageMax\" = 70000"));
    }
}
