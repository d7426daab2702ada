//! The engines library as FMI 2.0 Co-Simulation binaries. A block is added
//! to `engines::BLOCKS`, never here.
fmu_runtime::export_fmi2!(engines::BLOCKS);
