//! Three-Phase, Line-Commutated Inverter (IMPACT Toolbox v3.00 summary,
//! section 7): a variable-frequency, variable-voltage six-step inverter
//! whose voltage follows the DC level, with perfect, instantaneous
//! switching. Each leg conducts for 180 degrees; the line-to-neutral
//! voltages of a balanced wye load are the six-step levels +-Vdc/3 and
//! +-2 Vdc/3, and their fundamental is 2 Vdc / pi peak. The bus current
//! follows from the power balance through a constant efficiency
//! ([`super::three_phase`], shared with the PWM inverter).
//!
//! The angle is integrated exactly, not by the runtime's RK4: the frequency
//! is held over each communication step, so theta(t) = theta_0 +
//! 2 pi f (t - t_0) is exact, t_0 the communication point where the
//! frequency last changed. [`Block::discrete_update`] records that anchor
//! (the angle, in periods, the frequency, the time) when the frequency
//! changes, and [`Block::outputs`] evaluates the angle from it at the end
//! time, so a held frequency accumulates no rounding step by step; the
//! levels switch at the first communication point at or after the angle
//! crosses each sixth of the period.

use fmu_runtime::block_variables;
use fmu_runtime::{Block, BlockError, DefaultExperiment, Documentation, Equation, Log};

use super::three_phase;

/// Phase a's line-to-neutral level in each sixth of the period, as a
/// fraction of the bus voltage: sector k is centred on theta = k pi / 3, so
/// va's fundamental is (2 Vdc / pi) cos(theta), in phase with
/// VoltageSource3Ph's va = amplitude cos(theta). Phase b lags by two
/// sectors (2 pi / 3), phase c leads by two.
pub const PHASE_A_LEVELS: [f64; 6] = [2.0 / 3.0, 1.0 / 3.0, -1.0 / 3.0, -2.0 / 3.0, -1.0 / 3.0, 1.0 / 3.0];

/// How close (in sixths of the period) the angle may come to the next
/// sixth and count as having reached it: the runtime's relative time
/// tolerance, so a crossing that falls on a communication point switches
/// there however the angle's sum rounded.
pub const SIXTH_TOLERANCE: f64 = 1e-9;

/// The sixth of the period (0..=5) that the angle `turns` (in periods,
/// [0, 1)) is in: sector k spans theta in [(2k - 1) pi / 6, (2k + 1) pi / 6).
#[inline]
pub fn sector(turns: f64) -> usize {
    let sixths = (6.0 * turns + 0.5 + SIXTH_TOLERANCE).floor();
    // sixths is in 0..=6 for turns in [0, 1); 6 is sector 0 again.
    (sixths as usize) % 6
}

/// The six-step line-to-neutral voltages (va, vb, vc) in `sector` for the
/// bus voltage `bus_voltage_v`.
#[inline]
pub fn six_step_voltages_v(sector: usize, bus_voltage_v: f64) -> [f64; 3] {
    [
        PHASE_A_LEVELS[sector] * bus_voltage_v,
        PHASE_A_LEVELS[(sector + 4) % 6] * bus_voltage_v,
        PHASE_A_LEVELS[(sector + 2) % 6] * bus_voltage_v,
    ]
}

/// The fractional part of a non-negative number of turns: in [0, 1).
#[inline]
fn wrap_turns(turns: f64) -> f64 {
    turns - turns.floor()
}

