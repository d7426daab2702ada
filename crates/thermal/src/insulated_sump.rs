//! Insulated Sump (IMPACT Toolbox v3.00 summary, section 6): a perfectly mixed,
//! insulated control volume of fluid fed and drained by two cooling loops;
//! its volume changes with the mass flows in and out, and the fluid leaves
//! at the sump's temperature. Vertical walls: the level is the volume over
//! a constant area.
//!
//! The inputs are held over a communication step, so the step is solved in
//! closed form (exact for any step size, no integrator): the state at the
//! start of each step and that step's inputs are kept, and the outputs are
//! the closed-form solution at the end.

use fmu_runtime::block_variables;
use fmu_runtime::variables::Variability;
use fmu_runtime::{Block, BlockError, DefaultExperiment, Documentation, Equation, Log};

use crate::radiator::{check_flow, check_temperature};

/// The sump's mass and temperature `elapsed_s` after a point where they were
/// `mass0_kg` and `temperature0_k`, for constant flows, and whether it is
/// held empty with more asked out than comes in.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SumpState {
    pub mass_kg: f64,
    pub temperature_k: f64,
    pub dry: bool,
}

/// Constant flows into and out of the sump, over one step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SumpFlows {
    pub in1_kg_s: f64,
    pub temperature1_k: f64,
    pub in2_kg_s: f64,
    pub temperature2_k: f64,
    /// Both loops' outflows together.
    pub out_kg_s: f64,
}

/// The closed form of the perfectly mixed volume for constant flows:
/// dm/dt = in − out = Δ, so m = m0 + Δ τ; and from d(m T)/dt = Σ ṁin Tin −
/// out T, m dT/dt = in (T_mix − T) with T_mix = Σ ṁin Tin / in, so
/// T_mix − T = (T_mix − T0) (m / m0)^(−in/Δ), or exp(−in τ / m0) for Δ = 0
/// (the continuous limit of −(in/Δ) ln(1 + Δ τ / m0)). Drained (Δ < 0), the
/// mass reaches 0 at τ = m0 / (−Δ) and T tends to T_mix there; from then on
/// the sump is held empty: m = 0, the outflows limited to the inflows, which
/// pass through at T_mix (with no inflow the last temperature is held).
#[inline]
pub fn sump_after(mass0_kg: f64, temperature0_k: f64, f: &SumpFlows, elapsed_s: f64) -> SumpState {
    let inflow_kg_s = f.in1_kg_s + f.in2_kg_s;
    let net_kg_s = inflow_kg_s - f.out_kg_s;
    let mixed_inlet_k = if inflow_kg_s > 0.0 {
        (f.in1_kg_s * f.temperature1_k + f.in2_kg_s * f.temperature2_k) / inflow_kg_s
    } else {
        temperature0_k
    };
    let held_empty = SumpState { mass_kg: 0.0, temperature_k: mixed_inlet_k, dry: f.out_kg_s > inflow_kg_s };
    let mass_kg = mass0_kg + net_kg_s * elapsed_s;
    if mass_kg <= 0.0 || (mass0_kg <= 0.0 && net_kg_s <= 0.0) {
        return held_empty;
    }
    let temperature_k = if inflow_kg_s <= 0.0 {
        temperature0_k
    } else if mass0_kg <= 0.0 {
        // Filling from empty: everything in the sump came in at T_mix.
        mixed_inlet_k
    } else {
        let exponent = if net_kg_s == 0.0 {
            -inflow_kg_s * elapsed_s / mass0_kg
        } else {
            -(inflow_kg_s / net_kg_s) * (net_kg_s * elapsed_s / mass0_kg).ln_1p()
        };
        mixed_inlet_k - (mixed_inlet_k - temperature0_k) * exponent.exp()
    };
    SumpState { mass_kg, temperature_k, dry: false }
}

