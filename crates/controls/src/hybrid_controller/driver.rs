//! The speed-following driver of the HybridController: a PI controller
//! with conditional-integration anti-windup ([`crate::pi`]) on the error
//! between MissionMobility's `speed.reference` and the vehicle's `speed`
//! gives the total sprocket force; it is split into the two traction
//! motors' torque commands (through the reducer ratio and the sprocket
//! radius) within the motors' torque-speed envelope, regenerative braking
//! first and the friction brake (`brake.command`, 0..1 of brakeForceMax)
//! for the rest, the regeneration cut back when the sampled bus voltage
//! passes bus.voltageMax. At a halt the brake holds the vehicle and the
//! integral is reset.
//!
//! Its parameters are the variable group `driver_parameters`, its state at
//! the last communication point the struct [`Driver`] (the locals of
//! `driver_state`); `driver_parameters`' `drive` advances that state
//! over the step and gives the commands at the inputs now.

use fmu_runtime::Equation;

use crate::hybrid_controller::held_state::held_state;

/// Default vehicle mass the driver's gains are tuned for: the vehicles
/// library's massEmpty (19.4 t) with its 600 kg of fuel.
pub const VEHICLE_MASS_KG: f64 = 20.0e3;
/// Closed-loop natural frequency of the speed loop with the mass alone, rad/s.
pub const DRIVER_NATURAL_FREQUENCY_RAD_S: f64 = 1.0;
/// Default driver gain K = 2 zeta wn m with zeta = 1: 40 kN per m/s.
pub const DRIVER_GAIN_N_S_M: f64 = 2.0 * DRIVER_NATURAL_FREQUENCY_RAD_S * VEHICLE_MASS_KG;
/// Default driver integral time Ti = 2 zeta / wn: 2 s.
pub const DRIVER_INTEGRAL_TIME_S: f64 = 2.0 / DRIVER_NATURAL_FREQUENCY_RAD_S;
/// Reducer ratio motor to sprocket (SpeedReducer's default).
pub const REDUCER_RATIO: f64 = 10.0;
/// Sprocket radius (the vehicles library's default), m.
pub const SPROCKET_RADIUS_M: f64 = 0.3;
/// Largest brake force (the vehicles library's default), N.
pub const BRAKE_FORCE_MAX_N: f64 = 120.0e3;
/// Traction motor rated speed: PmsmScalable's default, 3000 rpm.
pub const MOTOR_RATED_SPEED_RAD_S: f64 = 100.0 * std::f64::consts::PI;
/// Traction motor rated torque: PmsmScalable's default, 150 kW at 3000 rpm.
pub const MOTOR_RATED_TORQUE_N_M: f64 = 150.0e3 / MOTOR_RATED_SPEED_RAD_S;

/// What the driver reads of the block's inputs at an instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DriverInputs {
    /// speed.reference, m/s
    pub speed_reference_m_s: f64,
    /// vehicle.speed, m/s
    pub vehicle_speed_m_s: f64,
    /// battery.soc
    pub battery_soc: f64,
    /// bus.voltage, V: sampled for the next step, no direct feedthrough
    pub bus_voltage_v: f64,
}

/// What the driver commands at an instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DriverCommands {
    /// speed.reference - vehicle.speed, m/s
    pub speed_error_m_s: f64,
    /// The PI's output, the total sprocket force (motors and brake together), N
    pub force_n: f64,
    /// Each traction motor's torque command, N m
    pub motor_torque_n_m: f64,
    /// brake.command, 0..1
    pub brake: f64,
    /// True while the brake holds the vehicle at a halt
    pub halted: bool,
    /// The traction's electrical power on the bus (through drive.efficiency), W
    pub bus_power_w: f64,
}