block_variables! {
    /// Six-step inverter: line-to-neutral levels ±Vdc/3, ±2Vdc/3 at the integrated angle.
    pub struct LineCommutatedInverter {
        /// DC bus voltage, from the block that holds it (must be > 0)
        #[input(name = "bus.voltage", unit = "V", min = 0.0)]
        bus_voltage_v: f64 = 600.0,
        /// Output frequency (>= 0), held over each step
        #[input(name = "frequency", unit = "Hz", min = 0.0)]
        frequency_hz: f64 = 0.0,
        // ia, ib, ic
        use crate::electrical::three_phase::load_currents;

        // efficiency
        use crate::electrical::three_phase::inverter_efficiency;

        /// Phase a line-to-neutral voltage: 2 Vdc/3, Vdc/3, -Vdc/3, -2 Vdc/3, -Vdc/3, Vdc/3 in the sixths centred on theta = 0, pi/3, ...
        #[output(name = "va", unit = "V")]
        #[depends(bus_voltage_v)]
        va_v: f64 = 0.0,
        /// Phase b line-to-neutral voltage: va's sequence lagging by 2 pi / 3
        #[output(name = "vb", unit = "V")]
        #[depends(bus_voltage_v)]
        vb_v: f64 = 0.0,
        /// Phase c line-to-neutral voltage: va's sequence leading by 2 pi / 3
        #[output(name = "vc", unit = "V")]
        #[depends(bus_voltage_v)]
        vc_v: f64 = 0.0,
        /// Angle theta = integral of 2 pi frequency dt, wrapped to [0, 2 pi) (exact for the frequency held over each step)
        #[output(name = "angle", unit = "rad")]
        #[depends()]
        angle_rad: f64 = 0.0,
        /// Peak of the line-to-neutral fundamental, 2 bus.voltage / pi (va's is fundamental * cos(angle))
        #[output(name = "fundamental", unit = "V")]
        #[depends(bus_voltage_v)]
        fundamental_v: f64 = 0.0,
        // bus.current, power.ac, power.loss
        use crate::electrical::three_phase::inverter_dc_side { inputs: (bus_voltage_v, ia_a, ib_a, ic_a) };

        /// The sixth of the period the angle is in (0..5, sector k centred on k pi / 3)
        #[local(name = "sector", unit = "1")]
        sector_index: f64 = 0.0,
        /// Angle when the frequency last changed, in periods ([0, 1))
        #[local(name = "anchor.turns", unit = "1")]
        anchor_turns: f64 = 0.0,
        /// The frequency held since then
        #[local(name = "anchor.frequency", unit = "Hz")]
        anchor_frequency_hz: f64 = 0.0,
        /// Time when the frequency last changed
        #[local(name = "anchor.time", unit = "s")]
        anchor_time_s: f64 = 0.0,
        /// Angle at the last evaluation, in periods ([0, 1)): angle / (2 pi)
        #[local(name = "turns", unit = "1")]
        turns: f64 = 0.0,
        /// True once the first step has started (before it, the angle is 0)
        #[local(name = "anchor.set")]
        anchor_set: bool = false,
    }
}

const EQ_ANGLE: Equation = Equation {
    text: "theta(t) = theta(t0) + 2 pi frequency (t - t0), t0 the communication point where the frequency last \
           changed (it is held over each step); angle = theta mod 2 pi",
    source: "definition of the angle of a rotating phasor, d(theta)/dt = 2 pi f, integrated exactly for f constant \
             over the step",
};
const EQ_LEVELS: Equation = Equation {
    text: "k = floor(6 theta / 2 pi + 1/2) mod 6 (the sixth centred on k pi / 3; a sixth reached within 1e-9 of it \
           counts as crossed); va = L[k] bus.voltage, vb = L[(k + 4) mod 6] bus.voltage, vc = L[(k + 2) mod 6] \
           bus.voltage, L = (2/3, 1/3, -1/3, -2/3, -1/3, 1/3)",
    source: "180-degree (six-step) operation of the three-phase bridge: pole voltages +-Vdc/2, each leg high for \
             half a period, b and c shifted by -+2 pi / 3; line-to-neutral van = (2 vaN - vbN - vcN) / 3 for a \
             balanced wye load (Krause, Wasynczuk, Sudhoff, Analysis of Electric Machinery and Drive Systems, 2nd \
             ed. 2002, the fully controlled three-phase bridge in 180-degree voltage-source operation; Mohan, \
             Undeland, Robbins, Power Electronics, 3rd ed. 2003, chapter 8, square-wave operation of three-phase \
             inverters); IMPACT summary section 7 (perfect, instantaneous switching)",
};
const EQ_FUNDAMENTAL: Equation = Equation {
    text: "fundamental = 2 bus.voltage / pi (peak line-to-neutral; va's fundamental is fundamental * cos(theta))",
    source: "Fourier series of the six-step wave: b1 = (4 / pi) (Vdc / 2) for the pole voltage, the common mode \
             carrying only triplen harmonics (Mohan, Undeland, Robbins 2003, chapter 8, square-wave operation: \
             V_LL1,rms = (sqrt(6) / pi) Vdc = 0.78 Vdc)",
};

