//! Dynamic Electrical Controller (IMPACT Toolbox v3.00 summary, section 3,
//! "Dynamic Electrical Controllers"): the dynamic bus current of a traction
//! drive for a commanded torque at a given bus voltage. The drive's closed
//! current loop is a first-order lag from the command to the shaft torque;
//! the command is limited to +-torqueMax (the current limit) and to a
//! shaft power of +-powerMax (the converter's rating) at the present
//! speed; the bus current follows from the shaft power through the
//! converter balance of `loads::electrical::converter`, the efficiency
//! applied in the direction of power flow.

use fmu_runtime::block_variables;
use fmu_runtime::{Block, BlockError, DefaultExperiment, Documentation, Equation, Log};

use loads::electrical::converter;

/// Default time constant of the closed current loop: 5 ms, a torque
/// bandwidth of 1 / (2 pi 5 ms) = 32 Hz, the response of a traction drive's
/// torque loop (its inner current loop faster still).
pub const TIME_CONSTANT_S: f64 = 5.0e-3;
/// Default torque limit: the notional traction motor's rated torque,
/// 150 kW at its 3000 rpm base speed, 150e3 / (3000 * 2 pi / 60) = 477.5 N.m
/// (crate::pm's derivation).
pub const TORQUE_MAX_N_M: f64 = 477.464_829_275_686;
/// Default power limit: the notional traction motor's 150 kW.
pub const POWER_MAX_W: f64 = 150.0e3;
/// Default efficiency from the bus to the shaft: 0.95, the notional PM
/// motor's 98.1 % at its rated point (crate::pm: 2.85 kW of copper loss at
/// 150 kW) times the Controlled Converter's 0.97, rounded down.
pub const EFFICIENCY: f64 = 0.95;
/// Default largest RK4 sub-step: a tenth of the time constant, where RK4's
/// factor R(-h / tau) matches exp(-h / tau) to 1e-7 relative.
pub const MAX_STEP_S: f64 = 0.5e-3;

block_variables! {
    /// A traction drive's torque loop as a first-order lag, its limits, and its bus current.
    pub struct DynamicBusController {
        /// Torque the drive is asked to apply to the shaft (motor convention: positive in the direction of positive speed)
        #[input(name = "torque.command", unit = "N.m")]
        torque_command_n_m: f64 = 0.0,
        /// Measured mechanical shaft speed, held over each step
        #[input(name = "shaft.speed", unit = "rad/s", display_unit = "rpm")]
        shaft_speed_rad_s: f64 = 0.0,
        /// DC bus voltage, from the block that holds it (must be > 0)
        #[input(name = "bus.voltage", unit = "V", min = 0.0)]
        bus_voltage_v: f64 = 600.0,

        /// Time constant of the closed current loop: the first-order lag from the limited command to shaft.torque
        #[parameter(name = "timeConstant", unit = "s", display_unit = "ms", min = 0.0)]
        time_constant_s: f64 = TIME_CONSTANT_S,
        /// Largest torque magnitude (the drive's current limit)
        #[parameter(name = "torqueMax", unit = "N.m", min = 0.0)]
        torque_max_n_m: f64 = TORQUE_MAX_N_M,
        /// Largest shaft power magnitude |shaft.torque * shaft.speed| (the drive's rating)
        #[parameter(name = "powerMax", unit = "W", display_unit = "kW", min = 0.0)]
        power_max_w: f64 = POWER_MAX_W,
        /// Efficiency between the bus and the shaft (converter and machine), applied in the direction of power flow
        #[parameter(name = "efficiency", unit = "1", min = 0.0, max = 1.0)]
        efficiency: f64 = EFFICIENCY,
        /// Largest internal RK4 step of the lag (at most 2 timeConstant)
        #[parameter(name = "integrator.maxStep", unit = "s", min = 1e-9)]
        max_step_s: f64 = MAX_STEP_S,

        /// Torque the drive applies to the shaft: the limited command through the lag (a continuous state, within the limits)
        #[output(name = "shaft.torque", unit = "N.m")]
        #[depends(shaft_torque_n_m)]
        shaft_torque_n_m: f64 = 0.0,
        /// Current drawn from the bus: T w / (efficiency bus.voltage) motoring, efficiency T w / bus.voltage generating
        #[output(name = "bus.current", unit = "A")]
        #[depends(shaft_torque_n_m, shaft_speed_rad_s, bus_voltage_v)]
        bus_current_a: f64 = 0.0,
        /// Power lost between the bus and the shaft, bus.voltage * bus.current - shaft.torque * shaft.speed (>= 0)
        #[output(name = "power.loss", unit = "W", display_unit = "kW")]
        #[depends(shaft_torque_n_m, shaft_speed_rad_s)]
        power_loss_w: f64 = 0.0,
        /// True while |torque.command| is beyond the torque or power limit at the present speed
        #[output(name = "torque.limited")]
        #[depends(torque_command_n_m, shaft_speed_rad_s)]
        torque_limited: bool = false,

        /// Rate of change of the shaft torque, (torque.reference - shaft.torque) / timeConstant
        #[local(name = "der(shaft.torque)", unit = "N.m/s", derivative_of = "shaft.torque")]
        der_shaft_torque_n_m_s: f64 = 0.0,
        /// The command limited to +-torque.limit, held over the step: the lag's input
        #[local(name = "torque.reference", unit = "N.m")]
        torque_reference_n_m: f64 = 0.0,
        /// The torque limit at the speed held over the step, min(torqueMax, powerMax / |shaft.speed|)
        #[local(name = "torque.limit", unit = "N.m")]
        torque_limit_n_m: f64 = TORQUE_MAX_N_M,
    }
}

