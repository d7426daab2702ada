//! Liquid to Gas Heat Exchanger: Radiator (IMPACT Toolbox v3.00 summary,
//! section 6): a cross-flow radiator with a single coolant loop, cooled by
//! forced air; the coolant's loss is the air's gain. The air (and coolant)
//! mass flows are passed on, so radiators stack: one's air outlet feeds the
//! next one's air inlet.

use fmu_runtime::block_variables;
use fmu_runtime::{Block, BlockError, DefaultExperiment, Documentation, Equation, Log};

/// Below this capacity-rate ratio the Cr -> 0 limit of Incropera eq. 11.35a
/// is used: the both-unmixed correlation divides by Cr.
const CAPACITY_RATIO_MIN: f64 = 1e-12;

/// Effectiveness of a single-pass cross-flow exchanger with both fluids
/// unmixed (Incropera, Fundamentals of Heat and Mass Transfer, 6th ed.,
/// table 11.3, eq. 11.32):
/// ε = 1 − exp[(1/Cr) NTU^0.22 (exp(−Cr NTU^0.78) − 1)];
/// for Cr → 0 every exchanger has ε = 1 − exp(−NTU) (eq. 11.35a).
/// `ntu` may be infinite (a vanishing Cmin): ε = 1.
#[inline]
pub fn cross_flow_unmixed_effectiveness(ntu: f64, capacity_ratio: f64) -> f64 {
    if capacity_ratio < CAPACITY_RATIO_MIN {
        return -(-ntu).exp_m1();
    }
    // exp_m1 keeps the bracket accurate for small Cr NTU^0.78.
    let exponent = ntu.powf(0.22) / capacity_ratio * (-capacity_ratio * ntu.powf(0.78)).exp_m1();
    -exponent.exp_m1()
}

/// The radiator's heat transfer at one operating point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CrossFlow {
    /// Heat from coolant to air (W), negative when the air is the hotter.
    pub heat_w: f64,
    pub coolant_outlet_k: f64,
    pub air_outlet_k: f64,
    pub effectiveness: f64,
}

/// ε-NTU of a cross-flow radiator (Incropera section 11.4): C = ṁ cp of
/// each stream, q = ε Cmin (T_coolant,in − T_air,in), each outlet from its
/// own stream's balance, written as fractions of the inlet difference so
/// that no flow divides anything: the Cmin stream changes by ε ΔT_in, the
/// Cmax stream by ε Cr ΔT_in. A stream with zero flow has the limit of a
/// vanishing Cmin: NTU → ∞, ε → 1, q → 0, and it leaves at the other
/// stream's inlet temperature; with both flows zero nothing is exchanged and
/// each outlet is its inlet.
#[inline]
pub fn cross_flow(
    ha_w_k: f64,
    coolant_capacity_w_k: f64,
    air_capacity_w_k: f64,
    coolant_inlet_k: f64,
    air_inlet_k: f64,
) -> CrossFlow {
    let c_min = coolant_capacity_w_k.min(air_capacity_w_k);
    let c_max = coolant_capacity_w_k.max(air_capacity_w_k);
    let inlet_difference_k = coolant_inlet_k - air_inlet_k;
    if c_max <= 0.0 || ha_w_k <= 0.0 {
        return CrossFlow {
            heat_w: 0.0,
            coolant_outlet_k: coolant_inlet_k,
            air_outlet_k: air_inlet_k,
            effectiveness: 0.0,
        };
    }
    let capacity_ratio = c_min / c_max;
    let effectiveness =
        if c_min > 0.0 { cross_flow_unmixed_effectiveness(ha_w_k / c_min, capacity_ratio) } else { 1.0 };
    let min_stream_change_k = effectiveness * inlet_difference_k;
    let max_stream_change_k = effectiveness * capacity_ratio * inlet_difference_k;
    let (coolant_change_k, air_change_k) = if coolant_capacity_w_k <= air_capacity_w_k {
        (min_stream_change_k, max_stream_change_k)
    } else {
        (max_stream_change_k, min_stream_change_k)
    };
    CrossFlow {
        heat_w: effectiveness * c_min * inlet_difference_k,
        coolant_outlet_k: coolant_inlet_k - coolant_change_k,
        air_outlet_k: air_inlet_k + air_change_k,
        effectiveness,
    }
}