impl LineCommutatedInverter {
    /// The angle (turns), sector and voltages at `time`.
    #[inline]
    fn evaluate(&mut self, time: f64) {
        if self.anchor_set {
            // Exact for the frequency held since the anchor (EQ_ANGLE); at a
            // step's own start (outputs asked again after new inputs are set)
            // the angle is the one the step starts from.
            let elapsed_s = time - self.anchor_time_s;
            self.turns = wrap_turns(self.anchor_turns + self.anchor_frequency_hz * elapsed_s);
        }
        self.angle_rad = std::f64::consts::TAU * self.turns;
        let k = sector(self.turns);
        self.sector_index = k as f64;
        // A bus at or below 0 V is an error at the next step; until then nothing is applied.
        let bus_voltage_v = self.bus_voltage_v.max(0.0);
        [self.va_v, self.vb_v, self.vc_v] = six_step_voltages_v(k, bus_voltage_v);
        self.fundamental_v = 2.0 * bus_voltage_v / std::f64::consts::PI;
        let ac_power_w =
            three_phase::three_phase_power_w(self.va_v, self.vb_v, self.vc_v, self.ia_a, self.ib_a, self.ic_a);
        self.draw_from_bus(ac_power_w, self.bus_voltage_v, self.efficiency);
    }
}

impl Block for LineCommutatedInverter {
    const IDENTIFIER: &'static str = "LineCommutatedInverter";
    const DESCRIPTION: &'static str = "Three-phase line-commutated (six-step) inverter: levels +-Vdc/3, +-2Vdc/3 at the integrated angle, fundamental 2Vdc/pi, bus current from the power balance";
    const DOCUMENTATION: Documentation = Documentation {
        impact_name: "Three-Phase, Line-Commutated Inverter",
        purpose: "A variable-frequency inverter whose voltage follows the DC bus level, with perfect, instantaneous \
            switching (the IMPACT summary's continuous voltage mode: no transients in the output voltage). Each leg of the \
            bridge is switched to the positive and to the negative rail for half a period each (180-degree, \
            six-step operation), so the line-to-neutral voltages of a balanced wye load step through +-Vdc/3 and \
            +-2 Vdc/3, changing at each sixth of the period of the angle theta = integral of 2 pi frequency dt. \
            The sixths are centred on theta = k pi / 3, so that va's fundamental, 2 Vdc / pi peak, is in phase \
            with cos(theta), as VoltageSource3Ph's va and AbcToQd0's q axis are. The angle is integrated exactly \
            for the frequency held over each step, and the levels switch at the first communication point at or \
            after each sixth is crossed. The load currents are inputs; the inverter draws from the DC bus the \
            current that the AC power va ia + vb ib + vc ic takes through a constant efficiency, in both \
            directions (a load feeding power back feeds the bus). A bus at or below 0 V, or a negative \
            frequency, is an error.",
        equations: &[
            EQ_ANGLE,
            EQ_LEVELS,
            EQ_FUNDAMENTAL,
            three_phase::EQ_THREE_PHASE_POWER,
            three_phase::EQ_INVERTER_BALANCE,
            three_phase::EQ_DEAD_BUS,
        ],
        default_data: "Efficiency 0.97 (the Controlled Converter's: a notional bridge of a ~150 kW traction drive \
            at its rated point); bus.voltage 600 V (the notional main bus: levels +-200 V and +-400 V, fundamental \
            382 V peak); frequency 0 Hz (the angle at rest, sector 0). Made up for this project, not measured data.",
        limitations: "Ideal, instantaneous switching and no commutation overlap; the levels are sampled at the \
            communication points, so the step must be well below a sixth of the period (h << 1 / (6 f)) for the \
            waveform to be seen, and a switching instant between two points shows at the later one. The voltage \
            magnitude is set by the bus alone (no voltage control within the inverter); constant efficiency. \
            Negative frequencies (the reverse phase sequence) are not accepted: swap two phases instead.",
    };
    const DEFAULT_EXPERIMENT: DefaultExperiment =
        DefaultExperiment { start_time: 0.0, stop_time: 1.0, step_size: 0.01 };

