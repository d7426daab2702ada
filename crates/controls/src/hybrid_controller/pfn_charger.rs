//! PFN charging ahead of the weapon events, in the HybridController: the
//! pulse forming network is kept charged (pfn.holdCharged, the default: the
//! capacitor does not leak, so a charge made early costs nothing and the
//! first shot of a weapon event finds it full), or charged only for
//! pfn.engagementTime after each weapon trigger; charging starts below
//! pfn.socStart and stops at pfn.socStop (hysteresis), at currentMax within
//! the charger's power pfn.powerMax, tapering to full over pfn.taperTime.
//!
//! Its parameters are the variable group `pfn_charger_parameters`, its
//! state at the last communication point the struct [`PfnCharger`] (the
//! locals of `pfn_charger_state`).

use fmu_runtime::Equation;

use crate::hybrid_controller::held_state::held_state;

/// PFN capacitance (PulseFormingNetwork's default), F.
pub const PFN_CAPACITANCE_F: f64 = 0.04;
/// PFN rated voltage (PulseFormingNetwork's default), V.
pub const PFN_VOLTAGE_RATED_V: f64 = 10.0e3;
/// Largest charging current (PulseFormingNetwork's default), A.
pub const PFN_CURRENT_MAX_A: f64 = 100.0;
/// Charger efficiency (PulseFormingNetwork's default).
pub const PFN_CHARGE_EFFICIENCY: f64 = 0.95;

/// What the charger reads of the block's inputs at an instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PfnChargerInputs {
    /// pfn.soc
    pub pfn_soc: f64,
    /// weapon.trigger
    pub weapon_trigger: bool,
}

/// What the charger commands at an instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PfnChargerCommands {
    /// pfn.charging
    pub charging: bool,
    /// pfn.charge.current, A
    pub current_a: f64,
    /// The charger's power on the bus, W
    pub bus_power_w: f64,
}

// The charger's equation, for the block's documentation.
pub(crate) const EQ_PFN: Equation = Equation {
    text: "enabled = pfn.holdCharged or t < t_trigger + pfn.engagementTime; pfn.charging: off -> on when enabled and \
           pfn.soc < pfn.socStart, on -> off when pfn.soc >= pfn.socStop or not enabled; pfn.charge.current = \
           min(pfn.currentMax, pfn.powerMax pfn.chargeEfficiency / V_pfn, C V_rated (1 - sqrt(pfn.soc)) / \
           pfn.taperTime) while charging, else 0",
    source: "a linear capacitor q = C v, soc = (v / V_rated)^2 (PulseFormingNetwork); the taper is a proportional \
             law on the missing charge, q(n+1) - q_full = (1 - h / taperTime)(q(n) - q_full) with the current held: \
             no overshoot for steps h <= taperTime",
};

