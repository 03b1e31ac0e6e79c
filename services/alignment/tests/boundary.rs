//! The alignment is flight software: it is built from the flight configuration
//! (`padnav_config::FlightSoftware`: datasheet, surveyed site, gains, envelope) and never
//! names the simulated world. Its only contact with the whole scenario is the node's
//! transport plumbing (fault injection and restarts, which padnav-runtime takes from the
//! scenario) and two calls: `sc.flight_software()` and the simulated chain's named test
//! perturbation `sc.coarse_perturbation_rad()`.

use std::path::Path;

#[test]
fn no_source_file_names_the_simulated_world() {
    padnav_testkit::boundary::assert_flight_only(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("src"),
        &["flight_software()", "coarse_perturbation_rad()"],
    );
}
