//! Rotor Flux Orientation Torque Vector Controller, induction machine
//! (IMPACT Toolbox v3.00 summary, section 3): constant rotor flux (vector
//! current control) on the d axis of the synchronous frame; from the
//! commanded torque and the measured shaft speed, the dq voltage commands
//! and the frequency omegaE for InductionDq through the Controlled
//! Converter. Feed-forward: in steady state there are no electrical
//! dynamics to control. Equations in [`crate::induction`].

use fmu_runtime::block_variables;
use fmu_runtime::{Block, BlockError, DefaultExperiment, Documentation};

use crate::induction;

block_variables! {
    /// Rotor flux orientation: the dq voltages and frequency that give an induction machine the commanded torque.
    pub struct ImRfoTorque {
        use crate::induction::control::torque_command;  // torque.command, shaft.speed
        use crate::induction::im_constants;  // InductionDq's constants, same names and defaults
        use crate::induction::control::rotor_flux;  // rotorFlux
        use crate::induction::control::controller_outputs { depends: (torque_command_n_m, shaft_speed_rad_s) };
    }
}

impl Block for ImRfoTorque {
    const IDENTIFIER: &'static str = "ImRfoTorque";
    const DESCRIPTION: &'static str = "Rotor flux orientation torque vector controller for the induction machine: \
        constant rotor flux, the dq voltage and frequency commands of the commanded torque";
    const DOCUMENTATION: Documentation = Documentation {
        impact_name: "Rotor Flux Orientation Torque Vector Controller (Induction Machine)",
        purpose: "A feed-forward torque controller for InductionDq through the Controlled Converter: the rotor flux is \
            held at rotorFlux on the d axis of the synchronous frame (lambda_qr = 0, constant rotor flux or vector \
            current control), so the d-axis stator current magnetizes and the q-axis current gives the torque, as the \
            armature current of a DC machine. From the commanded torque and the measured shaft speed the block gives \
            the stator currents, the slip frequency and thus the frame's frequency omegaE, and the dq voltage \
            commands that drive those currents in the machine's steady-state equations. With its defaults it drives \
            InductionDq with its defaults exactly: the machine's torque is the command (until the converter's voltage \
            limit saturates it).",
        equations: &[induction::EQ_FRAME, induction::control::EQ_RFO, induction::EQ_VOLTAGES, induction::EQ_TORQUE],
        default_data: induction::DERIVATION,
        limitations: "Steady state, linear magnetics; the machine's constants must be those of the machine driven (the \
            defaults are). No current or voltage limit in the controller: above the speed where the commanded \
            voltage exceeds what the bus allows, the Controlled Converter scales it down (its `saturated` output) \
            and the torque falls short. Constant rotor flux: no flux weakening above base speed (lower rotorFlux \
            for higher speeds).",
    };
    const DEFAULT_EXPERIMENT: DefaultExperiment = crate::DEFAULT_EXPERIMENT;

    fmu_runtime::no_tables!();

    fn validate(&self, _: &()) -> Result<(), BlockError> {
        self.check_im()?;
        induction::control::check_rotor_flux(self.rotor_flux_wb)
    }

