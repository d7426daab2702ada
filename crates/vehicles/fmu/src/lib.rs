//! The vehicles library as FMI 2.0 Co-Simulation binaries. A block is added
//! to `vehicles::BLOCKS`, never here.
fmu_runtime::export_fmi2!(vehicles::BLOCKS);
