//! The pulsedpower library as FMI 2.0 Co-Simulation binaries. A block is added
//! to `pulsedpower::BLOCKS`, never here.
fmu_runtime::export_fmi2!(pulsedpower::BLOCKS);
