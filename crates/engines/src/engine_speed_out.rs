//! Scalable Engine with Speed Output (IMPACT Toolbox v3.00 summary, section 2):
//! throttle, on/off and the torque the driven side applies to the shaft in
//! (negative while it loads the engine: the one sign rule of every shaft
//! port, docs/conventions.md); shaft speed
//! (integrated over the engine's own inertia), developed torque, SFC and
//! fuel mass out. The variables and equations shared with the speed-input
//! engine are in [`crate::engine`] (physics in [`crate::map`]); this file
//! adds only the inertia.

use fmu_runtime::block_variables;
use fmu_runtime::{Block, BlockError, DefaultExperiment, Documentation, Equation, Log, Resource, Resources};

use crate::map::{self, EngineMap};

/// Default initial speed: an idle of 700 rpm = 700 * 2 pi / 60 rad/s.
const IDLE_SPEED_RAD_S: f64 = 700.0 * std::f64::consts::PI / 30.0;

block_variables! {
    /// The scalable engine with its own shaft inertia, loaded by a torque.
    pub struct EngineSpeedOut {
        // throttle, on
        use crate::engine::commands;
        /// Torque the driven side applies to the engine's shaft, positive in the direction of positive speed (negative while it loads the engine)
        #[input(name = "shaft.torque", unit = "N.m")]
        shaft_torque_n_m: f64 = 0.0,

        // ratedPower, ratedSpeed, throttleTimeConstant, throttleInitial, fuelMassInitial, dragCoulomb, dragViscous
        use crate::engine::engine_parameters;
        /// Rotating inertia of the engine (crankshaft and flywheel)
        #[parameter(name = "inertia", unit = "kg.m2", min = 0.0)]
        inertia_kg_m2: f64 = 2.5,
        /// Shaft speed at the start
        #[parameter(name = "speedInitial", unit = "rad/s", display_unit = "rpm", min = 0.0)]
        speed_initial_rad_s: f64 = IDLE_SPEED_RAD_S,
        // mapFile, integrator.maxStep
        use crate::engine::map_and_max_step {
            max_step_doc: "Largest internal RK4 step (checked against the lag and the speed dynamics)",
        };

        /// Shaft speed (a continuous state, never negative)
        #[output(name = "shaft.speed", unit = "rad/s", display_unit = "rpm", min = 0.0)]
        #[depends(shaft_speed_rad_s)]
        shaft_speed_rad_s: f64 = IDLE_SPEED_RAD_S,
        // torque, sfc, fuel.mass, fuel.massFlow, throttleLagged, running
        use crate::engine::engine_outputs;

        /// Shaft angular acceleration
        #[local(name = "der(shaft.speed)", unit = "rad/s2", derivative_of = "shaft.speed")]
        der_shaft_speed_rad_s2: f64 = 0.0,
        // der(fuel.mass), der(throttleLagged)
        use crate::engine::engine_derivatives;
        /// Drag torque of the engine (Coulomb plus viscous, while turning)
        #[local(name = "drag.torque", unit = "N.m")]
        drag_torque_n_m: f64 = 0.0,
        // fuel.emptyWarned
        use crate::engine::fuel_empty_warning;
    }
}

impl EngineSpeedOut {
    /// Every algebraic variable and derivative from the states and inputs;
    /// allocation-free. What both engines compute is in [`crate::engine`];
    /// here the inertia.
    fn evaluate(&mut self, engine_map: &EngineMap) {
        let shaft =
            self.evaluate_engine(engine_map, self.commands(), &self.engine_parameters(), self.shaft_speed_rad_s);
        self.store_engine_rates(shaft.rates);
        self.drag_torque_n_m = shaft.drag_n_m;
        // Newton's second law for rotation: J dw/dt = T_dev - T_drag + T_shaft,
        // T_shaft the torque the driven side applies (negative while it loads).
        let net_n_m = shaft.developed.torque_n_m - shaft.drag_n_m + self.shaft_torque_n_m;
        // A shaft at rest pushed backwards stays at rest (speed >= 0, IMPACT summary
        // section 2: the engine does not run below zero rpm); holding the
        // derivative at 0 there is Simulink's limited-integrator rule and
        // keeps every RK4 stage consistent with the clamp at 0.
        self.der_shaft_speed_rad_s2 =
            if shaft.speed_rad_s <= 0.0 && net_n_m < 0.0 { 0.0 } else { net_n_m / self.inertia_kg_m2 };
    }
}