    fmu_runtime::no_tables!();

    fn validate(&self, _: &()) -> Result<(), BlockError> {
        self.check_inverter()
    }

    fn initialize(&mut self, _: &()) {
        self.turns = 0.0;
        self.anchor_turns = 0.0;
        self.anchor_frequency_hz = 0.0;
        self.anchor_time_s = 0.0;
        self.anchor_set = false;
    }

    fn discrete_update(&mut self, time: f64, _: &(), _log: &mut dyn Log) -> Result<(), BlockError> {
        three_phase::check_bus_voltage(self.bus_voltage_v)?;
        if self.frequency_hz < 0.0 {
            return Err(BlockError::Physics {
                variable: "frequency",
                value: self.frequency_hz,
                reason: "must be >= 0 (for the reverse phase sequence, swap two phases)",
            });
        }
        // A new frequency from this communication point on: the angle is
        // anchored here, so that while it is held theta = 2 pi (anchor.turns
        // + f (t - anchor.time)) is evaluated from one point, not summed step
        // by step.
        if !self.anchor_set || self.frequency_hz != self.anchor_frequency_hz {
            self.anchor_turns = self.turns;
            self.anchor_frequency_hz = self.frequency_hz;
            self.anchor_time_s = time;
            self.anchor_set = true;
        }
        Ok(())
    }