// The driver's equations, for the block's documentation.
pub(crate) const EQ_DRIVER: Equation = Equation {
    text: "e = speed.reference - vehicle.speed; F = clamp(K e + I, F_min, F_max), dI/dt = (K / Ti) e, held (dI/dt = 0) \
           while F is at the limit e drives it towards (conditional integration); over a step with e held: \
           I(t0 + s) = I0 + (K/Ti) e s cut off where K e + I meets that limit; F_max = 2 G T_env(w_m) / r, \
           w_m = G |vehicle.speed| / r, T_env(w) = motor.ratedTorque min(1, motor.ratedSpeed / w); \
           F_min = -min(F_regen + brakeForceMax, vehicle.mass driver.decelerationMax); K = 2 driver.damping \
           driver.naturalFrequency vehicle.mass, Ti = 2 driver.damping / \
           driver.naturalFrequency (pole placement on the mass alone)",
    source: "K. J. Astrom, T. Hagglund, Advanced PID Control (ISA 2006), sections 3.2 (the standard form), 3.5 \
             (integrator windup, conditional integration) and 6.4 (pole placement); the exact solution for a held \
             error is the linear ramp cut at the limit",
};
pub(crate) const EQ_SPLIT: Equation = Equation {
    text: "F >= 0: F_motors = F, brake.command = 0; F < 0: F_motors = max(F, -F_regen), brake.command = \
           clamp((F_motors - F) / brakeForceMax, 0, 1); F_regen = F_max min(1, |vehicle.speed| / regen.speedMin) \
           (0 when battery.soc > battery.socMax), times the acceptance a, d(a)/dt = (bus.voltageMax - V) / \
           (bus.voltageBand regen.cutbackTime) within 0..1 (conditional integration), V the bus.voltage sampled at the \
           last communication point; motorLeft.torque.command = motorRight.torque.command = F_motors r \
           / (2 G); halted (speed.reference <= halt.speed and |vehicle.speed| <= halt.speed): torques 0, \
           brake.command = 1, I = 0",
    source: "statics of the drive line: sprocket torque = reducer ratio G times motor torque, force = torque / \
             sprocket radius r, shared equally by the two tracks (straight running); regenerative braking first \
             (Ehsani, Gao, Emadi, Modern Electric, Hybrid Electric, and Fuel Cell Vehicles, 2nd ed. (2010), \
             chapter 14)",
};

