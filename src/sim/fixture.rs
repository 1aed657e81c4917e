//! A TEST FIXTURE controller file: NOT synthesized, no H-infinity certificate.
//!
//! It exists so that the simulation core, the FMU boundary and the packaging can be tested
//! without running the SDP synthesis: a small hand-built LPV controller (order 4) with a
//! temperature-dependent fast filter (400 -> 900 rad/s) and a band-pass tuned to the elastic
//! mode, whose gains are small enough that the loop stays stable over the temperature range
//! (checked in the tests). Its `design.rigid_synthesis_model` is [`FIXTURE_MARK`], its
//! `gamma` is set to `f64::MAX` and it carries no certificate; the FMU documentation says
//! "TEST FIXTURE" whenever it is packaged with it.

use nalgebra::DMatrix;

use crate::controller::{
    to_rows, Certificates, ControllerFile, ControllerMatrices, Design, PlantRows, Vertex,
    FORMAT_VERSION,
};

/// Marker stored in `design.rigid_synthesis_model` of the fixture.
pub const FIXTURE_MARK: &str = "TEST_FIXTURE_not_synthesized";

/// Whether a controller file is the test fixture.
pub fn is_fixture(f: &ControllerFile) -> bool {
    f.design.rigid_synthesis_model == FIXTURE_MARK
}

fn vertex(t: f64, omega_f: f64, omega_m: f64) -> Vertex {
    // states: x1 slow lag of the tracking error e = alpha_des - alpha_meas, x2 fast filter of e,
    // (x3, x4) band-pass on alpha_meas at the elastic frequency.
    let zm = 0.5;
    #[rustfmt::skip]
    let a = DMatrix::from_row_slice(4, 4, &[
        -0.5, 0.0, 0.0, 0.0,
        0.0, -omega_f, 0.0, 0.0,
        0.0, 0.0, 0.0, 1.0,
        0.0, 0.0, -omega_m * omega_m, -2.0 * zm * omega_m,
    ]);
    #[rustfmt::skip]
    let b = DMatrix::from_row_slice(4, 2, &[
        -1.0, 1.0,
        -omega_f, omega_f,
        0.0, 0.0,
        1.0, 0.0,
    ]);
    let c = DMatrix::from_row_slice(1, 4, &[0.05, 0.1, 0.0, 0.5]);
    let d = DMatrix::from_row_slice(1, 2, &[-0.05, 0.05]);
    let empty = Vec::new;
    Vertex {
        parameters: vec![t],
        controller: ControllerMatrices {
            A: to_rows(&a),
            B: to_rows(&b),
            C: to_rows(&c),
            D: to_rows(&d),
        },
        generalized_plant: PlantRows {
            A: empty(),
            B1: empty(),
            B2: empty(),
            C1: empty(),
            C2: empty(),
            D11: empty(),
            D12: empty(),
            D21: empty(),
            D22: empty(),
        },
    }
}

/// The fixture controller file (see the module docs).
pub fn fixture_controller() -> ControllerFile {
    ControllerFile {
        format_version: FORMAT_VERSION,
        gamma: f64::MAX,
        parameter_names: vec!["temperature".to_string()],
        parameter_bounds: vec![[0.0, 5000.0]],
        grid: None,
        vertices: vec![vertex(0.0, 400.0, 17.6449), vertex(5000.0, 900.0, 12.3949)],
        w_names: vec![],
        z_names: vec![],
        y_names: vec!["alpha_meas".into(), "alpha_des".into()],
        u_names: vec!["u".into()],
        design: Design {
            // design levels of the seed (docs/model.md §7, §8): the FMU scales its deltas by these
            w_p: (vec![1.0, 100.01, 1.0], vec![1.0, 2.0, 1.0]),
            w_k: (vec![100.0, 2600.0, 2500.0], vec![1.0, 1000.03, 30.0]),
            damping_uncertainty: 0.20,
            frequency_uncertainty: 0.05,
            w_c: 0.05,
            w_n: 0.01,
            w_n_desired: None,
            desired_frequency_hz: 2.6,
            desired_damping: 0.23,
            rigid_synthesis_model: FIXTURE_MARK.to_string(),
            disk_radius_rad_s: None,
            backoff: 0.0,
            gamma_opt_with_disk: false,
            temperature_rate_bound_degF_s: None,
        },
        certificates: Certificates {
            synthesis: None,
            physical_loop: None,
            rate_bounded: None,
        },
        robust: None,
    }
}

/// Plant data for unit tests of the simulation core.
#[cfg(test)]
pub(crate) fn plant_for_tests() -> crate::sim::PhysicalPlant {
    crate::sim::plant::from_model_and_design(&fixture_controller().design)
        .expect("default model is valid")
}
