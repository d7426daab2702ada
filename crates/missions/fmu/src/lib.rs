//! The missions library as FMI 2.0 Co-Simulation binaries. A block is added
//! to `missions::BLOCKS`, never here.
fmu_runtime::export_fmi2!(missions::BLOCKS);