const EQ_MASS: Equation = Equation {
    text: "d(mass)/dt = loop1.massFlowIn + loop2.massFlowIn - loop1.massFlowOut - loop2.massFlowOut; mass >= 0: \
           an empty sump is held at empty, its outflows limited to its inflows (and said through the logger)",
    source: "conservation of mass of a control volume (IMPACT summary section 6: volume changing with user-defined mass \
             flows)",
};
const EQ_ENERGY: Equation = Equation {
    text: "d(mass T)/dt = sum(massFlowIn_i inletTemperature_i) - (sum massFlowOut_i) T, so mass dT/dt = \
           in (T_mix - T); for the flows held over a step: mass = m0 + (in - out) t, T = T_mix - (T_mix - T0) \
           (mass / m0)^(-in / (in - out)) (exp(-in t / m0) when in = out); the outlets at T",
    source: "energy balance of a perfectly mixed, insulated control volume with constant specific heat (IMPACT summary \
             section 6: perfect mixing, outlet temperature equal to sump temperature, a weighted average of the \
             temperatures); its exact solution for constant flows",
};
const EQ_LEVEL: Equation = Equation {
    text: "level = mass / (density * area); energy = mass * specificHeat * temperature (from 0 K)",
    source: "definition (vertical walls: constant free-surface area, zero volume when empty; IMPACT summary section 6)",
};

block_variables! {
    /// A perfectly mixed insulated sump fed and drained by two cooling loops.
    pub struct InsulatedSump {
        /// Temperature of loop 1's fluid entering the sump
        #[input(name = "loop1.inletTemperature", unit = "K", display_unit = "degC", min = 0.0)]
        loop1_inlet_temperature_k: f64 = 353.15,
        /// Mass flow entering the sump from loop 1 (>= 0)
        #[input(name = "loop1.massFlowIn", unit = "kg/s", min = 0.0)]
        loop1_mass_flow_in_kg_s: f64 = 0.5,
        /// Mass flow leaving the sump into loop 1 (>= 0; at the sump's temperature)
        #[input(name = "loop1.massFlowOut", unit = "kg/s", min = 0.0)]
        loop1_mass_flow_out_kg_s: f64 = 0.5,
        /// Temperature of loop 2's fluid entering the sump
        #[input(name = "loop2.inletTemperature", unit = "K", display_unit = "degC", min = 0.0)]
        loop2_inlet_temperature_k: f64 = 323.15,
        /// Mass flow entering the sump from loop 2 (>= 0)
        #[input(name = "loop2.massFlowIn", unit = "kg/s", min = 0.0)]
        loop2_mass_flow_in_kg_s: f64 = 0.3,
        /// Mass flow leaving the sump into loop 2 (>= 0; at the sump's temperature)
        #[input(name = "loop2.massFlowOut", unit = "kg/s", min = 0.0)]
        loop2_mass_flow_out_kg_s: f64 = 0.3,

        /// Mass of fluid in the sump at the start (>= 0)
        #[parameter(name = "massInitial", unit = "kg", min = 0.0)]
        mass_initial_kg: f64 = 40.0,
        /// Temperature of the sump at the start (absolute)
        #[parameter(name = "temperatureInitial", unit = "K", display_unit = "degC", min = 0.0)]
        temperature_initial_k: f64 = 333.15,
        /// Specific heat of the fluid (constant, > 0)
        #[parameter(name = "specificHeat", unit = "J/(kg.K)", min = 0.0)]
        specific_heat_j_kg_k: f64 = 4180.0,
        /// Density of the fluid (constant, > 0)
        #[parameter(name = "density", unit = "kg/m3", min = 0.0)]
        density_kg_m3: f64 = 1000.0,
        /// Free-surface area of the sump (vertical walls, > 0)
        #[parameter(name = "area", unit = "m2", min = 0.0)]
        area_m2: f64 = 0.2,

        /// Temperature of the sump, and of the fluid leaving it into both loops
        #[output(name = "temperature", unit = "K", display_unit = "degC")]
        #[depends()]
        temperature_k: f64 = 0.0,
        /// Mass of fluid in the sump (never negative)
        #[output(name = "mass", unit = "kg")]
        #[depends()]
        mass_kg: f64 = 0.0,
        /// Fluid level above the sump's floor
        #[output(name = "level", unit = "m")]
        #[depends()]
        level_m: f64 = 0.0,
        /// Heat content of the fluid, mass * specificHeat * temperature (from 0 K)
        #[output(name = "energy", unit = "J", display_unit = "MJ")]
        #[depends()]
        energy_j: f64 = 0.0,
        /// True while the sump is empty and more is asked out than comes in (the outflows are then limited to the inflows)
        #[output(name = "dry")]
        #[depends()]
        dry: bool = false,

        /// Communication point at which the present step began
        #[local(name = "stepStartTime", unit = "s", variability = Some(Variability::Discrete))]
        step_start_time_s: f64 = 0.0,
        /// Mass at that point
        #[local(name = "stepStartMass", unit = "kg", variability = Some(Variability::Discrete))]
        step_start_mass_kg: f64 = 0.0,
        /// Temperature at that point
        #[local(name = "stepStartTemperature", unit = "K", variability = Some(Variability::Discrete))]
        step_start_temperature_k: f64 = 0.0,
        /// loop1.massFlowIn held over the present step
        #[local(name = "held.loop1.massFlowIn", unit = "kg/s", variability = Some(Variability::Discrete))]
        held_in1_kg_s: f64 = 0.0,
        /// loop1.inletTemperature held over the present step
        #[local(name = "held.loop1.inletTemperature", unit = "K", variability = Some(Variability::Discrete))]
        held_temperature1_k: f64 = 0.0,
        /// loop2.massFlowIn held over the present step
        #[local(name = "held.loop2.massFlowIn", unit = "kg/s", variability = Some(Variability::Discrete))]
        held_in2_kg_s: f64 = 0.0,
        /// loop2.inletTemperature held over the present step
        #[local(name = "held.loop2.inletTemperature", unit = "K", variability = Some(Variability::Discrete))]
        held_temperature2_k: f64 = 0.0,
        /// Both outflows together, held over the present step
        #[local(name = "held.massFlowOut", unit = "kg/s", variability = Some(Variability::Discrete))]
        held_out_kg_s: f64 = 0.0,
        /// True once the present dry spell has been said through the logger
        #[local(name = "dryWarned")]
        dry_warned: bool = false,
    }
}