fmu_runtime::variable_group! {
    /// The driver's tuning, the drive line it commands and the limits of its braking.
    pub(crate) group driver_parameters {
        /// Vehicle mass the speed loop is tuned for: K = 2 damping naturalFrequency mass, Ti = 2 damping / naturalFrequency
        #[parameter(name = "vehicle.mass", unit = "kg", min = 0.0)]
        vehicle_mass_kg: f64 = crate::hybrid_controller::driver::VEHICLE_MASS_KG,
        /// Natural frequency of the speed loop closed around the mass (pole placement)
        #[parameter(name = "driver.naturalFrequency", unit = "rad/s", min = 0.0)]
        driver_natural_frequency_rad_s: f64 = crate::hybrid_controller::driver::DRIVER_NATURAL_FREQUENCY_RAD_S,
        /// Damping ratio of the speed loop closed around the mass (1: a double pole)
        #[parameter(name = "driver.damping", unit = "1", min = 0.0)]
        driver_damping: f64 = 1.0,
        /// Largest deceleration the driver asks for (a service brake of about 0.25 g): the force limit mass * decelerationMax
        #[parameter(name = "driver.decelerationMax", unit = "m/s2", min = 0.0)]
        driver_deceleration_max_m_s2: f64 = 2.5,
        /// Speed ratio motor to sprocket of each side's SpeedReducer
        #[parameter(name = "reducer.ratio", unit = "1", min = 0.0)]
        reducer_ratio: f64 = crate::hybrid_controller::driver::REDUCER_RATIO,
        /// Sprocket radius of the vehicle
        #[parameter(name = "sprocketRadius", unit = "m", min = 0.0)]
        sprocket_radius_m: f64 = crate::hybrid_controller::driver::SPROCKET_RADIUS_M,
        /// The vehicle's brake force at brake.command = 1
        #[parameter(name = "brakeForceMax", unit = "N", display_unit = "kN", min = 0.0)]
        brake_force_max_n: f64 = crate::hybrid_controller::driver::BRAKE_FORCE_MAX_N,
        /// Traction motor rated torque: the envelope up to motor.ratedSpeed (PmsmScalable's ratedTorque)
        #[parameter(name = "motor.ratedTorque", unit = "N.m", min = 0.0)]
        motor_rated_torque_n_m: f64 = crate::hybrid_controller::driver::MOTOR_RATED_TORQUE_N_M,
        /// Traction motor rated speed: above it the envelope is ratedTorque * ratedSpeed / speed (PmsmScalable's ratedSpeed)
        #[parameter(name = "motor.ratedSpeed", unit = "rad/s", display_unit = "rpm", min = 0.0)]
        motor_rated_speed_rad_s: f64 = crate::hybrid_controller::driver::MOTOR_RATED_SPEED_RAD_S,
        /// Efficiency bus to sprocket assumed for the power demand (motor, inverter, reducer)
        #[parameter(name = "drive.efficiency", unit = "1", min = 0.0, max = 1.0)]
        drive_efficiency: f64 = 0.9,
        /// Below this speed regenerative braking fades linearly to 0 and the brake takes over
        #[parameter(name = "regen.speedMin", unit = "m/s", min = 0.0)]
        regen_speed_min_m_s: f64 = 1.0,
        /// Above this battery soc there is no regenerative braking
        #[parameter(name = "battery.socMax", unit = "1", min = 0.0, max = 1.0)]
        battery_soc_max: f64 = 0.9,
        /// Bus voltage at which regenerative braking is cut to 0 (the brake takes over): 600 V + 15 %
        #[parameter(name = "bus.voltageMax", unit = "V", min = 0.0)]
        bus_voltage_max_v: f64 = 690.0,
        /// With regen.cutbackTime: the regeneration's acceptance falls at (V - bus.voltageMax) / (bus.voltageBand * regen.cutbackTime) above the ceiling (and recovers below it)
        #[parameter(name = "bus.voltageBand", unit = "V", min = 0.0)]
        bus_voltage_band_v: f64 = 20.0,
        /// Time scale of the regeneration's cutback (an integral law on the sampled bus voltage, slow enough for a stiff battery)
        #[parameter(name = "regen.cutbackTime", unit = "s", min = 0.0)]
        regen_cutback_time_s: f64 = 0.1,
        /// With speed.reference and the speed both at or below this, the brake holds the vehicle and the integral is reset
        #[parameter(name = "halt.speed", unit = "m/s", min = 0.0)]
        halt_speed_m_s: f64 = 0.1,
    }
    impl {
        /// The driver at an instant: its state `held` at the last
        /// communication point advanced over `elapsed_s` with what was held
        /// there ([`crate::pi`], exact), then the control law at the inputs
        /// `now`. Gives the state to commit at this instant and the commands.
        #[inline]
        fn drive(
            &self,
            held: &crate::hybrid_controller::driver::Driver,
            now: crate::hybrid_controller::driver::DriverInputs,
            elapsed_s: f64,
        ) -> (crate::hybrid_controller::driver::Driver, crate::hybrid_controller::driver::DriverCommands) {
            let held_law = self.driver_law(held.driver_force_max_held_n, held.driver_force_min_held_n);
            let mut integral_n = if held.halted_held {
                0.0
            } else {
                held_law.advance(held.driver_integral_n, held.driver_error_held_m_s, elapsed_s)
            };
            let v = now.vehicle_speed_m_s;
            let error_m_s = now.speed_reference_m_s - v;
            let force_max_n = self.force_of_motor_torque_n(self.motor_torque_max_n_m(v));
            // The battery's charge acceptance: an integral law on the bus
            // voltage sampled at the last communication point (so that no
            // output feeds through from the battery's voltage and no algebraic
            // loop closes through it), within 0..1; a proportional cut on a
            // sampled voltage would oscillate against a stiff battery.
            let cutback_rate_per_s =
                (self.bus_voltage_max_v - held.bus_voltage_held_v) / (self.bus_voltage_band_v * self.regen_cutback_time_s);
            let regen_acceptance = crate::pi::integrate_within(
                held.regen_acceptance,
                cutback_rate_per_s,
                elapsed_s,
                0.0,
                1.0,
            );
            let regen_n = self.regen_force_max_n(v, now.battery_soc, force_max_n, regen_acceptance);
            let force_min_n =
                -(regen_n + self.brake_force_max_n).min(self.vehicle_mass_kg * self.driver_deceleration_max_m_s2);
            let halted = now.speed_reference_m_s <= self.halt_speed_m_s && v.abs() <= self.halt_speed_m_s;
            let (force_n, motor_force_n, brake) = if halted {
                integral_n = 0.0;
                (0.0, 0.0, 1.0)
            } else {
                let force_n = self.driver_law(force_max_n, force_min_n).output(integral_n, error_m_s);
                if force_n >= 0.0 {
                    (force_n, force_n, 0.0)
                } else {
                    let motor_force_n = force_n.max(-regen_n);
                    let brake = if self.brake_force_max_n > 0.0 {
                        ((motor_force_n - force_n) / self.brake_force_max_n).clamp(0.0, 1.0)
                    } else {
                        0.0
                    };
                    (force_n, motor_force_n, brake)
                }
            };
            let traction_w = motor_force_n * v;
            let bus_power_w =
                if traction_w >= 0.0 { traction_w / self.drive_efficiency } else { traction_w * self.drive_efficiency };
            let state = crate::hybrid_controller::driver::Driver {
                driver_integral_n: integral_n,
                driver_error_held_m_s: error_m_s,
                driver_force_max_held_n: force_max_n,
                driver_force_min_held_n: force_min_n,
                bus_voltage_held_v: now.bus_voltage_v,
                regen_acceptance,
                halted_held: halted,
            };
            let commands = crate::hybrid_controller::driver::DriverCommands {
                speed_error_m_s: error_m_s,
                force_n,
                motor_torque_n_m: motor_force_n * self.sprocket_radius_m / (2.0 * self.reducer_ratio),
                brake,
                halted,
                bus_power_w,
            };
            (state, commands)
        }

        /// The driver before the first step, where nothing is advanced: the
        /// start values but for the bus voltage it samples now and the force
        /// limits it would hold at these inputs.
        #[inline]
        fn driver_at_start(
            &self,
            start: &crate::hybrid_controller::driver::Driver,
            now: crate::hybrid_controller::driver::DriverInputs,
        ) -> crate::hybrid_controller::driver::Driver {
            let sampled = crate::hybrid_controller::driver::Driver { bus_voltage_held_v: now.bus_voltage_v, ..*start };
            let (at_inputs, _) = self.drive(&sampled, now, 0.0);
            crate::hybrid_controller::driver::Driver {
                driver_force_max_held_n: at_inputs.driver_force_max_held_n,
                driver_force_min_held_n: at_inputs.driver_force_min_held_n,
                ..sampled
            }
        }

        /// The motor envelope at the motor speed of this vehicle speed (PmsmScalable's
        /// torque-speed envelope: constant torque, then constant power).
        #[inline]
        fn motor_torque_max_n_m(&self, vehicle_speed_m_s: f64) -> f64 {
            let w = self.reducer_ratio * vehicle_speed_m_s.abs() / self.sprocket_radius_m;
            if w <= self.motor_rated_speed_rad_s {
                self.motor_rated_torque_n_m
            } else {
                self.motor_rated_torque_n_m * self.motor_rated_speed_rad_s / w
            }
        }

        /// The sprocket force of both motors together at a motor torque.
        #[inline]
        fn force_of_motor_torque_n(&self, torque_n_m: f64) -> f64 {
            2.0 * self.reducer_ratio * torque_n_m / self.sprocket_radius_m
        }

        /// The driver's PI law within these force limits.
        #[inline]
        fn driver_law(&self, force_max_n: f64, force_min_n: f64) -> crate::pi::PiLaw {
            crate::pi::PiLaw {
                gain: self.driver_gain_n_s_m(),
                integral_time_s: self.driver_integral_time_s(),
                output_min: force_min_n,
                output_max: force_max_n,
            }
        }

        /// The speed loop's gain by pole placement on the mass alone: m s^2 +
        /// K s + K / Ti = m (s^2 + 2 zeta wn s + wn^2) gives K = 2 zeta wn m
        /// (Astrom and Hagglund (2006), section 6.4).
        #[inline]
        fn driver_gain_n_s_m(&self) -> f64 {
            2.0 * self.driver_damping * self.driver_natural_frequency_rad_s * self.vehicle_mass_kg
        }

        /// ... and Ti = K / (m wn^2) = 2 zeta / wn.
        #[inline]
        fn driver_integral_time_s(&self) -> f64 {
            2.0 * self.driver_damping / self.driver_natural_frequency_rad_s
        }

        /// The regenerative braking force available at this speed, soc and
        /// acceptance (of the sampled bus voltage).
        #[inline]
        fn regen_force_max_n(
            &self,
            vehicle_speed_m_s: f64,
            battery_soc: f64,
            force_max_n: f64,
            acceptance: f64,
        ) -> f64 {
            if battery_soc > self.battery_soc_max {
                return 0.0;
            }
            let force_max_n = force_max_n * acceptance;
            let fade = if self.regen_speed_min_m_s > 0.0 {
                (vehicle_speed_m_s.abs() / self.regen_speed_min_m_s).min(1.0)
            } else {
                1.0
            };
            force_max_n * fade
        }
    }
}