const EQ_CAPACITY: Equation = Equation {
    text: "C_coolant = coolant.massFlow * coolant.specificHeat, C_air = air.massFlow * air.specificHeat; \
           Cmin, Cmax their smaller and larger, Cr = Cmin / Cmax, NTU = hA / Cmin",
    source: "Incropera, DeWitt, Bergman, Lavine, Fundamentals of Heat and Mass Transfer, 6th ed., section 11.4 \
             (eqs. 11.21, 11.24)",
};
const EQ_EFFECTIVENESS: Equation = Equation {
    text: "effectiveness = 1 - exp[(1/Cr) NTU^0.22 (exp(-Cr NTU^0.78) - 1)] (cross flow, single pass, both \
           fluids unmixed); 1 - exp(-NTU) for Cr -> 0",
    source: "Incropera, 6th ed., table 11.3, eq. 11.32 (and eq. 11.35a for Cr = 0)",
};
const EQ_HEAT: Equation = Equation {
    text: "heat = effectiveness * Cmin * (coolant.inletTemperature - air.inletTemperature); \
           coolant.outletTemperature = T_c,in - heat / C_coolant; air.outletTemperature = T_a,in + heat / C_air \
           (the coolant's loss is the air's gain); zero flow of one stream: NTU -> infinity, heat = 0, its outlet at \
           the other stream's inlet temperature; mass flows passed on unchanged",
    source: "Incropera, 6th ed., eqs. 11.18, 11.19 (the energy balance of each stream); the zero-flow values are \
             the limit of these equations as the flow goes to zero",
};

block_variables! {
    /// A cross-flow radiator: coolant cooled by forced air, epsilon-NTU.
    pub struct Radiator {
        /// Temperature of the coolant entering the radiator
        #[input(name = "coolant.inletTemperature", unit = "K", display_unit = "degC", min = 0.0)]
        coolant_inlet_temperature_k: f64 = 368.15,
        /// Coolant mass flow through the radiator (>= 0)
        #[input(name = "coolant.massFlow", unit = "kg/s", min = 0.0)]
        coolant_mass_flow_kg_s: f64 = 3.0,
        /// Temperature of the air entering the radiator (ambient, or the air outlet of an upstream radiator)
        #[input(name = "air.inletTemperature", unit = "K", display_unit = "degC", min = 0.0)]
        air_inlet_temperature_k: f64 = 308.15,
        /// Air mass flow through the radiator (>= 0; the fan's or the upstream radiator's)
        #[input(name = "air.massFlow", unit = "kg/s", min = 0.0)]
        air_mass_flow_kg_s: f64 = 8.0,

        /// Heat transfer coefficient times area between radiator and air (from tests)
        #[parameter(name = "hA", unit = "W/K", min = 0.0)]
        ha_w_k: f64 = 6000.0,
        /// Specific heat of the coolant (constant)
        #[parameter(name = "coolant.specificHeat", unit = "J/(kg.K)", min = 0.0)]
        coolant_specific_heat_j_kg_k: f64 = 4180.0,
        /// Specific heat of the air (constant)
        #[parameter(name = "air.specificHeat", unit = "J/(kg.K)", min = 0.0)]
        air_specific_heat_j_kg_k: f64 = 1007.0,

        /// Temperature of the coolant leaving the radiator
        #[output(name = "coolant.outletTemperature", unit = "K", display_unit = "degC")]
        #[depends(coolant_inlet_temperature_k, coolant_mass_flow_kg_s, air_inlet_temperature_k, air_mass_flow_kg_s)]
        coolant_outlet_temperature_k: f64 = 0.0,
        /// Temperature of the air leaving the radiator (to the next radiator's air inlet)
        #[output(name = "air.outletTemperature", unit = "K", display_unit = "degC")]
        #[depends(coolant_inlet_temperature_k, coolant_mass_flow_kg_s, air_inlet_temperature_k, air_mass_flow_kg_s)]
        air_outlet_temperature_k: f64 = 0.0,
        /// Heat from the coolant to the air (negative when the air is the hotter)
        #[output(name = "heat", unit = "W", display_unit = "kW")]
        #[depends(coolant_inlet_temperature_k, coolant_mass_flow_kg_s, air_inlet_temperature_k, air_mass_flow_kg_s)]
        heat_w: f64 = 0.0,
        /// Coolant mass flow leaving the radiator (the inlet flow, passed on)
        #[output(name = "coolant.massFlowOut", unit = "kg/s")]
        #[depends(coolant_mass_flow_kg_s)]
        coolant_mass_flow_out_kg_s: f64 = 0.0,
        /// Air mass flow leaving the radiator (the inlet flow, passed on to the next radiator)
        #[output(name = "air.massFlowOut", unit = "kg/s")]
        #[depends(air_mass_flow_kg_s)]
        air_mass_flow_out_kg_s: f64 = 0.0,
        /// Heat-exchanger effectiveness, heat / (Cmin (T_coolant,in - T_air,in))
        #[output(name = "effectiveness", unit = "1")]
        #[depends(coolant_mass_flow_kg_s, air_mass_flow_kg_s)]
        effectiveness: f64 = 0.0,
    }
}