impl InsulatedSump {
    #[inline]
    fn held_flows(&self) -> SumpFlows {
        SumpFlows {
            in1_kg_s: self.held_in1_kg_s,
            temperature1_k: self.held_temperature1_k,
            in2_kg_s: self.held_in2_kg_s,
            temperature2_k: self.held_temperature2_k,
            out_kg_s: self.held_out_kg_s,
        }
    }
}

impl Block for InsulatedSump {
    const IDENTIFIER: &'static str = "InsulatedSump";
    const DESCRIPTION: &'static str =
        "Insulated sump: perfectly mixed volume fed and drained by two cooling loops, outlet at the sump temperature";
    const DOCUMENTATION: Documentation = Documentation {
        impact_name: "Insulated Sump",
        purpose: "A control volume of fluid in an insulated sump with two cooling loops: each loop brings fluid \
            in at its inlet temperature and takes fluid out at the sump's temperature, at mass flows the user (or \
            the loops' pumps) sets, so the volume may change. The fluid is perfectly mixed: the sump's \
            temperature, the temperature of both outlets, is the mass-weighted result of the energy balance of \
            both loops. The level follows from the density and the sump's constant area (vertical walls). A sump \
            that runs dry is said through the logger and held at empty (the outflows limited to the inflows; \
            `dry` true), never a negative mass. For the flows held over a communication step, the block's \
            equations are solved in closed form, so a step of any length is exact.",
        equations: &[EQ_MASS, EQ_ENERGY, EQ_LEVEL],
        default_data: "NOTIONAL coolant sump (expansion tank) of the ~20 t vehicle's cooling system (made up for \
            this project): 40 kg of water (4180 J/(kg.K), 1000 kg/m3) at 60 degC in a tank of 0.2 m2 (0.2 m \
            deep); loop 1 (engine) returns 0.5 kg/s at 80 degC, loop 2 (motors and electronics) 0.3 kg/s at \
            50 degC, each drawing as much as it returns, so the level holds and the sump settles at the mixed \
            68.75 degC (341.9 K) with a time constant of 50 s.",
        limitations: "Perfect mixing (no stratification); an insulated sump (no heat through its walls; the IMPACT summary \
            reserves that for the next generation of the model); constant specific heat and density; outlets \
            at the sump's temperature; no overflow (the level is not bounded above). The flows are taken as \
            constant over each communication step.",
    };
    const DEFAULT_EXPERIMENT: DefaultExperiment =
        DefaultExperiment { start_time: 0.0, stop_time: 600.0, step_size: 1.0 };