held_state! {
    /// The driver's state at the last communication point and what it holds over the present step.
    pub struct Driver in crate::hybrid_controller::driver;
    pub(crate) group driver_state(driver, commit_driver) {
        /// Integral term of the speed loop at the last communication point
        #[local(name = "driver.integral", unit = "N", display_unit = "kN")]
        driver_integral_n: f64 = 0.0,
        /// Speed error held over the present step
        #[local(name = "driver.error.held", unit = "m/s")]
        driver_error_held_m_s: f64 = 0.0,
        /// Upper force limit held over the present step (the motors' envelope at the speed there)
        #[local(name = "driver.forceMax.held", unit = "N")]
        driver_force_max_held_n: f64 = 0.0,
        /// Lower force limit held over the present step (regeneration and brake)
        #[local(name = "driver.forceMin.held", unit = "N")]
        driver_force_min_held_n: f64 = 0.0,
        /// bus.voltage sampled at the last communication point (what the regeneration limit uses over the step)
        #[local(name = "bus.voltage.held", unit = "V")]
        bus_voltage_held_v: f64 = 600.0,
        /// Fraction of the regeneration allowed, at the last communication point (1 below bus.voltageMax)
        #[local(name = "regen.acceptance", unit = "1")]
        regen_acceptance: f64 = 1.0,
        /// Halted over the present step (the integral held at 0)
        #[local(name = "halted.held")]
        halted_held: bool = false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hybrid_controller::HybridController;
    use crate::hybrid_controller::tests::{C, G, H, R, motor_force_max_n, quiet};
    use crate::testing::assert_close;
    use fmu_runtime::variables::Variables;

    const K: f64 = DRIVER_GAIN_N_S_M;
    const TI: f64 = DRIVER_INTEGRAL_TIME_S;
    const M: f64 = VEHICLE_MASS_KG;

    /// The sprocket force the commands apply: both motors through the
    /// reducers, and the brake against the motion.
    fn applied_force_n(c: &mut C, v: f64) -> f64 {
        let motors = (c.get("motorLeft.torque.command") + c.get("motorRight.torque.command")) * G / R;
        motors - c.get("brake.command") * BRAKE_FORCE_MAX_N * v.signum()
    }

    /// The controller closed around a mass m dv/dt = F - resistance, the
    /// force held over each step (the master's zero-order hold), v exact
    /// for it. Returns the speed after each step.
    fn closed_loop(c: &mut C, v0: f64, reference: f64, resistance_n: f64, steps: usize) -> Vec<f64> {
        let mut v = v0;
        let mut speeds = Vec::with_capacity(steps);
        c.set("speed.reference", reference);
        for _ in 0..steps {
            c.set("vehicle.speed", v);
            let f = applied_force_n(c, v);
            c.step(H);
            v += (f - resistance_n) * H / M;
            speeds.push(v);
        }
        speeds
    }

    #[test]
    fn drive_commits_the_integral_advanced_and_holds_the_inputs_now() {
        let block = HybridController::from_start_values();
        let held = Driver {
            driver_integral_n: 1.0e3,
            driver_error_held_m_s: 0.1,
            driver_force_max_held_n: 1.0e6,
            driver_force_min_held_n: -1.0e6,
            ..Driver::default()
        };
        let now =
            DriverInputs { speed_reference_m_s: 5.5, vehicle_speed_m_s: 5.0, battery_soc: 0.7, bus_voltage_v: 610.0 };
        let (state, commands) = block.drive(&held, now, 2.0);
        // Unsaturated: I = I0 + (K / Ti) e0 s, then F = K e + I at the error now.
        assert_close(state.driver_integral_n, 1.0e3 + K / TI * 0.1 * 2.0, 1e-12);
        assert_eq!(state.driver_error_held_m_s, 0.5);
        assert_eq!(state.bus_voltage_held_v, 610.0);
        assert_eq!(state.driver_force_max_held_n, motor_force_max_n(5.0));
        assert!(!state.halted_held);
        assert_eq!(state.regen_acceptance, 1.0);
        assert_close(commands.force_n, K * 0.5 + state.driver_integral_n, 1e-12);
        assert_close(commands.bus_power_w, commands.force_n * 5.0 / 0.9, 1e-12);
        // At a halt the integral is dropped and the brake holds.
        let stopped = DriverInputs { speed_reference_m_s: 0.0, vehicle_speed_m_s: 0.0, ..now };
        let (state, commands) = block.drive(&held, stopped, 2.0);
        assert_eq!((state.driver_integral_n, state.halted_held), (0.0, true));
        assert_eq!((commands.force_n, commands.brake), (0.0, 1.0));
    }

    #[test]
    fn pi_step_response_is_k_e_times_one_plus_t_over_ti_for_any_step_size() {
        // Open loop, unsaturated: the speed held at 5 m/s, the reference 0.1 m/s above.
        let e = 0.1;
        for h in [0.01, 0.05, 0.25] {
            let mut c = quiet(&[("vehicle.speed", 5.0), ("speed.reference", 5.0 + e)]);
            assert_close(c.get("force.command"), K * e, 1e-12);
            let steps = (5.0 / h) as usize;
            for n in 1..=steps {
                c.step(h);
                let t = n as f64 * h;
                // The closed form of the PI's step response (Astrom and Hagglund, section 3.2).
                assert_close(c.get("force.command"), K * e * (1.0 + t / TI), 1e-12);
            }
            // Motor torques: the force through the reducers, shared by the two sides.
            let f = K * e * (1.0 + 5.0 / TI);
            assert_close(c.get("motorLeft.torque.command"), f * R / (2.0 * G), 1e-12);
            assert_eq!(c.get("motorLeft.torque.command"), c.get("motorRight.torque.command"));
            assert_eq!(c.get("brake.command"), 0.0);
        }
    }

    #[test]
    fn pi_closed_around_the_mass_follows_its_closed_form_to_order_h() {
        // Unsaturated (K r = 20 kN < 31.8 kN): m s^2 + K s + K/Ti with the
        // defaults has a double pole at -wn, and the step response is
        // v(t) = r (1 - (1 - wn t) e^(-wn t)) (overshoot e^-2 = 13.5 % at t = 2 / wn).
        let r = 0.5;
        let mut c = quiet(&[("speed.reference", 0.0), ("vehicle.speed", 0.0)]);
        let speeds = closed_loop(&mut c, 0.0, r, 0.0, 1000);
        let wn = DRIVER_NATURAL_FREQUENCY_RAD_S;
        let mut worst: f64 = 0.0;
        for (n, &v) in speeds.iter().enumerate() {
            let t = (n + 1) as f64 * H;
            let exact = r * (1.0 - (1.0 - wn * t) * (-wn * t).exp());
            worst = worst.max((v - exact).abs());
        }
        // The sampled loop (force held, speed seen at each point) departs
        // from the continuous one by O(h): here below 1 % of r at h = 10 ms.
        assert!(worst < 0.01 * r, "worst deviation {worst} m/s");
        let peak = speeds.iter().cloned().fold(0.0, f64::max);
        assert!((peak / r - (1.0 + (-2.0f64).exp())).abs() < 0.01, "peak {peak}");
    }

    #[test]
    fn anti_windup_holds_the_integral_while_saturated_and_recovers_without_overshoot() {
        // A 10 m/s step from rest against 8 kN of resistance: K e = 400 kN,
        // far beyond the motors' 31.8 kN, so the output saturates for
        // seconds. A naive integral would reach K/Ti int e dt of some
        // hundreds of kN and overshoot by metres per second.
        let r = 10.0;
        let resistance = 8.0e3;
        let mut c = quiet(&[("speed.reference", 0.0), ("vehicle.speed", 0.0)]);
        let mut v: f64 = 0.0;
        c.set("speed.reference", r);
        let mut saturated_steps = 0;
        let mut peak: f64 = 0.0;
        for _ in 0..6000 {
            c.set("vehicle.speed", v);
            let f = applied_force_n(&mut c, v);
            let limit = motor_force_max_n(v);
            if c.get("force.command") >= limit {
                saturated_steps += 1;
                // Conditional integration: the integral never grows past u_max - K e.
                assert!(c.get("driver.integral") <= limit - K * (r - v) + 1e-9 || c.get("driver.integral") <= 0.0);
            }
            c.step(H);
            v += (f - resistance) * H / M;
            peak = peak.max(v);
        }
        assert!(saturated_steps > 300, "saturated for {saturated_steps} steps only");
        // Stated bound: the overshoot stays below 2 % of the step.
        assert!(peak < r * 1.02, "peak {peak} m/s for a {r} m/s step");
        assert!((v - r).abs() < 1e-3, "settled at {v}");
        // The integral holds the resistance at the end.
        assert_close(c.get("driver.integral"), resistance, 1e-3);

        // The same loop with the integral left to wind up (no anti-windup), for contrast.
        let (mut v2, mut integral, mut peak2) = (0.0f64, 0.0f64, 0.0f64);
        for _ in 0..6000 {
            let limit = motor_force_max_n(v2);
            let f = (K * (r - v2) + integral).clamp(-limit - BRAKE_FORCE_MAX_N, limit);
            integral += K / TI * (r - v2) * H;
            v2 += (f - resistance) * H / M;
            peak2 = peak2.max(v2);
        }
        assert!(peak2 > r * 1.1, "the windup run peaks at {peak2}: the contrast is real");
    }

    #[test]
    fn at_a_halt_the_brake_holds_and_the_integral_is_reset() {
        // 0.5 m/s of error: 20 kN, inside the motors' 31.8 kN, so the integral grows.
        let mut c = quiet(&[("speed.reference", 2.5), ("vehicle.speed", 2.0)]);
        c.run(1.0, H);
        assert!(c.get("driver.integral") > 0.0);
        c.set("speed.reference", 0.0);
        c.set("vehicle.speed", 0.05);
        assert!(c.get_bool("halted"));
        assert_eq!(c.get("brake.command"), 1.0);
        assert_eq!(c.get("motorLeft.torque.command"), 0.0);
        c.step(H);
        assert_eq!(c.get("driver.integral"), 0.0);
        // Braking from speed (1 m/s, reference 0: 40 kN asked, inside the
        // 50 kN of driver.decelerationMax): regeneration first, the brake for the rest.
        c.set("vehicle.speed", 1.0);
        let f = c.get("force.command");
        assert_close(f, -K * 1.0, 1e-12);
        let regen = 2.0 * G * MOTOR_RATED_TORQUE_N_M / R;
        assert_close(c.get("motorLeft.torque.command"), -regen * R / (2.0 * G), 1e-12);
        assert_close(c.get("brake.command"), (K * 1.0 - regen) / BRAKE_FORCE_MAX_N, 1e-12);
        // Below regen.speedMin regeneration fades linearly.
        c.set("vehicle.speed", 0.5);
        assert_close(c.get("motorLeft.torque.command"), -0.5 * regen * R / (2.0 * G), 1e-12);
        // Battery above socMax: no regeneration, all on the brake.
        c.set("vehicle.speed", 1.0);
        c.set("battery.soc", 0.95);
        assert_eq!(c.get("motorLeft.torque.command"), 0.0);
        assert_close(c.get("brake.command"), K * 1.0 / BRAKE_FORCE_MAX_N, 1e-12);
        // The bus above its ceiling: regeneration cut back from the next step
        // on, at (V - 690 V) / (20 V * 0.1 s) per second, and restored below it.
        c.set("battery.soc", 0.7);
        c.set("bus.voltage", 700.0);
        assert_close(c.get("motorLeft.torque.command"), -regen * R / (2.0 * G), 1e-12);
        c.step(H);
        assert_close(c.get("regen.acceptance"), 1.0, 1e-15);
        assert_close(c.get("motorLeft.torque.command"), -(1.0 - 5.0 * H) * regen * R / (2.0 * G), 1e-12);
        c.run(0.5, H);
        assert_eq!(c.get("motorLeft.torque.command"), 0.0);
        assert_close(c.get("brake.command"), -c.get("force.command") / BRAKE_FORCE_MAX_N, 1e-12);
        c.set("bus.voltage", 600.0);
        c.run(0.5, H);
        assert_close(c.get("motorLeft.torque.command"), -regen * R / (2.0 * G), 1e-12);
        // Asked for more than the deceleration limit: saturated at mass * decelerationMax.
        c.set("battery.soc", 0.7);
        c.set("vehicle.speed", 5.0);
        assert_close(c.get("force.command"), -M * 2.5, 1e-12);
        assert_close(c.get("brake.command"), (M * 2.5 - regen) / BRAKE_FORCE_MAX_N, 1e-12);
        // And with the limit raised, at regeneration and brake together.
        let mut c = quiet(&[("speed.reference", 0.0), ("vehicle.speed", 5.0), ("driver.decelerationMax", 100.0)]);
        assert_close(c.get("force.command"), -(regen + BRAKE_FORCE_MAX_N), 1e-12);
        assert_close(c.get("brake.command"), 1.0, 1e-15);
    }
}
