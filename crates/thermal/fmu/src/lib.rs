//! The thermal library as FMI 2.0 Co-Simulation binaries. A block is added
//! to `thermal::BLOCKS`, never here.
fmu_runtime::export_fmi2!(thermal::BLOCKS);
