//! Solid to Liquid Heat Exchanger (IMPACT Toolbox v3.00 summary, section 6):
//! a homogeneous lumped thermal mass, heated by a heat flow (a machine's
//! losses) and cooled by a forced, turbulent liquid. The convection is
//! calibrated at one known operating point and scaled from it with the
//! flow and a temperature-dependent coolant viscosity; the pressure drop in
//! the coolant line likewise.

use std::path::PathBuf;

use fmu_runtime::block_variables;
use fmu_runtime::table::{self, Table1D};
use fmu_runtime::{Block, BlockError, DefaultExperiment, Documentation, Equation, Log, Resource, Resources};
use serde::Deserialize;

use crate::radiator::{check_flow, check_temperature};

/// The file name of the shipped coolant viscosity table.
pub const DEFAULT_VISCOSITY_FILE: &str = "viscosity_water.json";

pub const VISCOSITY_RESOURCE: Resource =
    Resource { file_name: DEFAULT_VISCOSITY_FILE, contents: include_str!("../resources/viscosity_water.json") };

/// RK4's stability limit on the real axis is |λ h| < 2.785; the block asks
/// for a margin below it.
const RK4_STABILITY_LIMIT: f64 = 2.0;

/// The viscosity file's JSON schema; other keys (a `description`) are ignored.
#[derive(Deserialize)]
struct ViscosityFile {
    temperature: Vec<f64>,
    viscosity: Vec<f64>,
}

/// The coolant's dynamic viscosity (Pa.s) over temperature (K).
#[derive(Clone, Debug)]
pub struct CoolantViscosity {
    pub file: PathBuf,
    pub table: Table1D,
}

impl CoolantViscosity {
    pub fn load(resources: &Resources<'_>, file_name: &str) -> Result<Self, BlockError> {
        let path = resources.resolve(file_name);
        let f: ViscosityFile = table::load(&path)?;
        let v = CoolantViscosity { file: path, table: Table1D { x: f.temperature, y: f.viscosity } };
        table::in_file(&v.file, v.check())?;
        Ok(v)
    }

    fn check(&self) -> Result<(), String> {
        // Table1D names its columns x and y; here they are the file's temperature and viscosity.
        self.table
            .check("viscosity")
            .map_err(|e| e.replace("viscosity.x", "temperature").replace("viscosity.y", "viscosity"))?;
        if let Some(k) = self.table.x.iter().position(|t| *t <= 0.0) {
            return Err(format!("\"temperature[{k}]\" = {} is not an absolute temperature (K, > 0)", self.table.x[k]));
        }
        if let Some(k) = self.table.y.iter().position(|m| *m <= 0.0) {
            return Err(format!("\"viscosity[{k}]\" = {} Pa.s: a viscosity is > 0", self.table.y[k]));
        }
        Ok(())
    }

    #[inline]
    pub fn at(&self, temperature_k: f64) -> f64 {
        self.table.eval(temperature_k)
    }
}

/// The convection from the solid to the coolant at one operating point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Convection {
    pub ha_w_k: f64,
    pub effectiveness: f64,
    pub heat_to_coolant_w: f64,
    pub outlet_temperature_k: f64,
    pub pressure_drop_pa: f64,
    pub viscosity_pa_s: f64,
}

