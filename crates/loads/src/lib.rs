//! IMPACT Loads and Couplings library (IMPACT summary section 7). Physics only; the
//! FMI binary is `loads-fmu`.
//!
//! - [`mechanical`]: couplings (speed reducer, torque converter, automatic
//!   transmission) and mechanical loads (bearings, windage, active
//!   suspension, flywheels);
//! - [`electrical`]: power-electronic couplings between the DC bus and
//!   machines or other buses (controlled converter, DC-DC and AC-AC
//!   converters, the three-phase diode rectifier, PWM and line-commutated
//!   inverters) and electrical loads (DC and AC dump resistors, filter
//!   capacitor).

#![forbid(unsafe_code)]

pub mod efficiency;
pub mod electrical;
pub mod mechanical;

#[cfg(test)]
mod testing;

use fmu_runtime::{BlockEntry, entry};

use mechanical::{
    active_suspension, automatic_transmission, flywheel, flywheel_mag_bearing, flywheel_mag_bearing_reset,
    flywheel_reset, magnetic_bearing, roller_bearing, speed_reducer, torque_converter, windage,
};

/// Every block of the library, one line each.
pub const BLOCKS: &[BlockEntry] = &[
    // Mechanical couplings and loads (IMPACT summary section 7).
    entry::<speed_reducer::SpeedReducer>(),
    entry::<torque_converter::TorqueConverter>(),
    entry::<automatic_transmission::AutomaticTransmission>(),
    entry::<roller_bearing::RollerBearing>(),
    entry::<magnetic_bearing::MagneticBearing>(),
    entry::<windage::Windage>(),
    entry::<active_suspension::ActiveSuspension>(),
    entry::<flywheel::Flywheel>(),
    entry::<flywheel_reset::FlywheelReset>(),
    entry::<flywheel_mag_bearing::FlywheelMagBearing>(),
    entry::<flywheel_mag_bearing_reset::FlywheelMagBearingReset>(),
    // Electrical couplings (IMPACT summary section 7).
    entry::<electrical::controlled_converter::ControlledConverter>(),
    entry::<electrical::dc_dc_converter::DcDcConverter>(),
    entry::<electrical::ac_ac_converter::AcAcConverter>(),
    entry::<electrical::diode_rectifier_3ph::DiodeRectifier3Ph>(),
    entry::<electrical::pwm_inverter::PwmInverter>(),
    entry::<electrical::line_commutated_inverter::LineCommutatedInverter>(),
    // Electrical loads (IMPACT summary section 7).
    entry::<electrical::dc_dump_resistor::DcDumpResistor>(),
    entry::<electrical::ac_dump_resistor::AcDumpResistor>(),
    entry::<electrical::filter_capacitor::FilterCapacitor>(),
];
