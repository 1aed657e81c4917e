//! A certified design as a controller file (docs/controller-file.md): the vertex controllers,
//! the generalized plant at each vertex, the channel names and every design choice.

use crate::controller::{
    to_rows, Certificates, ControllerFile, ControllerMatrices, Design, PlantRows, Vertex,
    FORMAT_VERSION,
};
use crate::error::{Error, Result};
use crate::interconnect::{FrozenPlant, GeneralizedPlant, U_NAMES, W_NAMES, Y_NAMES, Z_NAMES};
use crate::lti::StateSpace;
use crate::synthesis::CertifiedDesign;

use super::config::DesignSetup;

/// The generalized plant of one vertex or grid point as rows.
fn gp_rows(p: &FrozenPlant) -> PlantRows {
    PlantRows {
        A: to_rows(&p.a),
        B1: to_rows(&p.b1),
        B2: to_rows(&p.b2),
        C1: to_rows(&p.c1),
        C2: to_rows(&p.c2),
        D11: to_rows(&p.d11),
        D12: to_rows(&p.d12),
        D21: to_rows(&p.d21),
        D22: to_rows(&p.d22),
    }
}

/// The words naming the loop the synthesis certificate is for (docs/synthesis.md §7).
pub fn synthesis_loop_name(rigid_synthesis_model: &str) -> String {
    format!(
        "synthesis model w -> z (the generalized plant of docs/interconnection.md §2: \
         {rigid_synthesis_model} rigid body, elastic mode, uncertainty and performance weights, \
         closed with the vertex controller at each vertex)"
    )
}

/// The controller file of a certified design of `setup` on the plant `p`, validated. The
/// synthesis certificate is re-issued on the closed loops rebuilt from the file itself
/// ([`ControllerFile::synthesis_closed_loops`]), which must reproduce the loops the
/// certificate was computed on bit for bit.
pub fn controller_file(
    setup: &DesignSetup,
    p: &GeneralizedPlant,
    design: &CertifiedDesign,
) -> Result<ControllerFile> {
    let syn = &design.synthesis;
    let vertices = (0..p.vertices.len())
        .map(|i| {
            vertex(
                p.vertices[i].parameters.clone(),
                &syn.controller.vertices[i],
                &p.vertex_matrices(i),
            )
        })
        .collect();
    let mut file = uncertified_file(
        setup,
        syn.gamma_opt,
        None,
        vertices,
        design_block(setup, syn.gamma_opt_with_disk)?,
    );
    let loops = file.synthesis_closed_loops()?;
    if loops != design.closed_loops {
        return Err(Error::numerical(
            "controller file",
            "the closed loops rebuilt from the file differ from the certified ones",
        ));
    }
    let name = synthesis_loop_name(setup.plant.rigid.name());
    file.certificates.synthesis = Some(design.certificate.stored(&name, &loops)?);
    file.validate()?;
    Ok(file)
}

/// One vertex (or grid point) of a controller file: the controller `k` and the generalized
/// plant `p` at `parameters`.
pub fn vertex(parameters: Vec<f64>, k: &StateSpace, p: &FrozenPlant) -> Vertex {
    Vertex {
        parameters,
        controller: ControllerMatrices {
            A: to_rows(&k.a),
            B: to_rows(&k.b),
            C: to_rows(&k.c),
            D: to_rows(&k.d),
        },
        generalized_plant: gp_rows(p),
    }
}

/// A hypersonic design's controller file without certificates (the caller issues them on the
/// loops rebuilt from it): the temperature parameter, the channel names, `grid` (`None` for
/// the box) and the vertices.
pub fn uncertified_file(
    setup: &DesignSetup,
    gamma_opt: f64,
    grid: Option<Vec<Vec<f64>>>,
    vertices: Vec<Vertex>,
    design: Design,
) -> ControllerFile {
    let names = |n: &[&str]| n.iter().map(|s| s.to_string()).collect();
    ControllerFile {
        format_version: FORMAT_VERSION,
        gamma: gamma_opt,
        parameter_names: vec![crate::model::elastic::TEMPERATURE.to_string()],
        parameter_bounds: vec![setup.temperature_range],
        grid,
        vertices,
        w_names: names(&W_NAMES),
        z_names: names(&Z_NAMES),
        y_names: names(&Y_NAMES),
        u_names: names(&U_NAMES),
        design,
        certificates: Certificates {
            synthesis: None,
            physical_loop: None,
            rate_bounded: None,
        },
        robust: None,
    }
}

/// The design block of a controller file of `setup` (docs/controller-file.md §4): weights,
/// uncertainty levels, desired mode, rigid model, disk, back-off; no rate bound (the
/// rate-bounded design sets it).
pub fn design_block(setup: &DesignSetup, gamma_opt_with_disk: bool) -> Result<Design> {
    let m = &setup.plant.model;
    let wp = m.weights.w_p.tf("w_p")?;
    let wk = m.weights.w_k.tf("w_k")?;
    Ok(Design {
        w_p: (wp.num.clone(), wp.den.clone()),
        w_k: (wk.num.clone(), wk.den.clone()),
        damping_uncertainty: m.uncertainty.damping,
        frequency_uncertainty: m.uncertainty.frequency,
        w_c: m.uncertainty.mode_shape,
        w_n: m.weights.w_n,
        w_n_desired: Some(m.weights.w_n_desired),
        desired_frequency_hz: m.desired.frequency_hz,
        desired_damping: m.desired.damping,
        rigid_synthesis_model: setup.plant.rigid.name().to_string(),
        disk_radius_rad_s: setup.options.disk_radius,
        backoff: setup.options.backoff,
        gamma_opt_with_disk,
        temperature_rate_bound_degF_s: None,
    })
}