    fmu_runtime::no_tables!();

    fn validate(&self, _: &()) -> Result<(), BlockError> {
        for (name, value, reason) in [
            ("specificHeat", self.specific_heat_j_kg_k, "a specific heat is > 0"),
            ("density", self.density_kg_m3, "a density is > 0"),
            ("area", self.area_m2, "the sump's area is > 0 (its level is mass / (density area))"),
            ("temperatureInitial", self.temperature_initial_k, "an absolute temperature (K) is > 0"),
        ] {
            if value <= 0.0 {
                return Err(BlockError::InvalidParameter { name, value, reason });
            }
        }
        Ok(())
    }

    fn initialize(&mut self, _: &()) {
        // Until the first step, nothing flows: the outputs are the initial state.
        self.step_start_time_s = 0.0;
        self.step_start_mass_kg = self.mass_initial_kg;
        self.step_start_temperature_k = self.temperature_initial_k;
        self.held_in1_kg_s = 0.0;
        self.held_in2_kg_s = 0.0;
        self.held_out_kg_s = 0.0;
        self.held_temperature1_k = self.temperature_initial_k;
        self.held_temperature2_k = self.temperature_initial_k;
        self.dry_warned = false;
    }

    fn discrete_update(&mut self, time: f64, _: &(), log: &mut dyn Log) -> Result<(), BlockError> {
        check_flow("loop1.massFlowIn", self.loop1_mass_flow_in_kg_s)?;
        check_flow("loop1.massFlowOut", self.loop1_mass_flow_out_kg_s)?;
        check_flow("loop2.massFlowIn", self.loop2_mass_flow_in_kg_s)?;
        check_flow("loop2.massFlowOut", self.loop2_mass_flow_out_kg_s)?;
        check_temperature("loop1.inletTemperature", self.loop1_inlet_temperature_k)?;
        check_temperature("loop2.inletTemperature", self.loop2_inlet_temperature_k)?;
        // The step that ended here: did it run the sump dry?
        if self.dry && !self.dry_warned {
            self.dry_warned = true;
            let flows = self.held_flows();
            let net_kg_s = flows.in1_kg_s + flows.in2_kg_s - flows.out_kg_s;
            log.warning(format_args!(
                "InsulatedSump: the sump ran dry at t = {} s (outflows {} kg/s, inflows {} kg/s); it is held at \
                 empty, the outflows limited to the inflows",
                self.step_start_time_s + self.step_start_mass_kg / -net_kg_s,
                flows.out_kg_s,
                flows.in1_kg_s + flows.in2_kg_s
            ));
        }
        if self.mass_kg > 0.0 {
            self.dry_warned = false;
        }
        // The state at this point (the closed form at the end of the last step) and this step's flows.
        self.step_start_time_s = time;
        self.step_start_mass_kg = self.mass_kg;
        self.step_start_temperature_k = self.temperature_k;
        self.held_in1_kg_s = self.loop1_mass_flow_in_kg_s;
        self.held_temperature1_k = self.loop1_inlet_temperature_k;
        self.held_in2_kg_s = self.loop2_mass_flow_in_kg_s;
        self.held_temperature2_k = self.loop2_inlet_temperature_k;
        self.held_out_kg_s = self.loop1_mass_flow_out_kg_s + self.loop2_mass_flow_out_kg_s;
        Ok(())
    }

