//! The electrical half of the IMPACT Loads and Couplings library (IMPACT summary
//! section 7): power-electronic couplings between the DC bus and machines
//! or other buses (ControlledConverter, DcDcConverter, AcAcConverter), the
//! three-phase rectifier and inverters (DiodeRectifier3Ph, PwmInverter,
//! LineCommutatedInverter) and the electrical loads (DcDumpResistor,
//! AcDumpResistor, FilterCapacitor).
//! One file per block; what several blocks share is written once: in
//! [`converter`] the power balance (also inverted by the machine
//! controllers of the machines library) and the two-bus converters'
//! variable group, in [`three_phase`] the three-phase power and the
//! inverters' load currents and DC side, in [`passive`] the checks of the
//! passive loads.

pub mod ac_ac_converter;
pub mod ac_dump_resistor;
pub mod controlled_converter;
pub mod converter;
pub mod dc_dc_converter;
pub mod dc_dump_resistor;
pub mod diode_rectifier_3ph;
pub mod filter_capacitor;
pub mod line_commutated_inverter;
pub mod passive;
pub mod pwm_inverter;
pub mod three_phase;