const EQ_SOLID: Equation = Equation {
    text: "solid.heatCapacity * d(solid.temperature)/dt = heat - heat.toCoolant (the state is the solid's energy \
           E = solid.heatCapacity * solid.temperature, dE/dt = heat - heat.toCoolant)",
    source: "energy balance of a lumped capacitance (Incropera, Fundamentals of Heat and Mass Transfer, 6th ed., \
             section 5.3); IMPACT summary section 6 (single lumped thermal mass, conduction much faster than convection)",
};
const EQ_DITTUS_BOELTER: Equation = Equation {
    text: "hA = hA.reference * (m / massFlow.reference)^0.8 * (mu(T_m) / mu(temperature.reference))^-0.4, with \
           mu from the viscosity table at the coolant's bulk mean temperature T_m = (T_in + T_out) / 2 (one \
           correction from T_m = T_in)",
    source: "Dittus-Boelter, Nu = 0.023 Re^0.8 Pr^0.4 for a heated fluid in turbulent flow (Incropera, 6th ed., \
             eq. 8.60); with Re ~ m / mu and Pr ~ mu (cp and k constant), h ~ m^0.8 mu^-0.4, scaled from the \
             calibration point; properties at the bulk mean temperature (Incropera section 8.5)",
};
const EQ_EFFECTIVENESS: Equation = Equation {
    text: "effectiveness = 1 - exp(-hA / (m cp)); heat.toCoolant = effectiveness * m cp (solid.temperature - \
           T_in); coolant.outletTemperature = T_in + effectiveness (solid.temperature - T_in); zero flow: hA -> 0 \
           but NTU = hA / (m cp) ~ m^-0.2 -> infinity, so effectiveness = 1, heat.toCoolant = 0 and the stagnant \
           coolant at the solid's temperature",
    source: "fluid over an isothermal wall, (T_s - T_out) / (T_s - T_in) = exp(-hA / (m cp)) (Incropera, 6th \
             ed., eq. 8.42b); the zero-flow values are its limit",
};
const EQ_PRESSURE: Equation = Equation {
    text: "coolant.pressureDrop = pressureDrop.reference * (m / massFlow.reference)^1.75 * (mu(T_m) / \
           mu(temperature.reference))^0.25",
    source: "Darcy-Weisbach dp = f (L/D) rho u^2 / 2 with the Blasius friction factor f = 0.316 Re^-1/4 for \
             turbulent flow in smooth tubes (Incropera, 6th ed., eqs. 8.22a, 8.20b): dp ~ m^1.75 mu^0.25",
};

block_variables! {
    /// A lumped solid with heat in, cooled by a forced turbulent liquid, calibrated at a known point.
    pub struct SolidLiquidHx {
        /// Heat flow into the solid (a machine's power.loss)
        #[input(name = "heat", unit = "W", display_unit = "kW")]
        heat_w: f64 = 5000.0,
        /// Temperature of the coolant entering the exchanger
        #[input(name = "coolant.inletTemperature", unit = "K", display_unit = "degC", min = 0.0)]
        coolant_inlet_temperature_k: f64 = 333.15,
        /// Coolant mass flow (>= 0)
        #[input(name = "coolant.massFlow", unit = "kg/s", min = 0.0)]
        coolant_mass_flow_kg_s: f64 = 0.5,

        /// Heat capacity of the solid (mass times specific heat, > 0)
        #[parameter(name = "solid.heatCapacity", unit = "J/K", min = 0.0)]
        solid_heat_capacity_j_k: f64 = 75000.0,
        /// Temperature of the solid at the start
        #[parameter(name = "solid.temperatureInitial", unit = "K", display_unit = "degC", min = 0.0)]
        solid_temperature_initial_k: f64 = 333.15,
        /// Specific heat of the coolant (constant, > 0)
        #[parameter(name = "coolant.specificHeat", unit = "J/(kg.K)", min = 0.0)]
        coolant_specific_heat_j_kg_k: f64 = 4180.0,
        /// Convective heat transfer coefficient times area at the calibration point
        #[parameter(name = "hA.reference", unit = "W/K", min = 0.0)]
        ha_reference_w_k: f64 = 1500.0,
        /// Coolant mass flow at the calibration point (> 0)
        #[parameter(name = "massFlow.reference", unit = "kg/s", min = 0.0)]
        mass_flow_reference_kg_s: f64 = 0.5,
        /// Coolant (bulk mean) temperature at the calibration point
        #[parameter(name = "temperature.reference", unit = "K", display_unit = "degC", min = 0.0)]
        temperature_reference_k: f64 = 333.15,
        /// Coolant pressure drop at the calibration point
        #[parameter(name = "pressureDrop.reference", unit = "Pa", display_unit = "kPa", min = 0.0)]
        pressure_drop_reference_pa: f64 = 30000.0,
        /// Coolant dynamic viscosity over temperature (JSON: temperature K, viscosity Pa.s; relative names are in the FMU's resources/)
        #[parameter(name = "viscosityFile")]
        viscosity_file: String = DEFAULT_VISCOSITY_FILE,
        /// Largest internal RK4 step
        #[parameter(name = "integrator.maxStep", unit = "s", min = 1e-9)]
        max_step_s: f64 = 1.0,

        /// Temperature of the solid (the lumped mass, taken as the wall temperature)
        #[output(name = "solid.temperature", unit = "K", display_unit = "degC")]
        #[depends(solid_energy_j)]
        solid_temperature_k: f64 = 0.0,
        /// Temperature of the coolant leaving the exchanger
        #[output(name = "coolant.outletTemperature", unit = "K", display_unit = "degC")]
        #[depends(coolant_inlet_temperature_k, coolant_mass_flow_kg_s, solid_energy_j)]
        coolant_outlet_temperature_k: f64 = 0.0,
        /// Pressure drop of the coolant through the exchanger
        #[output(name = "coolant.pressureDrop", unit = "Pa", display_unit = "kPa")]
        #[depends(coolant_inlet_temperature_k, coolant_mass_flow_kg_s, solid_energy_j)]
        coolant_pressure_drop_pa: f64 = 0.0,
        /// Heat flow from the solid to the coolant
        #[output(name = "heat.toCoolant", unit = "W", display_unit = "kW")]
        #[depends(coolant_inlet_temperature_k, coolant_mass_flow_kg_s, solid_energy_j)]
        heat_to_coolant_w: f64 = 0.0,
        /// Convective heat transfer coefficient times area at the present flow and viscosity
        #[output(name = "hA", unit = "W/K")]
        #[depends(coolant_inlet_temperature_k, coolant_mass_flow_kg_s, solid_energy_j)]
        ha_w_k: f64 = 0.0,
        /// Coolant viscosity at its bulk mean temperature
        #[output(name = "coolant.viscosity", unit = "Pa.s")]
        #[depends(coolant_inlet_temperature_k, coolant_mass_flow_kg_s, solid_energy_j)]
        coolant_viscosity_pa_s: f64 = 0.0,

        /// Energy of the solid, solid.heatCapacity * solid.temperature (the continuous state)
        #[local(name = "solid.energy", unit = "J", display_unit = "MJ")]
        solid_energy_j: f64 = 0.0,
        /// Net heat flow into the solid
        #[local(name = "der(solid.energy)", unit = "W", derivative_of = "solid.energy")]
        der_solid_energy_w: f64 = 0.0,
    }
}