impl Radiator {
    #[inline]
    fn evaluate(&mut self) {
        // Reverse flows are refused at the step (discrete_update); here they count as no flow.
        let coolant_capacity_w_k = self.coolant_mass_flow_kg_s.max(0.0) * self.coolant_specific_heat_j_kg_k;
        let air_capacity_w_k = self.air_mass_flow_kg_s.max(0.0) * self.air_specific_heat_j_kg_k;
        let x = cross_flow(
            self.ha_w_k,
            coolant_capacity_w_k,
            air_capacity_w_k,
            self.coolant_inlet_temperature_k,
            self.air_inlet_temperature_k,
        );
        self.heat_w = x.heat_w;
        self.coolant_outlet_temperature_k = x.coolant_outlet_k;
        self.air_outlet_temperature_k = x.air_outlet_k;
        self.effectiveness = x.effectiveness;
        self.coolant_mass_flow_out_kg_s = self.coolant_mass_flow_kg_s;
        self.air_mass_flow_out_kg_s = self.air_mass_flow_kg_s;
    }
}

/// A mass flow input must not be negative (the model has one flow direction).
pub(crate) fn check_flow(variable: &'static str, value: f64) -> Result<(), BlockError> {
    if value < 0.0 {
        return Err(BlockError::Physics {
            variable,
            value,
            reason: "is negative: the model has one flow direction, inlet to outlet (a mass flow is >= 0)",
        });
    }
    Ok(())
}

/// A temperature input must be absolute (K, > 0).
pub(crate) fn check_temperature(variable: &'static str, value: f64) -> Result<(), BlockError> {
    if value <= 0.0 {
        return Err(BlockError::Physics {
            variable,
            value,
            reason: "is not an absolute temperature (K, > 0; degC values are not accepted)",
        });
    }
    Ok(())
}

impl Block for Radiator {
    const IDENTIFIER: &'static str = "Radiator";
    const DESCRIPTION: &'static str = "Radiator: cross-flow liquid-to-air heat exchanger (epsilon-NTU), outlet temperatures and heat, flows passed on";
    const DOCUMENTATION: Documentation = Documentation {
        impact_name: "Liquid to Gas Heat Exchanger: Radiator",
        purpose: "A cross-flow radiator with a single coolant loop: heat carried by a forced coolant is given to \
            forced air. The heat transfer between the two is set by hA (the air-side heat transfer coefficient \
            times the radiator's area, from tests), and computed by the effectiveness-NTU method for a single-pass \
            cross-flow exchanger with both fluids unmixed; the coolant's loss equals the air's gain. The coolant \
            and air mass flows are passed on, so radiators stack: wire air.outletTemperature and air.massFlowOut \
            of one to air.inletTemperature and air.massFlow of the next. Zero flow of either stream is a defined \
            limit (no heat exchanged), never a division by zero.",
        equations: &[EQ_CAPACITY, EQ_EFFECTIVENESS, EQ_HEAT],
        default_data: "NOTIONAL main radiator of the ~20 t vehicle's engine and motor cooling loop (made up for \
            this project): hA = 6 kW/K; coolant water, 4180 J/(kg.K), 3 kg/s at 95 degC; air 1007 J/(kg.K), \
            8 kg/s from the fan at 35 degC; at these defaults NTU 0.74, Cr 0.64, effectiveness 0.44 and about 214 kW rejected.",
        limitations: "Steady state (no thermal mass of the core or of the fluids in it); constant specific heats; \
            one hA at every flow (a test-derived constant, as in the IMPACT summary); no pressure drop on either side, so an \
            air pressure is passed on unchanged by wiring it past the block; one flow direction (a negative mass \
            flow is an error).",
    };
    const DEFAULT_EXPERIMENT: DefaultExperiment =
        DefaultExperiment { start_time: 0.0, stop_time: 10.0, step_size: 0.1 };

    fmu_runtime::no_tables!();

    fn validate(&self, _: &()) -> Result<(), BlockError> {
        for (name, value) in [
            ("coolant.specificHeat", self.coolant_specific_heat_j_kg_k),
            ("air.specificHeat", self.air_specific_heat_j_kg_k),
        ] {
            if value <= 0.0 {
                return Err(BlockError::InvalidParameter { name, value, reason: "a specific heat is > 0" });
            }
        }
        Ok(())
    }