    fn outputs(&mut self, time: f64, _: &()) {
        let elapsed_s = (time - self.step_start_time_s).max(0.0);
        let s = sump_after(self.step_start_mass_kg, self.step_start_temperature_k, &self.held_flows(), elapsed_s);
        self.mass_kg = s.mass_kg;
        self.temperature_k = s.temperature_k;
        self.dry = s.dry;
        self.level_m = s.mass_kg / (self.density_kg_m3 * self.area_m2);
        self.energy_j = s.mass_kg * self.specific_heat_j_kg_k * s.temperature_k;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{Harness, WarningCount, assert_close};

    type S = Harness<InsulatedSump>;

    #[test]
    fn constant_flows_follow_the_closed_form_for_any_step() {
        // Filling: in 1.0 (0.6 at 350 K, 0.4 at 320 K), out 0.2: T_mix = 338 K, exponent -in/(in - out) = -1.25.
        let values = [
            ("loop1.massFlowIn", 0.6),
            ("loop1.inletTemperature", 350.0),
            ("loop2.massFlowIn", 0.4),
            ("loop2.inletTemperature", 320.0),
            ("loop1.massFlowOut", 0.15),
            ("loop2.massFlowOut", 0.05),
            ("massInitial", 20.0),
            ("temperatureInitial", 300.0),
        ];
        for h in [0.1, 1.0, 7.0] {
            let mut s = S::init(&values);
            s.run_to(70.0, h);
            let m = 20.0 + 0.8 * 70.0;
            let t = 338.0 - (338.0 - 300.0) * (m / 20.0f64).powf(-1.25);
            assert_close(s.get("mass"), m, 1e-13);
            assert_close(s.get("temperature"), t, 1e-12);
            assert_close(s.get("level"), m / 200.0, 1e-13);
            assert_close(s.get("energy"), m * 4180.0 * t, 1e-12);
        }
    }

    #[test]
    fn equal_flows_relax_exponentially_to_the_mixed_inlet() {
        let mut s = S::init(&[]);
        s.run_to(100.0, 1.0);
        let t_mix = (0.5 * 353.15 + 0.3 * 323.15) / 0.8;
        assert_close(s.get("temperature"), t_mix - (t_mix - 333.15) * (-0.8 * 100.0 / 40.0f64).exp(), 1e-12);
        assert_eq!(s.get("mass"), 40.0);
    }

    #[test]
    fn a_sump_that_runs_dry_is_held_at_empty_and_said_once() {
        let mut s = S::init(&[("loop1.massFlowOut", 1.5), ("massInitial", 10.0)]);
        let mut log = WarningCount::default();
        // Out 1.5 + 0.3, in 0.5 + 0.3: net -1 kg/s, empty at 10 s.
        for _ in 0..30 {
            s.step_logged(1.0, &mut log);
            assert!(s.get("mass") >= 0.0);
        }
        assert_eq!(s.get("mass"), 0.0);
        assert!(s.get_bool("dry"));
        assert_close(s.get("temperature"), (0.5 * 353.15 + 0.3 * 323.15) / 0.8, 1e-12);
        assert_eq!(log.warnings, 1, "{:?}", log.messages);
        assert!(
            log.messages[0].contains("ran dry at t = 10 s (outflows 1.8 kg/s, inflows 0.8 kg/s)"),
            "{}",
            log.messages[0]
        );
        // Refilled, it mixes from the inflow's temperature; a second dry spell is said again.
        s.set("loop1.massFlowOut", 0.0);
        s.step_logged(5.0, &mut log);
        assert_close(s.get("mass"), (0.8 - 0.3) * 5.0, 1e-14);
        assert!(!s.get_bool("dry"));
        s.set("loop1.massFlowOut", 5.0);
        s.step_logged(5.0, &mut log);
        s.step_logged(5.0, &mut log);
        assert_eq!(log.warnings, 2);
    }

    #[test]
    fn bad_parameters_and_inputs_are_refused_by_name() {
        assert!(S::init_err(&[("area", 0.0)]).contains("\"area\" = 0 is invalid"));
        assert!(S::init_err(&[("density", 0.0)]).contains("\"density\" = 0 is invalid"));
        let mut s = S::init(&[]);
        s.set("loop2.massFlowOut", -0.1);
        assert!(s.step_err(1.0).contains("\"loop2.massFlowOut\" = -0.1: is negative"));
    }
}