/// The largest torque magnitude at `shaft_speed_rad_s`: torqueMax, or
/// powerMax / |w| where that is lower (written without dividing, so a
/// shaft at rest has the torque limit alone).
#[inline]
pub fn torque_limit_n_m(torque_max_n_m: f64, power_max_w: f64, shaft_speed_rad_s: f64) -> f64 {
    let speed_rad_s = shaft_speed_rad_s.abs();
    if power_max_w < torque_max_n_m * speed_rad_s { power_max_w / speed_rad_s } else { torque_max_n_m }
}

const EQ_LIMIT: Equation = Equation {
    text: "torque.limit = min(torqueMax, powerMax / |shaft.speed|) (torqueMax at rest); torque.reference = \
           min(max(torque.command, -torque.limit), torque.limit); torque.limited = |torque.command| > torque.limit",
    source: "the constant-torque and constant-power regions of a traction motor's torque-speed envelope: the \
             torque limited by the current below base speed, the power by the drive's rating above it (M. Ehsani, \
             Y. Gao, A. Emadi, Modern Electric, Hybrid Electric, and Fuel Cell Vehicles, 2nd ed., CRC 2010, the \
             chapter on vehicle propulsion characteristics); IMPACT summary section 3 (a torque command at a bus voltage)",
};
const EQ_LAG: Equation = Equation {
    text: "timeConstant * d(shaft.torque)/dt = torque.reference - shaft.torque, torque.reference and the limit held \
           over each step; at each communication point shaft.torque is brought within +-torque.limit at the new \
           speed; for a held reference, shaft.torque(t) = ref + (T0 - ref) exp(-t / timeConstant)",
    source: "the closed current (torque) loop of a vector-controlled drive reduced to a first-order response; \
             a first-order system's step response (K. Ogata, Modern Control Engineering, 5th ed., Prentice Hall \
             2010, chapter 5, first-order systems); the clamp at a communication point because the drive cannot \
             apply more than the limit at the new speed",
};
const EQ_BUS: Equation = Equation {
    text: "P = shaft.torque * shaft.speed; P_dc = P / efficiency motoring (P > 0), efficiency * P generating; \
           bus.current = P_dc / bus.voltage; power.loss = P_dc - P",
    source: "IMPACT summary section 3 (the dynamic bus current for a commanded torque at a bus voltage); mechanical power \
             T w (definition); loads::electrical::converter::dc_power_w, the Controlled Converter's balance \
             (conservation of energy across a lossy two-port, IMPACT summary section 7)",
};
const EQ_DEAD_BUS: Equation = Equation {
    text: "bus.voltage <= 0 at a communication step: an error naming bus.voltage and its value",
    source: "definition: the drive switches its machine voltages from the DC bus, and bus.current = P_dc / \
             bus.voltage has no finite value at 0 V",
};