impl SolidLiquidHx {
    /// The convection at the present state and inputs.
    #[inline]
    fn convection(&self, viscosity: &CoolantViscosity) -> Convection {
        let inlet_k = self.coolant_inlet_temperature_k;
        let solid_k = self.solid_energy_j / self.solid_heat_capacity_j_k;
        // Reverse flow is refused at the step (discrete_update); here it counts as no flow.
        let flow_kg_s = self.coolant_mass_flow_kg_s.max(0.0);
        if flow_kg_s <= 0.0 {
            // The limit of a vanishing flow (EQ_EFFECTIVENESS): stagnant coolant at the wall, nothing removed.
            return Convection {
                ha_w_k: 0.0,
                effectiveness: 1.0,
                heat_to_coolant_w: 0.0,
                outlet_temperature_k: solid_k,
                pressure_drop_pa: 0.0,
                viscosity_pa_s: viscosity.at(solid_k),
            };
        }
        let capacity_rate_w_k = flow_kg_s * self.coolant_specific_heat_j_kg_k;
        let flow_ratio = flow_kg_s / self.mass_flow_reference_kg_s;
        let viscosity_reference_pa_s = viscosity.at(self.temperature_reference_k);
        // Properties at the bulk mean temperature: first at the inlet, then once corrected.
        let mut mean_k = inlet_k;
        let mut c = Convection {
            ha_w_k: 0.0,
            effectiveness: 0.0,
            heat_to_coolant_w: 0.0,
            outlet_temperature_k: inlet_k,
            pressure_drop_pa: 0.0,
            viscosity_pa_s: 0.0,
        };
        for _ in 0..2 {
            let mu_pa_s = viscosity.at(mean_k);
            let viscosity_ratio = mu_pa_s / viscosity_reference_pa_s;
            // Dittus-Boelter scaling, Incropera eq. 8.60: h ~ m^0.8 mu^-0.4.
            let ha_w_k = self.ha_reference_w_k * flow_ratio.powf(0.8) * viscosity_ratio.powf(-0.4);
            // Isothermal wall, Incropera eq. 8.42b.
            let effectiveness = -(-ha_w_k / capacity_rate_w_k).exp_m1();
            let outlet_k = inlet_k + effectiveness * (solid_k - inlet_k);
            c = Convection {
                ha_w_k,
                effectiveness,
                heat_to_coolant_w: effectiveness * capacity_rate_w_k * (solid_k - inlet_k),
                outlet_temperature_k: outlet_k,
                // Blasius and Darcy-Weisbach, Incropera eqs. 8.20b, 8.22a: dp ~ m^1.75 mu^0.25.
                pressure_drop_pa: self.pressure_drop_reference_pa * flow_ratio.powf(1.75) * viscosity_ratio.powf(0.25),
                viscosity_pa_s: mu_pa_s,
            };
            mean_k = 0.5 * (inlet_k + outlet_k);
        }
        c
    }
}

