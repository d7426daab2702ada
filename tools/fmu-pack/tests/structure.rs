//! The measured structure (src/structure.rs) of the library's blocks: what
//! their equations say each derivative reads, and that the measurement
//! reaches enough operating points to see it.

use fmu_pack::libraries::{LIBRARIES, PackagedBlock, all_blocks};
use fmu_pack::structure::{self, OPERATING_POINTS};

fn block(identifier: &str) -> PackagedBlock {
    all_blocks(LIBRARIES).into_iter().find(|b| b.identifier() == identifier).expect("a block of the library")
}

/// The names of the knowns each named state's derivative depends on, as written into the XML.
fn derivative_dependencies(identifier: &str, state: &str) -> Vec<&'static str> {
    let info = fmu_pack::describe_for_xml(&block(identifier)).unwrap();
    let i = info.states.iter().position(|&(s, _)| info.variables[s as usize].spec.name == state).expect("a state");
    let dependencies = info.derivative_dependencies.as_ref().expect("measured");
    dependencies[i].iter().map(|&vr| info.variables[vr as usize].spec.name).collect()
}

#[test]
fn every_block_is_measured_at_most_of_its_operating_points() {
    for block in all_blocks(LIBRARIES) {
        let info = (block.entry.describe)().unwrap();
        let measured = structure::measure(&block.entry, &info).unwrap();
        assert!(
            measured.points_used * 3 >= OPERATING_POINTS * 2,
            "{}: only {} of {OPERATING_POINTS} operating points accepted",
            block.identifier(),
            measured.points_used
        );
    }
}

#[test]
fn a_flywheel_s_acceleration_reads_its_torque_and_its_speed() {
    // J dw/dt = T - b w (the flywheels' equation of motion).
    assert_eq!(derivative_dependencies("Flywheel", "shaft.speed"), ["shaft.torque", "shaft.speed"]);
    // The magnetic bearing's drag reads the bearing force.
    assert_eq!(
        derivative_dependencies("FlywheelMagBearing", "shaft.speed"),
        ["shaft.torque", "bearing.force", "shaft.speed"]
    );
}

#[test]
fn a_battery_counts_its_coulombs_from_the_current_alone() {
    // dSOC/dt = -i / (3600 C): the state of charge reads nothing but the current.
    for id in ["Battery", "PulseBattery", "PulseBatteryLimits"] {
        assert_eq!(derivative_dependencies(id, "soc"), ["bus.current"], "{id}");
    }
}

#[test]
fn a_vehicle_s_distance_integrates_its_speed() {
    // ds/dt = |v|; the speed's own derivative reads the forces' inputs.
    assert_eq!(derivative_dependencies("Vehicle2Dof", "distance"), ["speed.magnitude"]);
    let speed = derivative_dependencies("Vehicle2Dof", "speed.magnitude");
    for known in ["drive.torque", "brake.command", "grade", "speed.magnitude"] {
        assert!(speed.contains(&known), "{speed:?}");
    }
    // A turning vehicle's heading integrates its yaw rate alone, its position also reads the heading.
    assert_eq!(derivative_dependencies("TrackedVehicleTurning", "heading"), ["yawRate.magnitude"]);
    assert_eq!(derivative_dependencies("TrackedVehicleTurning", "position.x"), ["grade", "heading", "speed.magnitude"]);
}

#[test]
fn a_power_held_between_events_is_no_direct_dependency() {
    // The microwave draws the power it latched at the last event (a discrete
    // state), so its energy's derivative reads no input directly.
    assert!(derivative_dependencies("HighPowerMicrowave", "energy.fromBus").is_empty());
}