impl DynamicBusController {
    /// The limit and the limited command at the present speed and command.
    #[inline]
    fn hold_reference(&mut self) {
        self.torque_limit_n_m = torque_limit_n_m(self.torque_max_n_m, self.power_max_w, self.shaft_speed_rad_s);
        self.torque_reference_n_m = self.torque_command_n_m.clamp(-self.torque_limit_n_m, self.torque_limit_n_m);
    }
}

impl Block for DynamicBusController {
    const IDENTIFIER: &'static str = "DynamicBusController";
    const DESCRIPTION: &'static str = "Dynamic electrical controller: torque command through a first-order lag, limited in torque and power, and the bus current it draws";
    const DOCUMENTATION: Documentation = Documentation {
        impact_name: "Dynamic Electrical Controller",
        purpose: "The dynamic bus current of a traction drive (a controller, its converter and its machine) for a \
            commanded torque at a given bus voltage. The closed current loop is a first-order lag of timeConstant \
            from the command to the torque on the shaft; the command is first limited to +-torqueMax (the \
            current limit) and to a shaft power of +-powerMax at the measured speed (the constant-power region), \
            and the lagged torque stays within the same limits. The bus current is the shaft power through the \
            converter balance of the Controlled Converter: T w / (efficiency * bus.voltage) while motoring, \
            efficiency * T w / bus.voltage while generating (negative: feeding the bus). Shaft sign rule: \
            shaft.torque is the torque applied to the shaft, positive in the direction of positive speed; bus \
            convention: bus.voltage in, bus.current out, positive drawing. A bus at or below 0 V is an error.",
        equations: &[EQ_LIMIT, EQ_LAG, EQ_BUS, EQ_DEAD_BUS],
        default_data: "The notional ~150 kW traction motor of the machines library (crate::pm) on the 600 V bus: \
            torqueMax 477.5 N.m (150 kW at the 3000 rpm base speed), powerMax 150 kW, so the power limit takes \
            over above 3000 rpm; timeConstant 5 ms (a 32 Hz torque loop); efficiency 0.95 (the motor's 98.1 % at \
            its rated point times the converter's 0.97); integrator.maxStep 0.5 ms (timeConstant / 10). Made up \
            for this project, not measured data.",
        limitations: "A constant efficiency, independent of torque, speed and bus voltage; the loop's dynamics \
            reduced to one time constant (no voltage limit at high speed other than powerMax, no flux dynamics); \
            the speed and the bus voltage are held over each step, so the power limit follows the speed at the \
            communication points. integrator.maxStep must be at most 2 timeConstant (RK4 on the lag).",
    };
    const DEFAULT_EXPERIMENT: DefaultExperiment = crate::DEFAULT_EXPERIMENT;