    fn discrete_update(&mut self, _time: f64, _: &(), _log: &mut dyn Log) -> Result<(), BlockError> {
        check_flow("coolant.massFlow", self.coolant_mass_flow_kg_s)?;
        check_flow("air.massFlow", self.air_mass_flow_kg_s)?;
        check_temperature("coolant.inletTemperature", self.coolant_inlet_temperature_k)?;
        check_temperature("air.inletTemperature", self.air_inlet_temperature_k)
    }

    fn outputs(&mut self, _time: f64, _: &()) {
        self.evaluate();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{Harness, assert_close};

    type R = Harness<Radiator>;

    #[test]
    fn effectiveness_matches_incropera_and_its_limits() {
        // Eq. 11.32 evaluated independently (Python, math.exp): NTU = 1, Cr = 0.5 and NTU = 2, Cr = 1 (the
        // latter about 0.61 on Incropera's figure 11.18).
        assert_close(cross_flow_unmixed_effectiveness(1.0, 0.5), 0.5447637120146873, 1e-14);
        assert_close(cross_flow_unmixed_effectiveness(2.0, 1.0), 0.6154071254393365, 1e-14);
        // Cr -> 0 tends to 1 - exp(-NTU), continuously across the switch.
        let ntu = 1.3;
        assert_close(cross_flow_unmixed_effectiveness(ntu, 1e-9), 1.0 - (-ntu).exp(), 1e-8);
        assert_eq!(cross_flow_unmixed_effectiveness(ntu, 0.0), 1.0 - (-ntu).exp());
        assert_eq!(cross_flow_unmixed_effectiveness(f64::INFINITY, 0.7), 1.0);
        assert_eq!(cross_flow_unmixed_effectiveness(0.0, 0.7), 0.0);
    }

    #[test]
    fn the_defaults_reject_the_documented_heat() {
        let mut r = R::init(&[]);
        assert!((r.get("effectiveness") - 0.4419).abs() < 1e-4, "{}", r.get("effectiveness"));
        assert!((r.get("heat") - 213_615.0).abs() < 1.0, "{}", r.get("heat"));
    }

    #[test]
    fn the_coolant_loss_is_the_air_gain() {
        let mut r = R::init(&[]);
        for (mc, ma, tc, ta) in [(3.0, 8.0, 368.15, 308.15), (0.5, 12.0, 350.0, 290.0), (6.0, 1.0, 330.0, 340.0)] {
            r.set("coolant.massFlow", mc);
            r.set("air.massFlow", ma);
            r.set("coolant.inletTemperature", tc);
            r.set("air.inletTemperature", ta);
            r.step(0.1);
            let q = r.get("heat");
            assert_close(mc * 4180.0 * (tc - r.get("coolant.outletTemperature")), q, 1e-12);
            assert_close(ma * 1007.0 * (r.get("air.outletTemperature") - ta), q, 1e-12);
            assert_eq!((r.get("coolant.massFlowOut"), r.get("air.massFlowOut")), (mc, ma));
        }
    }

    #[test]
    fn zero_flow_is_the_limit_of_a_vanishing_flow() {
        let mut r = R::init(&[("coolant.massFlow", 0.0)]);
        assert_eq!(r.get("heat"), 0.0);
        assert_eq!(r.get("coolant.outletTemperature"), 308.15, "stagnant coolant takes the air's temperature");
        assert_eq!(r.get("air.outletTemperature"), 308.15);
        // And a small flow is close to it.
        r.set("coolant.massFlow", 1e-9);
        assert!((r.get("coolant.outletTemperature") - 308.15).abs() < 1e-9);
        assert!(r.get("heat").abs() < 1e-3);
        r.set("air.massFlow", 0.0);
        r.set("coolant.massFlow", 0.0);
        assert_eq!(
            (r.get("heat"), r.get("coolant.outletTemperature"), r.get("air.outletTemperature")),
            (0.0, 368.15, 308.15)
        );
        r.step(0.1);
        assert!(r.get("heat") == 0.0);
    }

    #[test]
    fn bad_inputs_and_parameters_are_refused_by_name() {
        let mut r = R::init(&[]);
        r.set("air.massFlow", -1.0);
        assert!(r.step_err(0.1).contains("\"air.massFlow\" = -1: is negative"));
        assert!(R::init_err(&[("hA", -5.0)]).contains("hA"));
        assert!(R::init_err(&[("coolant.specificHeat", 0.0)]).contains("\"coolant.specificHeat\" = 0 is invalid"));
    }
}