impl Block for EngineSpeedOut {
    const IDENTIFIER: &'static str = "EngineSpeedOut";
    const DESCRIPTION: &'static str =
        "Scalable engine with speed output: throttle lag, normalized torque/SFC map, drag, inertia, fuel tank";
    const DOCUMENTATION: Documentation = crate::engine::documentation(
        "Scalable Engine with Speed Output",
        "A quasi-steady engine with its own shaft inertia, loaded by the torque the driven side \
            (a coupling, transmission or generator model) applies to its shaft, and sending back the shaft \
            speed. Sign rule of every shaft port: shaft.torque is the torque applied to the engine's shaft, \
            positive in the direction of positive speed, so a generator or any other load sends a negative \
            torque and connects without a sign change. The \
            developed torque comes from a normalized speed x throttle map scaled by rated power and speed; \
            Coulomb and viscous drag act while the shaft turns; the throttle passes through a first-order lag \
            limited to 0..1. Fuel is drawn from the tank at sfc x developed power; the remaining fuel mass is \
            an output for vehicle models. The engine is off (no developed torque, no fuel use) when `on` is \
            false or the tank is empty; an empty tank is reported once as a warning.",
        &crate::engine::equations(EQ_INERTIA),
    );
    const DEFAULT_EXPERIMENT: DefaultExperiment = crate::engine::DEFAULT_EXPERIMENT;
    const RESOURCES: &'static [Resource] = crate::engine::RESOURCES;

    type Tables = EngineMap;

    fn load_tables(&self, resources: &Resources<'_>) -> Result<EngineMap, BlockError> {
        EngineMap::load(resources, &self.map_file)
    }

    fn validate(&self, engine_map: &EngineMap) -> Result<(), BlockError> {
        self.validate_engine(engine_map, &self.engine_parameters())?;
        if self.inertia_kg_m2 <= 0.0 {
            return Err(BlockError::InvalidParameter {
                name: "inertia",
                value: self.inertia_kg_m2,
                reason: "must be > 0 (the shaft speed is integrated over it)",
            });
        }
        // Fastest eigenvalue of the speed dynamics, linearized:
        // |d(dw/dt)/dw| <= (T_rated max|d tau_n/dx| / w_rated + dragViscous) / J.
        let rating = self.rating();
        let stiffness_n_m_s_rad =
            rating.torque_n_m() * engine_map.max_speed_slope() / rating.speed_rad_s + self.drag_viscous_n_m_s_rad;
        if self.max_step_s * stiffness_n_m_s_rad / self.inertia_kg_m2 > map::RK4_STABILITY_LIMIT {
            return Err(BlockError::InvalidParameter {
                name: "integrator.maxStep",
                value: self.max_step_s,
                reason: "too large for the speed dynamics of this inertia and map \
                         (RK4 needs maxStep * (dT/dw) / inertia <= 2); lower it or raise the inertia",
            });
        }
        Ok(())
    }

    fn initialize(&mut self, engine_map: &EngineMap) {
        self.shaft_speed_rad_s = self.speed_initial_rad_s;
        self.initialize_engine_states(&self.engine_parameters());
        self.rearm_fuel_empty_warning();
        self.evaluate(engine_map);
    }

    fn discrete_update(&mut self, time: f64, _: &EngineMap, log: &mut dyn Log) -> Result<(), BlockError> {
        self.warn_once_when_the_tank_is_empty(time, self.fuel_mass_kg, self.fuel_mass_initial_kg, log);
        Ok(())
    }

    // Model Exchange: the empty tank's indicator. The inputs (throttle,
    // shaft.torque) enter the equations continuously and `on` is a
    // Boolean, set at events: nothing to sample at steps.
    const EVENT_INDICATORS: usize = 1;
    const SAMPLES_AT_INTEGRATOR_STEPS: bool = false;

    fn event_indicators(&self, _time: f64, _: &EngineMap, z: &mut [f64]) {
        z[0] = self.empty_tank_indicator();
    }

    // The shaft speed, the fuel and the lag integrate what `evaluate` finds.
    fn derivatives(&mut self, _time: f64, engine_map: &EngineMap) {
        self.evaluate(engine_map);
    }

    fn outputs(&mut self, _time: f64, engine_map: &EngineMap) {
        self.evaluate(engine_map);
    }
}