    fmu_runtime::no_tables!();

    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    fn validate(&self, _: &()) -> Result<(), BlockError> {
        let positive = [
            ("timeConstant", self.time_constant_s, "must be > 0 s (the lag divides by it)"),
            ("torqueMax", self.torque_max_n_m, "must be > 0 N.m (the drive applies no torque otherwise)"),
            ("powerMax", self.power_max_w, "must be > 0 W (the drive applies no torque while turning otherwise)"),
        ];
        for (name, value, reason) in positive {
            if !(value > 0.0) {
                return Err(BlockError::InvalidParameter { name, value, reason });
            }
        }
        converter::check_efficiency("efficiency", self.efficiency)?;
        // RK4's stability function on the lag's eigenvalue -1 / timeConstant
        // (the same margin as the flywheels' speed integration).
        if self.max_step_s > loads::mechanical::RK4_STABILITY_LIMIT * self.time_constant_s {
            return Err(BlockError::InvalidParameter {
                name: "integrator.maxStep",
                value: self.max_step_s,
                reason: "too large for the lag: RK4 needs maxStep <= 2 timeConstant (stable to 2.785 timeConstant, \
                         accurate to 1e-7 at timeConstant / 10); lower it or raise timeConstant",
            });
        }
        Ok(())
    }

    fn initialize(&mut self, _: &()) {
        self.shaft_torque_n_m = 0.0;
        self.hold_reference();
    }

    fn discrete_update(&mut self, _time: f64, _: &(), _log: &mut dyn Log) -> Result<(), BlockError> {
        #[allow(clippy::neg_cmp_op_on_partial_ord)]
        if !(self.bus_voltage_v > 0.0) {
            return Err(BlockError::Physics {
                variable: "bus.voltage",
                value: self.bus_voltage_v,
                reason: "the drive needs a DC bus above 0 V: it draws bus.current = P / bus.voltage from it \
                         (connect bus.voltage to the block that holds the bus)",
            });
        }
        // The command and the speed are held from here to the step's end.
        self.hold_reference();
        // A higher speed lowers the power limit: the torque the drive applies
        // cannot stay above it.
        self.shaft_torque_n_m = self.shaft_torque_n_m.clamp(-self.torque_limit_n_m, self.torque_limit_n_m);
        Ok(())
    }

    fn derivatives(&mut self, _time: f64, _: &()) {
        self.der_shaft_torque_n_m_s = (self.torque_reference_n_m - self.shaft_torque_n_m) / self.time_constant_s;
    }