impl Block for SolidLiquidHx {
    const IDENTIFIER: &'static str = "SolidLiquidHx";
    const DESCRIPTION: &'static str = "Solid to liquid heat exchanger: lumped solid with heat in, forced turbulent coolant scaled from a calibration point";
    const DOCUMENTATION: Documentation = Documentation {
        impact_name: "Solid to Liquid Heat Exchanger",
        purpose: "The temperature dynamics of a homogeneous thermal mass (a machine, a power module, or a sump \
            with a cooling coil) with active liquid cooling, as one segment of a coolant loop. The heat put into \
            the solid (heat, e.g. a machine's power.loss) heats its single lumped mass; the forced coolant takes \
            heat from it as from an isothermal wall at the solid's temperature. The convection is calibrated at a \
            known operating point (hA.reference at massFlow.reference and temperature.reference) and scaled with \
            the flow and the coolant's temperature-dependent viscosity (a table in resources/) by the \
            Dittus-Boelter correlation; the pressure drop in the coolant line is scaled from its calibration value \
            likewise. Wire coolant.outletTemperature on to the next block of the loop (Radiator, InsulatedSump). \
            Zero coolant flow is a defined limit (no heat removed), never a division by zero.",
        equations: &[EQ_SOLID, EQ_DITTUS_BOELTER, EQ_EFFECTIVENESS, EQ_PRESSURE],
        default_data: "NOTIONAL traction motor of the ~20 t vehicle on its water-cooled jacket (made up for this \
            project): 75 kJ/K (about 150 kg at 500 J/(kg.K)), calibrated at hA = 1.5 kW/K with 0.5 kg/s (30 l/min) \
            of water at 60 degC and a 30 kPa pressure drop; 5 kW of losses in. Coolant water, 4180 J/(kg.K); \
            viscosity_water.json from the correlation mu = 2.414e-5 Pa.s * 10^(247.8 K / (T - 140 K)) \
            (Al-Shemmeri, Engineering Fluid Mechanics, 2012), 0 to 120 degC. At the defaults the solid settles \
            4.7 K above the coolant inlet, with a time constant of about 70 s.",
        limitations: "One lumped temperature (no hot spots; valid when conduction in the solid is much faster \
            than convection to the coolant, as the IMPACT summary says); turbulent flow throughout (Dittus-Boelter holds for \
            Re > 10 000; at low flow the real h levels off at its laminar value, while this model lets it go to \
            zero with the flow); constant specific heats; viscosity from the table, clamped at its ends; no \
            thermal mass of the coolant in the exchanger; one flow direction (a negative flow is an error). RK4 \
            needs integrator.maxStep * hA / solid.heatCapacity <= 2: checked at the start and at every step.",
    };
    const DEFAULT_EXPERIMENT: DefaultExperiment =
        DefaultExperiment { start_time: 0.0, stop_time: 600.0, step_size: 1.0 };
    const RESOURCES: &'static [Resource] = &[VISCOSITY_RESOURCE];

    type Tables = CoolantViscosity;