fmu_runtime::variable_group! {
    /// When the PFN is charged, and the charger's limits.
    pub(crate) group pfn_charger_parameters {
        /// True: the PFN is kept charged all the time; false: charged only for pfn.engagementTime after each weapon.trigger
        #[parameter(name = "pfn.holdCharged")]
        pfn_hold_charged: bool = true,
        /// With pfn.holdCharged false: how long after a weapon.trigger the PFN is charged
        #[parameter(name = "pfn.engagementTime", unit = "s", min = 0.0)]
        pfn_engagement_time_s: f64 = 60.0,
        /// PFN capacitance (PulseFormingNetwork's capacitance)
        #[parameter(name = "pfn.capacitance", unit = "F", min = 0.0)]
        pfn_capacitance_f: f64 = crate::hybrid_controller::pfn_charger::PFN_CAPACITANCE_F,
        /// PFN rated voltage, pfn.soc = 1 (PulseFormingNetwork's voltageRated)
        #[parameter(name = "pfn.voltageRated", unit = "V", display_unit = "kV", min = 0.0)]
        pfn_voltage_rated_v: f64 = crate::hybrid_controller::pfn_charger::PFN_VOLTAGE_RATED_V,
        /// Largest charging current commanded (PulseFormingNetwork's currentMax)
        #[parameter(name = "pfn.currentMax", unit = "A", min = 0.0)]
        pfn_current_max_a: f64 = crate::hybrid_controller::pfn_charger::PFN_CURRENT_MAX_A,
        /// PFN charger efficiency (PulseFormingNetwork's chargeEfficiency), for the charger's bus power
        #[parameter(name = "pfn.chargeEfficiency", unit = "1", min = 0.0, max = 1.0)]
        pfn_charge_efficiency: f64 = crate::hybrid_controller::pfn_charger::PFN_CHARGE_EFFICIENCY,
        /// Largest power the PFN charger may draw from the bus
        #[parameter(name = "pfn.powerMax", unit = "W", display_unit = "kW", min = 0.0)]
        pfn_power_max_w: f64 = 400.0e3,
        /// Charging starts when pfn.soc falls below this
        #[parameter(name = "pfn.socStart", unit = "1", min = 0.0, max = 1.0)]
        pfn_soc_start: f64 = 0.95,
        /// Charging stops when pfn.soc reaches this
        #[parameter(name = "pfn.socStop", unit = "1", min = 0.0, max = 1.0)]
        pfn_soc_stop: f64 = 0.995,
        /// Near full, the current is the missing charge over this time (no overshoot for steps up to it)
        #[parameter(name = "pfn.taperTime", unit = "s", min = 0.0)]
        pfn_taper_time_s: f64 = 0.2,
    }
    impl {
        /// The charger at `time`: the hysteresis on the state `held` at the
        /// last communication point, the current at the inputs `now`. Gives
        /// the state to commit at this instant (a weapon trigger opens the
        /// engagement window) and the commands.
        #[inline]
        fn charge_pfn(
            &self,
            held: &crate::hybrid_controller::pfn_charger::PfnCharger,
            now: crate::hybrid_controller::pfn_charger::PfnChargerInputs,
            time: f64,
        ) -> (
            crate::hybrid_controller::pfn_charger::PfnCharger,
            crate::hybrid_controller::pfn_charger::PfnChargerCommands,
        ) {
            let enabled = self.pfn_hold_charged || now.weapon_trigger || time < held.pfn_engagement_end_s;
            let charging = enabled
                && if held.pfn_charging_held {
                    now.pfn_soc < self.pfn_soc_stop
                } else {
                    now.pfn_soc < self.pfn_soc_start
                };
            let current_a = if charging { self.pfn_current_a(now.pfn_soc) } else { 0.0 };
            let state = crate::hybrid_controller::pfn_charger::PfnCharger {
                pfn_charging_held: charging,
                pfn_engagement_end_s: if now.weapon_trigger {
                    time + self.pfn_engagement_time_s
                } else {
                    held.pfn_engagement_end_s
                },
            };
            let commands = crate::hybrid_controller::pfn_charger::PfnChargerCommands {
                charging,
                current_a,
                bus_power_w: self.pfn_voltage_v(now.pfn_soc) * current_a / self.pfn_charge_efficiency,
            };
            (state, commands)
        }

        /// The PFN voltage at its soc: soc = (v / V_rated)^2.
        #[inline]
        fn pfn_voltage_v(&self, pfn_soc: f64) -> f64 {
            self.pfn_voltage_rated_v * pfn_soc.max(0.0).sqrt()
        }

        /// The PFN charging current while charging: the bound, the charger's
        /// power and the taper to full.
        #[inline]
        fn pfn_current_a(&self, pfn_soc: f64) -> f64 {
            let voltage_v = self.pfn_voltage_v(pfn_soc);
            let power_bound_a = if voltage_v > 0.0 {
                self.pfn_power_max_w * self.pfn_charge_efficiency / voltage_v
            } else {
                f64::INFINITY
            };
            let missing_charge_c = self.pfn_capacitance_f * (self.pfn_voltage_rated_v - voltage_v);
            let taper_a = missing_charge_c / self.pfn_taper_time_s;
            self.pfn_current_max_a.min(power_bound_a).min(taper_a).max(0.0)
        }
    }
}