    fn outputs(&mut self, _time: f64, _: &()) {
        // Within the limit in exact arithmetic already (the lag moves the
        // torque towards a reference inside it); the clamp keeps rounding
        // from passing it by an ulp.
        self.shaft_torque_n_m = self.shaft_torque_n_m.clamp(-self.torque_limit_n_m, self.torque_limit_n_m);
        let limit_now_n_m = torque_limit_n_m(self.torque_max_n_m, self.power_max_w, self.shaft_speed_rad_s);
        self.torque_limited = self.torque_command_n_m.abs() > limit_now_n_m;
        let shaft_power_w = self.shaft_torque_n_m * self.shaft_speed_rad_s;
        let dc_power_w = converter::dc_power_w(shaft_power_w, self.efficiency);
        self.power_loss_w = dc_power_w - shaft_power_w;
        // A bus at or below 0 V is an error at the next step; until then it draws nothing.
        self.bus_current_a = if self.bus_voltage_v > 0.0 { dc_power_w / self.bus_voltage_v } else { 0.0 };
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::Harness;

    type D = Harness<DynamicBusController>;

    fn close(a: f64, b: f64, tol: f64) {
        assert!((a - b).abs() <= tol * b.abs().max(1.0), "{a} vs {b}");
    }

    #[test]
    fn the_declaration_has_one_state_without_feedthrough() {
        assert_eq!(D::state_names(), vec!["shaft.torque"]);
        let info = fmu_runtime::describe::<DynamicBusController>().unwrap();
        let torque = info.variable("shaft.torque").unwrap();
        assert_eq!(torque.depends_on, vec![torque.value_reference]);
    }

    #[test]
    fn a_step_command_follows_the_first_order_closed_form() {
        let (tau, t_cmd, w) = (5.0e-3, 300.0, 100.0);
        let mut d = D::init(&[("torque.command", t_cmd), ("shaft.speed", w), ("integrator.maxStep", tau / 100.0)]);
        assert_eq!(d.get("shaft.torque"), 0.0);
        let h = 1e-3;
        for n in 1..=40 {
            d.step(h);
            let t = n as f64 * h;
            let expected = t_cmd * (1.0 - (-t / tau).exp());
            close(d.get("shaft.torque"), expected, 1e-10);
            let p = d.get("shaft.torque") * w;
            close(d.get("bus.current"), p / 0.95 / 600.0, 1e-14);
            close(d.get("power.loss"), p / 0.95 - p, 1e-9);
        }
        // At the default maxStep (timeConstant / 10): RK4 within 1e-6 of the command.
        let mut d = D::init(&[("torque.command", t_cmd), ("shaft.speed", w)]);
        for n in 1..=40 {
            d.step(h);
            let expected = t_cmd * (1.0 - (-(n as f64) * h / tau).exp());
            assert!((d.get("shaft.torque") - expected).abs() <= 1e-6 * t_cmd, "{n}");
        }
    }

    #[test]
    fn the_torque_and_power_limits_hold_exactly() {
        let mut d = D::init(&[("torque.command", 2000.0), ("shaft.speed", 100.0)]);
        d.run(0.2, 0.01);
        close(d.get("shaft.torque"), TORQUE_MAX_N_M, 1e-15);
        assert!(d.get("shaft.torque") <= TORQUE_MAX_N_M, "the torque limit below base speed");
        assert!(d.get_bool("torque.limited"));
        // Above base speed the power limit: |T w| = powerMax.
        d.set("shaft.speed", 800.0);
        d.step(0.01);
        assert_eq!(d.get("shaft.torque"), POWER_MAX_W / 800.0, "brought down to the limit at once");
        d.run(0.2, 0.01);
        close(d.get("shaft.torque") * 800.0, POWER_MAX_W, 1e-15);
        // Generating backwards: the same limits, negative.
        d.set("torque.command", -2000.0);
        d.set("shaft.speed", -400.0);
        d.run(0.2, 0.01);
        close(d.get("shaft.torque"), -POWER_MAX_W / 400.0, 1e-15);
        assert!(d.get("shaft.torque") * d.get("shaft.speed") <= POWER_MAX_W);
        // Regenerating: T w < 0, the bus is fed eta |P|.
        d.set("shaft.speed", 400.0);
        d.run(0.2, 0.01);
        let p = d.get("shaft.torque") * 400.0;
        close(p, -POWER_MAX_W, 1e-12);
        close(d.get("bus.current"), 0.95 * p / 600.0, 1e-14);
        close(d.get("power.loss"), 0.05 * POWER_MAX_W, 1e-9);
        assert_eq!(torque_limit_n_m(10.0, 100.0, 0.0), 10.0, "at rest the torque limit alone");
    }

    #[test]
    fn bad_input_and_parameters_are_refused_with_their_names() {
        let mut d = D::init(&[("torque.command", 100.0)]);
        d.set("bus.voltage", 0.0);
        assert_eq!(d.get("bus.current"), 0.0);
        let e = d.step_err(0.01);
        assert!(e.contains("\"bus.voltage\" = 0: the drive needs a DC bus above 0 V"), "{e}");
        for (name, value, text) in [
            ("timeConstant", 0.0, "\"timeConstant\" = 0 is invalid"),
            ("torqueMax", 0.0, "\"torqueMax\" = 0 is invalid"),
            ("powerMax", 0.0, "\"powerMax\" = 0 is invalid"),
            ("efficiency", 0.0, "\"efficiency\" = 0 is invalid"),
            ("integrator.maxStep", 0.011, "\"integrator.maxStep\" = 0.011 is invalid: too large for the lag"),
        ] {
            let e = D::init_err(&[(name, value)]);
            assert!(e.contains(text), "{name}: {e}");
        }
        D::init(&[("integrator.maxStep", 0.01)]);
    }
}