    fn outputs(&mut self, time: f64, _: &()) {
        self.evaluate(time);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{Harness, Value, assert_close};
    use std::f64::consts::PI;

    type L = Harness<LineCommutatedInverter>;

    /// Two angles equal modulo 2 pi, to `tol` rad.
    #[track_caller]
    fn assert_same_angle(a: f64, b: f64, tol: f64) {
        let d = (a - b).rem_euclid(2.0 * PI);
        assert!(d.min(2.0 * PI - d) <= tol, "{a} vs {b}");
        assert!((0.0..2.0 * PI).contains(&a), "{a} is not wrapped to [0, 2 pi)");
    }

    #[test]
    fn the_six_levels_and_their_fundamental() {
        let v = 600.0;
        let expected = [
            [400.0, -200.0, -200.0],
            [200.0, 200.0, -400.0],
            [-200.0, 400.0, -200.0],
            [-400.0, 200.0, 200.0],
            [-200.0, -200.0, 400.0],
            [200.0, -400.0, 200.0],
        ];
        for (k, e) in expected.iter().enumerate() {
            let got = six_step_voltages_v(k, v);
            for x in 0..3 {
                assert_close(got[x], e[x], 1e-15);
            }
            assert!((got[0] + got[1] + got[2]).abs() < 1e-12, "a balanced wye: no zero sequence");
        }
        // The fundamental of va over a period, by the midpoint rule on 6000 points (exact for a step wave
        // whose steps fall on the grid): (1 / pi) int va cos(theta) dtheta = 2 Vdc / pi.
        let n = 6000;
        let b1: f64 = (0..n)
            .map(|j| {
                let turns = (j as f64 + 0.5) / n as f64;
                six_step_voltages_v(sector(turns), v)[0] * (2.0 * PI * turns).cos()
            })
            .sum::<f64>()
            * 2.0
            / n as f64;
        assert_close(b1, 2.0 * v / PI, 1e-6);
    }

    #[test]
    fn the_levels_switch_at_the_step_where_the_angle_crosses_each_sixth() {
        // 50 Hz in steps of 1/1200 s: 1/24 of a period, a quarter of a sector per step; the first switching
        // (theta = pi/6, 1/12 period) falls on the 2nd communication point, then one every 4 steps.
        let mut l = L::init(&[("frequency", 50.0)]);
        assert_eq!(l.get("va"), 400.0);
        let h = 1.0 / 1200.0;
        let mut switches = Vec::new();
        let mut last = l.get("sector");
        for n in 1..=48 {
            l.step(h);
            let s = l.get("sector");
            if s != last {
                switches.push(n);
            }
            last = s;
            assert_same_angle(l.get("angle"), 2.0 * PI * n as f64 / 24.0, 1e-12);
            assert_eq!(s as usize, ((n + 2) / 4) % 6, "step {n}");
        }
        assert_eq!(switches, vec![2, 6, 10, 14, 18, 22, 26, 30, 34, 38, 42, 46]);
        assert_close(l.get("fundamental"), 1200.0 / PI, 1e-15);
    }

    #[test]
    fn the_angle_is_exact_over_many_steps_and_any_step_size() {
        let mut one = L::init(&[("frequency", 37.3)]);
        one.step(2.5);
        let mut many = L::init(&[("frequency", 37.3)]);
        many.run(2.5, 1e-4);
        let expected = 2.0 * PI * 37.3 * 2.5;
        assert_same_angle(one.get("angle"), expected, 1e-12);
        // Many steps: exact for the time the runtime reached by adding them up.
        let time = many.instance.time();
        assert!((time - 2.5).abs() < 1e-11);
        assert_same_angle(many.get("angle"), 2.0 * PI * 37.3 * time, 1e-11);
        // A change of frequency re-anchors the angle where it is.
        let before = many.get("angle");
        many.set("frequency", 10.0);
        many.step(0.01);
        assert_same_angle(many.get("angle"), before + 2.0 * PI * 10.0 * (many.instance.time() - time), 1e-11);
    }

    #[test]
    fn the_bus_pays_the_load_power_through_the_efficiency_both_ways() {
        let mut l = L::init(&[("frequency", 60.0), ("ia", 120.0), ("ib", -60.0), ("ic", -60.0)]);
        l.step(1e-4);
        // Sector 0: va = 400, vb = vc = -200.
        let p = 400.0 * 120.0 + 200.0 * 60.0 * 2.0;
        assert_close(l.get("power.ac"), p, 1e-15);
        assert_close(l.get("bus.current"), p / 0.97 / 600.0, 1e-14);
        l.set("ia", -120.0);
        l.set("ib", 60.0);
        l.set("ic", 60.0);
        assert_close(l.get("bus.current"), -0.97 * p / 600.0, 1e-14);
        assert!(l.get("power.loss") > 0.0);
    }

    #[test]
    fn a_dead_bus_and_a_negative_frequency_are_errors_naming_them() {
        let mut l = L::init(&[("bus.voltage", 0.0), ("ia", 10.0)]);
        assert_eq!((l.get("va"), l.get("bus.current")), (0.0, 0.0));
        let e = l.step_err(0.01);
        assert!(e.contains("\"bus.voltage\" = 0: an inverter needs a DC bus above 0 V"), "{e}");
        let mut l = L::init(&[("frequency", -1.0)]);
        let e = l.step_err(0.01);
        assert!(e.contains("\"frequency\" = -1: must be >= 0"), "{e}");
        let e = L::init_err_with(&[("efficiency", Value::Real(0.0))]);
        assert!(e.contains("\"efficiency\" = 0 is invalid"), "{e}");
    }
}
