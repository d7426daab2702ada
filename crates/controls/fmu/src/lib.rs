//! The controls library as FMI 2.0 Co-Simulation binaries. A block is added
//! to `controls::BLOCKS`, never here.
fmu_runtime::export_fmi2!(controls::BLOCKS);
