//! Three-Phase Diode Rectifier (IMPACT Toolbox v3.00 summary, section 7): a
//! full bridge of ideal diodes from three phase voltages to a DC voltage.
//! The DC voltage is the highest phase voltage minus the lowest; the DC
//! current enters at the highest phase and leaves at the lowest, so the AC
//! power [`super::three_phase::three_phase_power_w`] is exactly the DC
//! power. Ideal diodes conduct one way: a DC current asked to flow back is
//! blocked (no current, a warning once).

use fmu_runtime::block_variables;
use fmu_runtime::{Block, BlockError, DefaultExperiment, Documentation, Equation, Log};

use super::three_phase;

block_variables! {
    /// Ideal full-bridge diode rectifier: dc.voltage = max - min of the phase voltages.
    pub struct DiodeRectifier3Ph {
        /// Phase a voltage (to neutral) of the AC source
        #[input(name = "va", unit = "V")]
        va_v: f64 = 0.0,
        /// Phase b voltage (to neutral) of the AC source
        #[input(name = "vb", unit = "V")]
        vb_v: f64 = 0.0,
        /// Phase c voltage (to neutral) of the AC source
        #[input(name = "vc", unit = "V")]
        vc_v: f64 = 0.0,
        /// Current drawn from the rectifier's DC terminals by the DC side (the diodes carry only >= 0)
        #[input(name = "dc.current", unit = "A")]
        dc_current_a: f64 = 0.0,

        /// DC voltage, max(va, vb, vc) - min(va, vb, vc) (>= 0)
        #[output(name = "dc.voltage", unit = "V")]
        #[depends(va_v, vb_v, vc_v)]
        dc_voltage_v: f64 = 0.0,
        /// Phase a current drawn from the AC source: dc.current at the highest phase, -dc.current at the lowest, else 0
        #[output(name = "ia", unit = "A")]
        #[depends(va_v, vb_v, vc_v, dc_current_a)]
        ia_a: f64 = 0.0,
        /// Phase b current drawn from the AC source
        #[output(name = "ib", unit = "A")]
        #[depends(va_v, vb_v, vc_v, dc_current_a)]
        ib_a: f64 = 0.0,
        /// Phase c current drawn from the AC source
        #[output(name = "ic", unit = "A")]
        #[depends(va_v, vb_v, vc_v, dc_current_a)]
        ic_a: f64 = 0.0,
        /// True while dc.current < 0: the diodes block it, and no current flows
        #[output(name = "blocked")]
        #[depends(dc_current_a)]
        blocked: bool = false,

        /// True once the blocked warning has been sent
        #[local(name = "blocked.warned")]
        blocked_warned: bool = false,
    }
}

/// The phases that conduct: the index (0 a, 1 b, 2 c) of the highest
/// voltage, the first of equal ones, and of the lowest among the other two,
/// the last of equal ones, so that the two always differ (at equal voltages
/// the DC voltage is 0 and the current passes through two phases at the
/// same potential: no power, as on the DC side).
#[inline]
pub fn conducting_phases(voltages_v: [f64; 3]) -> (usize, usize) {
    let highest = if voltages_v[0] >= voltages_v[1] && voltages_v[0] >= voltages_v[2] {
        0
    } else if voltages_v[1] >= voltages_v[2] {
        1
    } else {
        2
    };
    let (first, second) = match highest {
        0 => (1, 2),
        1 => (0, 2),
        _ => (0, 1),
    };
    let lowest = if voltages_v[second] <= voltages_v[first] { second } else { first };
    (highest, lowest)
}

const EQ_DC_VOLTAGE: Equation = Equation {
    text: "dc.voltage = max(va, vb, vc) - min(va, vb, vc)",
    source: "IMPACT summary section 7 (Three-Phase Diode Rectifier: the difference between the maximum and the minimum phase \
             voltage, perfect diode switching); the six-pulse bridge with ideal diodes: the top diode of the highest \
             phase and the bottom diode of the lowest conduct (Mohan, Undeland, Robbins, Power Electronics, 3rd ed. \
             2003, chapter 5, the three-phase full-bridge rectifier)",
};
const EQ_CURRENTS: Equation = Equation {
    text: "I = max(dc.current, 0); i_highest = I, i_lowest = -I, the third phase 0 (phase currents drawn from the \
           AC source); so va ia + vb ib + vc ic = dc.voltage * I exactly",
    source: "Mohan, Undeland, Robbins 2003, chapter 5 (with no AC-side inductance the DC current commutates \
             instantly: it flows in through the highest phase's top diode and back out through the lowest phase's \
             bottom diode); Kirchhoff's current law at the bridge; Krause, Wasynczuk, Sudhoff 2002, section 3.3 \
             (three-phase power)",
};
const EQ_BLOCKED: Equation = Equation {
    text: "blocked = dc.current < 0; while blocked: ia = ib = ic = 0",
    source: "definition: an ideal diode conducts forward current only",
};