    fn outputs(&mut self, _time: f64, _: &()) {
        let m = self.im();
        let point = m.rfo(self.torque_command_n_m, self.rotor_flux_wb, m.electrical_speed(self.shaft_speed_rad_s));
        self.set_commands(&point);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::induction::chain::{
        Random, assert_torque_command_given, assert_torque_given_with, drive_induction, real,
    };
    use crate::testing::{Harness, Value};
    use std::f64::consts::PI;

    type B = Harness<ImRfoTorque>;

    #[test]
    fn the_chain_gives_the_commanded_torque_at_the_rotor_flux() {
        for (t, w) in [(477.5, 314.16), (-477.5, 314.16), (200.0, 0.0), (50.0, 150.0), (-300.0, -200.0), (0.0, 100.0)] {
            let (mut c, d) = assert_torque_command_given::<ImRfoTorque>(t, w);
            assert!((d.ids_a - c.get("ids.command")).abs() < 1e-9 * d.ids_a.abs().max(1.0));
            // The rotor flux is rotorFlux, on the d axis.
            let (lm, lr) = (
                induction::MAGNETIZING_INDUCTANCE_H,
                induction::MAGNETIZING_INDUCTANCE_H + induction::ROTOR_LEAKAGE_INDUCTANCE_H,
            );
            assert!((lr * d.idr_a + lm * d.ids_a - induction::ROTOR_FLUX_WB).abs() < 1e-12);
            assert!((lr * d.iqr_a + lm * d.iqs_a).abs() < 1e-12);
        }
    }

    #[test]
    fn random_constants_and_flux_drive_their_machine_exactly() {
        let mut rng = Random(0x2545_f491_4f6c_dd1d);
        for _ in 0..100 {
            let constants = rng.constants();
            let (flux, t, w) = (0.1 + 0.5 * rng.next(), 400.0 * (rng.next() - 0.5), 500.0 * (rng.next() - 0.3));
            let mut values = constants.to_vec();
            values.extend([
                ("rotorFlux", Value::Real(flux)),
                ("torque.command", Value::Real(t)),
                ("shaft.speed", Value::Real(w)),
            ]);
            let (mut c, d) = assert_torque_given_with::<ImRfoTorque>(&values, &constants, t, w);
            // Closed form: ids = flux / Lm, iqs = T / (3/2 P/2 Lm/Lr flux), idr = 0.
            let (poles, lm) = (real(&constants, "poles"), real(&constants, "magnetizingInductance"));
            let lr = lm + real(&constants, "rotorLeakageInductance");
            assert!((c.get("ids.command") - flux / lm).abs() < 1e-12 * flux / lm);
            let iqs = t / (1.5 * poles / 2.0 * lm / lr * flux);
            assert!((c.get("iqs.command") - iqs).abs() < 1e-12 * iqs.abs().max(1.0));
            assert!((d.iqs_a - iqs).abs() < 1e-9 * iqs.abs().max(1.0) && d.idr_a.abs() < 1e-9 * iqs.abs().max(1.0));
            let slip_frequency = real(&constants, "rotorResistance") * lm * iqs / (lr * flux);
            assert!((c.get("omegaE") - poles / 2.0 * w - slip_frequency).abs() < 1e-9 * (1.0 + slip_frequency.abs()));
        }
    }

    #[test]
    fn beyond_the_voltage_limit_the_converter_saturates_and_nothing_is_nan() {
        // Rated torque at 9000 rpm at the rated flux needs far more than 329 V.
        let w = 9000.0 * PI / 30.0;
        let mut c = B::init(&[("torque.command", 477.5), ("shaft.speed", w)]);
        let d = drive_induction(&mut c, w, 600.0);
        assert!(d.saturated && d.torque_n_m.is_finite() && d.torque_n_m < 477.5, "{d:?}");
        let v_limit =
            loads::electrical::converter::voltage_limit_v(loads::electrical::converter::MODULATION_MAX, 600.0);
        assert!((d.voltage_v - v_limit).abs() < 1e-9 * v_limit, "{d:?}");
        let mut c = B::init(&[("torque.command", 1e12), ("shaft.speed", 1e4)]);
        for name in ["vqs.command", "vds.command", "omegaE", "iqs.command", "ids.command"] {
            assert!(c.get(name).is_finite(), "{name}");
        }
    }

    #[test]
    fn bad_parameters_are_refused_with_their_names() {
        let e = B::init_err_with(&[("rotorFlux", Value::Real(0.0))]);
        assert!(e.contains("\"rotorFlux\" = 0") && e.contains("> 0"), "{e}");
        let e = B::init_err_with(&[("magnetizingInductance", Value::Real(0.0))]);
        assert!(e.contains("\"magnetizingInductance\" = 0"), "{e}");
        let e = B::init_err_with(&[("poles", Value::Integer(5))]);
        assert!(e.contains("\"poles\" = 5"), "{e}");
    }
}