const EQ_INERTIA: Equation = Equation {
    text: "inertia * d(shaft.speed)/dt = T_dev - T_drag + shaft.torque (negative while loaded); shaft.speed >= 0, held at 0 \
           while the net torque at rest is negative",
    source: "Newton's second law for rotation (J dw/dt = sum of torques); IMPACT summary section 2 (speed output)",
};

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{Harness, WarningCount, init_map_err};
    use crate::testing::{after_the_default_experiment, rated_at, rated_torque, switched_off_for_one_second};
    use fmu_runtime::Model;

    type E = Harness<EngineSpeedOut>;

    const C: f64 = 40.0;
    const B: f64 = 0.25;

    /// Full throttle at the rated speed, under the load that holds it there,
    /// with `more` parameters set.
    fn at_the_rated_point_under_its_load(more: &[(&str, f64)]) -> E {
        let w = map::RATED_SPEED_RAD_S;
        let load = rated_torque() - (C + B * w);
        let mut setup = vec![("throttle", 1.0), ("throttleInitial", 1.0), ("speedInitial", w), ("shaft.torque", -load)];
        setup.extend_from_slice(more);
        E::init(&setup)
    }

    /// The speed where T_rated tau_n(w / w_rated, theta) - drag(w) = load,
    /// by bisection on the map itself over [lo, hi] (net torque decreasing).
    fn steady_speed(m: &EngineMap, theta: f64, load: f64, lo: f64, hi: f64) -> f64 {
        let net = |w: f64| rated_torque() * m.torque.eval(w / map::RATED_SPEED_RAD_S, theta) - (C + B * w) - load;
        let (mut a, mut b) = (lo, hi);
        assert!(net(a) > 0.0 && net(b) < 0.0);
        for _ in 0..200 {
            let mid = 0.5 * (a + b);
            if net(mid) > 0.0 { a = mid } else { b = mid }
        }
        0.5 * (a + b)
    }

    #[test]
    fn the_declaration_is_valid() {
        let info = fmu_runtime::describe::<EngineSpeedOut>().unwrap();
        let names = E::state_names();
        assert_eq!(names, ["shaft.speed", "fuel.mass", "throttleLagged"]);
        // The speed output is a state: no direct feedthrough from the load torque.
        let speed = info.variable("shaft.speed").unwrap();
        assert_eq!(speed.depends_on, vec![speed.value_reference]);
        assert_eq!(EngineSpeedOut::RESOURCES[0].file_name, "diesel_300kW.json");
    }

    #[test]
    fn rated_point_is_steady_under_its_load_and_burns_sfc_times_rated_power() {
        let w = map::RATED_SPEED_RAD_S;
        let mut e = at_the_rated_point_under_its_load(&[]);
        e.run(10.0, 0.01);
        assert!((e.get("shaft.speed") - w).abs() < 1e-9, "{}", e.get("shaft.speed"));
        let p = e.get("torque") * e.get("shaft.speed");
        assert!((p - map::RATED_POWER_W).abs() < 1e-6, "{p}");
        let used = 600.0 - e.get("fuel.mass");
        let exact = e.get("sfc") * map::RATED_POWER_W * 10.0;
        assert!((used - exact).abs() < 1e-9 * exact, "{used} vs {exact}");
    }

    #[test]
    fn reaches_the_speed_where_developed_torque_balances_load_and_drag() {
        for (theta, load) in [(1.0, 800.0), (0.5, 300.0), (0.75, 0.0)] {
            let mut e = E::init(&[
                ("throttle", theta),
                ("throttleInitial", theta),
                ("speedInitial", map::RATED_SPEED_RAD_S),
                ("shaft.torque", -load),
            ]);
            e.run(20.0, 0.01);
            let w_ss =
                steady_speed(e.tables(), theta, load, 0.9 * map::RATED_SPEED_RAD_S, 1.15 * map::RATED_SPEED_RAD_S);
            let w = e.get("shaft.speed");
            assert!((w - w_ss).abs() < 1e-6 * w_ss, "theta {theta}, load {load}: {w} vs {w_ss}");
            let balance = e.get("torque") - (C + B * w) - load;
            assert!(balance.abs() < 1e-4, "{balance}");
        }
    }

    #[test]
    fn coasting_follows_j_dw_dt_and_stops_at_zero() {
        // Throttle 0, load L: J dw/dt = -(C + L) - B w, so
        // w(t) = (w0 + k) exp(-B t / J) - k with k = (C + L) / B, until w = 0.
        let (j, l, w0) = (5.0, 100.0, map::RATED_SPEED_RAD_S);
        let mut e = E::init(&[("inertia", j), ("speedInitial", w0), ("shaft.torque", -l)]);
        let k = (C + l) / B;
        for &t in &[0.5, 1.0, 2.0, 3.0] {
            e.run_to(t, 0.01);
            let exact = (w0 + k) * (-B * t / j).exp() - k;
            let w = e.get("shaft.speed");
            assert!((w - exact).abs() < 1e-8, "t = {t}: {w} vs {exact}");
            assert!((e.get("der(shaft.speed)") - (-(C + l) - B * w) / j).abs() < 1e-9);
        }
        let t_stop = j / B * ((w0 + k) / k).ln();
        e.run_to(t_stop.ceil() + 1.0, 0.01);
        assert_eq!(e.get("shaft.speed"), 0.0);
        assert_eq!(e.get("der(shaft.speed)"), 0.0, "held at rest against the load");
        assert_eq!(e.get("drag.torque"), 0.0, "no drag at rest");
    }

    #[test]
    fn throttle_lag_follows_the_first_order_step_response() {
        let mut e = E::init(&[("speedInitial", map::RATED_SPEED_RAD_S)]);
        e.set("throttle", 1.0);
        for &t in &[0.1, 0.3, 0.9] {
            e.run_to(t, 0.01);
            let exact = 1.0 - (-t / 0.3f64).exp();
            assert!((e.get("throttleLagged") - exact).abs() < 1e-9);
        }
    }

    #[test]
    fn off_develops_no_torque_and_the_engine_coasts() {
        let w0 = map::RATED_SPEED_RAD_S;
        let mut e = switched_off_for_one_second::<EngineSpeedOut>("speedInitial", w0);
        let k = C / B;
        let exact = (w0 + k) * (-B * 1.0 / 2.5f64).exp() - k;
        assert!((e.get("shaft.speed") - exact).abs() < 1e-8);
        assert!(!e.get_bool("running"));
    }

    #[test]
    fn an_empty_tank_shuts_the_engine_off_and_warns_once() {
        let mut e = at_the_rated_point_under_its_load(&[("fuelMassInitial", 0.05)]);
        let mut log = WarningCount::default();
        for _ in 0..1000 {
            let t = e.instance.time();
            e.instance.do_step(t, 0.01, &mut log).unwrap();
            assert!(e.get("fuel.mass") >= 0.0);
        }
        assert_eq!(e.get("fuel.mass"), 0.0);
        assert_eq!(e.get("torque"), 0.0);
        assert_eq!(e.get("fuel.massFlow"), 0.0);
        assert_eq!(e.get("shaft.speed"), 0.0, "the load and drag stop the engine");
        assert_eq!(log.warnings, 1, "{:?}", log.messages);
        assert!(log.messages[0].starts_with("EngineSpeedOut: fuel tank empty"));
    }

    #[test]
    fn doubling_rated_power_doubles_torque_at_the_same_normalized_point() {
        let torque = |p: f64| {
            let mut e = rated_at::<EngineSpeedOut>(p, 0.4, ("speedInitial", 0.65 * map::RATED_SPEED_RAD_S));
            e.get("torque")
        };
        let (t1, t2) = (torque(300e3), torque(600e3));
        assert!((t2 - 2.0 * t1).abs() < 1e-9 * t1, "{t1} {t2}");
        assert!((t1 - 0.4 * 1.245 * rated_torque()).abs() < 1e-9, "{t1}");
    }

    #[test]
    fn bad_parameters_are_refused_with_their_names() {
        let mut i = E::fresh();
        assert!(i.set_real(&[E::vr("inertia")], &[-1.0]).unwrap_err().to_string().contains("inertia"));
        assert!(i.set_real(&[E::vr("ratedPower")], &[-3.0]).unwrap_err().to_string().contains("ratedPower"));
        assert!(E::init_err(&[("inertia", 0.0)]).contains("\"inertia\" = 0 is invalid"));
        let e = E::init_err(&[("inertia", 0.01)]);
        assert!(e.contains("integrator.maxStep") && e.contains("speed dynamics"), "{e}");
        E::init(&[("inertia", 0.01), ("integrator.maxStep", 1e-4)]);
        let e = E::init_err(&[("throttleTimeConstant", 0.0)]);
        assert!(e.contains("throttleTimeConstant"), "{e}");
        let mut e = E::init(&[]);
        let err = e.instance.set_real(&[E::vr("shaft.torque")], &[f64::NAN]).unwrap_err().to_string();
        assert!(err.contains("shaft.torque") && err.contains("finite"), "{err}");
    }

    #[test]
    fn a_missing_or_malformed_map_names_the_file() {
        let e = init_map_err::<EngineSpeedOut>("missing_map.json");
        assert!(e.contains("missing_map.json") && e.contains("cannot be read"), "{e}");
        let bad = crate::testing::temp_file(
            "out_ragged.json",
            r#"{"torque": {"x": [0, 1], "y": [0, 1], "z": [[0, 0], [0]]},
            "sfc": {"x": [0, 1], "y": [0, 1], "z": [[0, 0], [0, 0]]}}"#,
        );
        let e = init_map_err::<EngineSpeedOut>(bad.to_str().unwrap());
        assert!(e.contains("out_ragged.json") && e.contains("row 1 of \"torque.z\""), "{e}");
    }

    #[test]
    fn runs_out_of_the_box_with_its_default_experiment() {
        let mut e = after_the_default_experiment::<EngineSpeedOut>();
        // Throttle 0 from idle: drag alone brings the engine to rest.
        assert_eq!(e.get("shaft.speed"), 0.0);
    }
}