impl Block for DiodeRectifier3Ph {
    const IDENTIFIER: &'static str = "DiodeRectifier3Ph";
    const DESCRIPTION: &'static str = "Three-phase diode rectifier: ideal full bridge, dc.voltage = max - min phase voltage, the DC current through the highest and lowest phases";
    const DOCUMENTATION: Documentation = Documentation {
        impact_name: "Three-Phase Diode Rectifier",
        purpose: "Direct rectification of three phase voltages (a generator, a VoltageSource3Ph) to DC by a full \
            bridge of ideal diodes. The DC voltage is the highest phase voltage minus the lowest. The DC side \
            (a bus load, a DC current command) says what current it draws from the DC terminals; that current \
            enters the bridge at the phase with the highest voltage and leaves at the phase with the lowest, the \
            third phase carrying none, so the AC power va ia + vb ib + vc ic equals dc.voltage * dc.current \
            exactly (no losses: ideal diodes). Phase currents are those drawn from the AC source (positive into \
            the rectifier). Diodes conduct one way: a negative dc.current is blocked (all currents 0, `blocked` \
            true, a warning through the logger once).",
        equations: &[EQ_DC_VOLTAGE, EQ_CURRENTS, three_phase::EQ_THREE_PHASE_POWER, EQ_BLOCKED],
        default_data: "No parameters: ideal diodes. The start values are 0 V and 0 A.",
        limitations: "Ideal diodes (no forward drop, no reverse recovery) and no AC-side inductance, so there is \
            no commutation overlap and the DC voltage is the instantaneous max - min (its average over a balanced \
            cycle is 3 sqrt(3) / pi times the peak phase voltage); no DC-side filter: dc.voltage follows the \
            phase voltages sampled at each communication point. At equal phase voltages the current is assigned \
            to the first highest and the last lowest phase (the power is 0 either way). The blocked warning is \
            sent once per run.",
    };
    const DEFAULT_EXPERIMENT: DefaultExperiment =
        DefaultExperiment { start_time: 0.0, stop_time: 1.0, step_size: 0.01 };

    fmu_runtime::no_tables!();

    fn initialize(&mut self, _: &()) {
        self.blocked_warned = false;
    }

    fn discrete_update(&mut self, time: f64, _: &(), log: &mut dyn Log) -> Result<(), BlockError> {
        if self.dc_current_a < 0.0 && !self.blocked_warned {
            self.blocked_warned = true;
            log.warning(format_args!(
                "{}: dc.current = {} A at t = {time} s would flow back through the diodes: ideal diodes conduct \
                 one way, so the rectifier passes no current (ia = ib = ic = 0, blocked true) while dc.current < 0 \
                 (warned once)",
                Self::IDENTIFIER,
                self.dc_current_a
            ));
        }
        Ok(())
    }

