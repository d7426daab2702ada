//! The electrical half of the IMPACT Loads and Couplings library (seed
//! section 7): power-electronic couplings between the DC bus and machines
//! or other buses. One file per block; what several blocks (and the
//! machine controllers of the machines library) share is written once in
//! [`converter`].

pub mod ac_ac_converter;
pub mod ac_dump_resistor;
pub mod controlled_converter;
pub mod converter;
pub mod dc_dc_converter;
pub mod dc_dump_resistor;
pub mod filter_capacitor;
pub mod passive;