    fn load_tables(&self, resources: &Resources<'_>) -> Result<CoolantViscosity, BlockError> {
        CoolantViscosity::load(resources, &self.viscosity_file)
    }

    fn validate(&self, _: &CoolantViscosity) -> Result<(), BlockError> {
        for (name, value, reason) in [
            ("solid.heatCapacity", self.solid_heat_capacity_j_k, "the solid's heat capacity is > 0"),
            ("coolant.specificHeat", self.coolant_specific_heat_j_kg_k, "a specific heat is > 0"),
            ("massFlow.reference", self.mass_flow_reference_kg_s, "the calibration flow is > 0"),
            ("temperature.reference", self.temperature_reference_k, "an absolute temperature (K) is > 0"),
        ] {
            if value <= 0.0 {
                return Err(BlockError::InvalidParameter { name, value, reason });
            }
        }
        if self.max_step_s * self.ha_reference_w_k / self.solid_heat_capacity_j_k > RK4_STABILITY_LIMIT {
            return Err(BlockError::InvalidParameter {
                name: "integrator.maxStep",
                value: self.max_step_s,
                reason: "too large for this heat capacity at the calibration flow (RK4 needs maxStep * hA.reference \
                         / solid.heatCapacity <= 2); lower it or raise solid.heatCapacity",
            });
        }
        Ok(())
    }

    fn initialize(&mut self, viscosity: &CoolantViscosity) {
        self.solid_energy_j = self.solid_heat_capacity_j_k * self.solid_temperature_initial_k;
        self.derivatives(0.0, viscosity);
    }

    fn discrete_update(&mut self, _time: f64, viscosity: &CoolantViscosity, _: &mut dyn Log) -> Result<(), BlockError> {
        check_flow("coolant.massFlow", self.coolant_mass_flow_kg_s)?;
        check_temperature("coolant.inletTemperature", self.coolant_inlet_temperature_k)?;
        let ha_w_k = self.convection(viscosity).ha_w_k;
        if self.max_step_s * ha_w_k / self.solid_heat_capacity_j_k > RK4_STABILITY_LIMIT {
            return Err(BlockError::Physics {
                variable: "coolant.massFlow",
                value: self.coolant_mass_flow_kg_s,
                reason: "gives a convection too fast for integrator.maxStep (RK4 needs maxStep * hA / \
                         solid.heatCapacity <= 2); lower integrator.maxStep",
            });
        }
        Ok(())
    }

    fn derivatives(&mut self, _time: f64, viscosity: &CoolantViscosity) {
        // Lumped capacitance: dE/dt = heat in - heat to the coolant.
        self.der_solid_energy_w = self.heat_w - self.convection(viscosity).heat_to_coolant_w;
    }