    fn outputs(&mut self, _time: f64, _: &()) {
        let voltages_v = [self.va_v, self.vb_v, self.vc_v];
        let (highest, lowest) = conducting_phases(voltages_v);
        self.dc_voltage_v = voltages_v[highest] - voltages_v[lowest];
        self.blocked = self.dc_current_a < 0.0;
        let conducted_a = if self.blocked { 0.0 } else { self.dc_current_a };
        let mut currents_a = [0.0; 3];
        currents_a[highest] = conducted_a;
        currents_a[lowest] = -conducted_a;
        [self.ia_a, self.ib_a, self.ic_a] = currents_a;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{Harness, WarningCount, assert_close};

    type R = Harness<DiodeRectifier3Ph>;

    fn assert_balanced(r: &mut R) {
        let (va, vb, vc) = (r.get("va"), r.get("vb"), r.get("vc"));
        let p_ac = three_phase::three_phase_power_w(va, vb, vc, r.get("ia"), r.get("ib"), r.get("ic"));
        let p_dc = r.get("dc.voltage") * r.get("dc.current").max(0.0);
        let scale = va.abs().max(vb.abs()).max(vc.abs()) * r.get("dc.current").abs();
        assert!((p_ac - p_dc).abs() <= 1e-14 * scale.max(1e-300), "{p_ac} vs {p_dc}");
    }

    #[test]
    fn the_dc_voltage_is_max_minus_min_and_the_current_passes_highest_to_lowest() {
        let mut r = R::init(&[("va", 100.0), ("vb", -250.0), ("vc", 40.0), ("dc.current", 30.0)]);
        assert_eq!(r.get("dc.voltage"), 350.0);
        assert_eq!((r.get("ia"), r.get("ib"), r.get("ic")), (30.0, -30.0, 0.0));
        assert_balanced(&mut r);
        r.set("vc", 400.0);
        assert_eq!(r.get("dc.voltage"), 650.0);
        assert_eq!((r.get("ia"), r.get("ib"), r.get("ic")), (0.0, -30.0, 30.0));
        assert!(!r.get_bool("blocked"));
    }

    #[test]
    fn a_balanced_set_balances_at_every_angle_and_averages_3_sqrt3_over_pi() {
        let v = 325.0;
        let mut r = R::init(&[("dc.current", 120.0)]);
        let n = 3600;
        let mut sum = 0.0;
        for k in 0..n {
            let th = 2.0 * std::f64::consts::PI * k as f64 / n as f64;
            let shift = 2.0 * std::f64::consts::PI / 3.0;
            r.set("va", v * th.cos());
            r.set("vb", v * (th - shift).cos());
            r.set("vc", v * (th + shift).cos());
            r.step(1e-4);
            assert_balanced(&mut r);
            let vdc = r.get("dc.voltage");
            // Between sqrt(3) V cos(30 deg) = 1.5 V and sqrt(3) V (the line-to-line peak).
            assert!(vdc >= 1.5 * v * (1.0 - 1e-12) && vdc <= 3f64.sqrt() * v * (1.0 + 1e-12), "{vdc}");
            sum += vdc;
        }
        assert_close(sum / n as f64, 3.0 * 3f64.sqrt() / std::f64::consts::PI * v, 1e-5);
    }

    #[test]
    fn equal_voltages_give_zero_volts_and_two_distinct_conducting_phases() {
        assert_eq!(conducting_phases([5.0, 5.0, 5.0]), (0, 2));
        assert_eq!(conducting_phases([5.0, 5.0, 1.0]), (0, 2));
        assert_eq!(conducting_phases([1.0, 5.0, 5.0]), (1, 0));
        assert_eq!(conducting_phases([-1.0, -1.0, 3.0]), (2, 1));
        let mut r = R::init(&[("va", 7.0), ("vb", 7.0), ("vc", 7.0), ("dc.current", 10.0)]);
        assert_eq!(r.get("dc.voltage"), 0.0);
        assert_eq!(r.get("ia") + r.get("ib") + r.get("ic"), 0.0);
        assert_balanced(&mut r);
    }

    #[test]
    fn a_negative_dc_current_is_blocked_and_said_once() {
        let mut r = R::init(&[("va", 300.0), ("vb", -150.0), ("vc", -150.0), ("dc.current", -20.0)]);
        let mut log = WarningCount::default();
        r.step_logged(0.01, &mut log);
        r.step_logged(0.01, &mut log);
        assert!(r.get_bool("blocked"));
        assert_eq!((r.get("ia"), r.get("ib"), r.get("ic")), (0.0, 0.0, 0.0));
        assert_eq!(r.get("dc.voltage"), 450.0);
        assert_eq!(log.warnings, 1, "{:?}", log.messages);
        assert!(log.messages[0].starts_with("DiodeRectifier3Ph: dc.current = -20 A at t = 0 s"), "{:?}", log.messages);
        r.set("dc.current", 20.0);
        r.step_logged(0.01, &mut log);
        assert!(!r.get_bool("blocked"));
        assert_eq!((r.get("ia"), r.get("ib"), r.get("ic")), (20.0, 0.0, -20.0), "vb = vc: the last lowest");
    }
}