held_state! {
    /// The charger's state at the last communication point.
    pub struct PfnCharger in crate::hybrid_controller::pfn_charger;
    pub(crate) group pfn_charger_state(pfn_charger, commit_pfn_charger) {
        /// The PFN charging state over the present step
        #[local(name = "pfn.charging.held")]
        pfn_charging_held: bool = false,
        /// With pfn.holdCharged false: until when the PFN is charged after the last weapon.trigger
        #[local(name = "pfn.engagementEnd", unit = "s")]
        pfn_engagement_end_s: f64 = f64::MIN,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hybrid_controller::HybridController;
    use crate::hybrid_controller::tests::{C, H, quiet};
    use crate::testing::assert_close;
    use fmu_runtime::variables::Variables;

    #[test]
    fn a_weapon_trigger_opens_the_engagement_window() {
        let block = HybridController { pfn_hold_charged: false, ..HybridController::from_start_values() };
        let idle = PfnChargerInputs { pfn_soc: 0.5, weapon_trigger: false };
        let (state, commands) = block.charge_pfn(&PfnCharger::default(), idle, 3.0);
        assert_eq!(state, PfnCharger::default());
        assert_eq!((commands.charging, commands.current_a, commands.bus_power_w), (false, 0.0, 0.0));
        let (state, commands) =
            block.charge_pfn(&PfnCharger::default(), PfnChargerInputs { weapon_trigger: true, ..idle }, 3.0);
        assert_eq!(state, PfnCharger { pfn_charging_held: true, pfn_engagement_end_s: 63.0 });
        // Half charged: the charger's power bound, its bus power pfn.powerMax.
        assert_close(commands.current_a, 400.0e3 * 0.95 / (10.0e3 * 0.5f64.sqrt()), 1e-12);
        assert_close(commands.bus_power_w, 400.0e3, 1e-12);
        assert!(block.charge_pfn(&state, idle, 62.9).1.charging);
        assert!(!block.charge_pfn(&state, idle, 63.0).1.charging);
    }

    #[test]
    fn pfn_charging_starts_below_soc_start_and_stops_at_soc_stop() {
        let mut c = quiet(&[("pfn.soc", 0.97)]);
        assert!(!c.get_bool("pfn.charging"), "0.97 is inside the hysteresis band, not charging from the start");
        assert_eq!(c.get("pfn.charge.current"), 0.0);
        // After a shot: empty, full current.
        c.set("pfn.soc", 0.0);
        assert!(c.get_bool("pfn.charging"));
        assert_eq!(c.get("pfn.charge.current"), 100.0);
        c.step(H);
        // Half charged: the charger's power bound, 400 kW * 0.95 / (10 kV sqrt(0.5)).
        c.set("pfn.soc", 0.5);
        assert_close(c.get("pfn.charge.current"), 400.0e3 * 0.95 / (10.0e3 * 0.5f64.sqrt()), 1e-12);
        assert_close(c.get("power.demand"), 400.0e3, 1e-12);
        c.step(H);
        // Near full: the taper, C (V_rated - V) / taperTime.
        c.set("pfn.soc", 0.98);
        assert!(c.get_bool("pfn.charging"), "charging goes on above socStart until socStop");
        assert_close(c.get("pfn.charge.current"), 0.04 * 10.0e3 * (1.0 - 0.98f64.sqrt()) / 0.2, 1e-12);
        c.step(H);
        c.set("pfn.soc", 0.995);
        assert!(!c.get_bool("pfn.charging"));
        assert_eq!(c.get("pfn.charge.current"), 0.0);
        c.step(H);
        c.set("pfn.soc", 0.96);
        assert!(!c.get_bool("pfn.charging"), "stopped: restarts only below socStart");
        c.step(H);
        c.set("pfn.soc", 0.94);
        assert!(c.get_bool("pfn.charging"));
    }

    #[test]
    fn the_taper_charges_a_capacitor_to_full_without_overshoot() {
        // The controller closed around a linear capacitor, the current held over each step.
        let (cap, v_rated, eta) = (PFN_CAPACITANCE_F, PFN_VOLTAGE_RATED_V, PFN_CHARGE_EFFICIENCY);
        let mut c = quiet(&[("pfn.soc", 0.0)]);
        let mut q = 0.0;
        let mut t = 0.0;
        let mut peak_power: f64 = 0.0;
        while t < 20.0 {
            let v = q / cap;
            c.set("pfn.soc", (v / v_rated).powi(2));
            let i = c.get("pfn.charge.current");
            peak_power = peak_power.max(v * i / eta);
            c.step(H);
            q += i * H;
            t += H;
            assert!(q <= cap * v_rated * (1.0 + 1e-12), "overshoot at t = {t}");
            if !c.get_bool("pfn.charging") && t > 1.0 {
                break;
            }
        }
        let soc = (q / (cap * v_rated)).powi(2);
        assert!((0.995..=1.0).contains(&soc), "stopped at soc {soc}");
        // 2 MJ at <= 400 kW through 0.95: in about 6 s, in time for a shot every 8 s.
        assert!(t < 7.0, "charged in {t} s");
        assert!(peak_power <= 400.0e3 * (1.0 + 0.02), "peak bus power {peak_power}");
    }

    #[test]
    fn without_hold_charged_the_pfn_is_charged_only_after_a_weapon_trigger() {
        let mut c = C::init_with(&[
            ("pfn.holdCharged", fmu_runtime::testing::Value::Boolean(false)),
            ("pfn.soc", fmu_runtime::testing::Value::Real(0.0)),
            ("battery.soc", fmu_runtime::testing::Value::Real(0.7)),
        ]);
        assert!(!c.get_bool("pfn.charging"));
        c.run(1.0, H);
        c.set_bool("weapon.trigger", true);
        assert!(c.get_bool("pfn.charging"));
        c.step(H);
        c.set_bool("weapon.trigger", false);
        assert!(c.get_bool("pfn.charging"));
        // 60 s of engagement from the trigger at t = 1 s.
        c.run_to(60.9, H);
        assert!(c.get_bool("pfn.charging"));
        c.run_to(61.1, H);
        assert!(!c.get_bool("pfn.charging"));
        assert_eq!(c.get("pfn.charge.current"), 0.0);
    }
}