    fn outputs(&mut self, _time: f64, viscosity: &CoolantViscosity) {
        let c = self.convection(viscosity);
        self.solid_temperature_k = self.solid_energy_j / self.solid_heat_capacity_j_k;
        self.coolant_outlet_temperature_k = c.outlet_temperature_k;
        self.coolant_pressure_drop_pa = c.pressure_drop_pa;
        self.heat_to_coolant_w = c.heat_to_coolant_w;
        self.ha_w_k = c.ha_w_k;
        self.coolant_viscosity_pa_s = c.viscosity_pa_s;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{Harness, Value, assert_close, temp_file};

    type X = Harness<SolidLiquidHx>;

    fn flat_viscosity() -> std::path::PathBuf {
        temp_file("hx_flat_mu.json", r#"{"temperature": [250, 400], "viscosity": [0.001, 0.001]}"#)
    }

    #[test]
    fn at_steady_state_all_the_heat_goes_to_the_coolant() {
        let mut x = X::init(&[]);
        x.run_to(5000.0, 1.0);
        assert_close(x.get("heat.toCoolant"), 5000.0, 1e-12);
        let rise = x.get("coolant.outletTemperature") - 333.15;
        assert_close(0.5 * 4180.0 * rise, x.get("heat.toCoolant"), 1e-9);
        assert!((x.get("solid.temperature") - 333.15 - 4.7).abs() < 0.1, "{}", x.get("solid.temperature"));
    }

    #[test]
    fn with_a_constant_viscosity_the_solid_follows_the_exponential_closed_form() {
        let mu = flat_viscosity();
        let (cs, ha, m, cp, q, tin, t0) = (20000.0, 900.0, 0.3, 4180.0, 4000.0, 320.0, 300.0);
        let mut x = X::init_with(&[
            ("viscosityFile", Value::String(mu.to_str().unwrap())),
            ("solid.heatCapacity", Value::Real(cs)),
            ("hA.reference", Value::Real(ha)),
            ("massFlow.reference", Value::Real(m)),
            ("coolant.massFlow", Value::Real(m)),
            ("heat", Value::Real(q)),
            ("coolant.inletTemperature", Value::Real(tin)),
            ("solid.temperatureInitial", Value::Real(t0)),
            ("integrator.maxStep", Value::Real(0.1)),
        ]);
        assert_eq!(x.get("hA"), ha);
        let k = (1.0 - (-ha / (m * cp)).exp()) * m * cp;
        let t_inf = tin + q / k;
        for t in [10.0, 50.0, 200.0] {
            x.run_to(t, 0.5);
            assert_close(x.get("solid.temperature"), t_inf + (t0 - t_inf) * (-k * t / cs).exp(), 1e-10);
        }
        // Twice the flow: hA by 2^0.8, pressure drop by 2^1.75 (constant viscosity).
        x.set("coolant.massFlow", 2.0 * m);
        assert_close(x.get("hA"), ha * 2f64.powf(0.8), 1e-14);
        assert_close(x.get("coolant.pressureDrop"), 30000.0 * 2f64.powf(1.75), 1e-14);
    }

    #[test]
    fn zero_flow_removes_no_heat_and_the_solid_heats_at_heat_over_capacity() {
        let mut x = X::init(&[("coolant.massFlow", 0.0)]);
        assert_eq!((x.get("heat.toCoolant"), x.get("coolant.pressureDrop"), x.get("hA")), (0.0, 0.0, 0.0));
        assert_eq!(x.get("coolant.outletTemperature"), 333.15);
        x.run_to(10.0, 1.0);
        assert_close(x.get("solid.temperature"), 333.15 + 5000.0 * 10.0 / 75000.0, 1e-12);
        assert_eq!(x.get("coolant.outletTemperature"), x.get("solid.temperature"));
    }

    #[test]
    fn colder_coolant_is_more_viscous_so_convection_falls_and_pressure_drop_rises() {
        let mut x = X::init(&[]);
        let (ha_warm, dp_warm) = (x.get("hA"), x.get("coolant.pressureDrop"));
        x.set("coolant.inletTemperature", 283.15);
        assert!(x.get("hA") < ha_warm && x.get("coolant.pressureDrop") > dp_warm);
        assert!(x.get("coolant.viscosity") > 1.2 * 0.0004631, "{}", x.get("coolant.viscosity"));
    }

    #[test]
    fn bad_parameters_and_files_are_refused_by_name() {
        assert!(X::init_err(&[("solid.heatCapacity", 0.0)]).contains("\"solid.heatCapacity\" = 0 is invalid"));
        assert!(X::init_err(&[("integrator.maxStep", 200.0)]).contains("integrator.maxStep"));
        let bad = temp_file("hx_bad_mu.json", r#"{"temperature": [300, 350], "viscosity": [0.001, -1]}"#);
        let e = X::init_err_with(&[("viscosityFile", Value::String(bad.to_str().unwrap()))]);
        assert!(e.contains("hx_bad_mu.json") && e.contains("\"viscosity[1]\" = -1 Pa.s"), "{e}");
        let bad = temp_file("hx_order_mu.json", r#"{"temperature": [300, 290], "viscosity": [0.001, 0.002]}"#);
        let e = X::init_err_with(&[("viscosityFile", Value::String(bad.to_str().unwrap()))]);
        assert!(e.contains("\"temperature\" is not strictly increasing"), "{e}");
        let mut x = X::init(&[]);
        x.set("coolant.massFlow", 400.0);
        assert!(x.step_err(1.0).contains("too fast for integrator.maxStep"));
    }
}
