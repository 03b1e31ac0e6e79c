//! The navigation is flight software: it is built from the flight configuration
//! (`padnav_flight::FlightSoftware`: datasheet, surveyed site, gains, envelope) and the
//! run's plan (`padnav_plan::RunPlan`: the faults its ports inject, restarts), and never
//! names the simulated world. The crate graph shows the boundary: the navigation depends on
//! neither the scenario (padnav-config) nor the simulator (padnav-sensor), so its code
//! cannot name a truth field.

use std::path::Path;

#[test]
fn no_source_file_names_the_simulated_world() {
    padnav_testkit::boundary::assert_flight_only(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("src"),
    );
}

#[test]
fn the_crate_depends_on_neither_the_scenario_nor_the_simulator() {
    padnav_testkit::graph::assert_no_normal_dependency(
        env!("CARGO_PKG_NAME"),
        &["padnav-config", "padnav-sensor"],
    );
}
