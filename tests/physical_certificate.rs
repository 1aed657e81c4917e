//! The FMU physical loop's certificate in a synthesized controller file (docs/simulation.md
//! §7): present for the uncertain box, re-checked from the file alone on load (its numbers
//! printed), refused when its P or claim is tampered with (naming the certificate and the
//! vertex), and the claim holds at random interior points of the box by an independent route
//! (the FMU's own assembly, not the vertex interpolation).
//!
//! Uses `$HYPERLPV_CONTROLLER` (CI sets it to the synthesized controller), else
//! `target/controller.json`; without either the tests fail with that message.

use hyperlpv::controller::ControllerFile;
use hyperlpv::lti::linalg::eig_range;
use hyperlpv::sim::physical::{physical_claim, physical_loop_vertices, PhysicalBox};
use serde_json::Value;

fn text() -> String {
    let path = std::env::var("HYPERLPV_CONTROLLER")
        .unwrap_or_else(|_| "target/controller.json".to_string());
    std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("no synthesized controller at {path} ({e}); run hyperlpv synth"))
}

#[test]
fn the_uncertain_box_is_certified_and_rechecked_from_the_file() {
    let t0 = std::time::Instant::now();
    let file =
        ControllerFile::from_json(&text()).expect("valid file (re-checks every certificate)");
    let load = t0.elapsed();
    let c = file
        .certificates
        .physical_loop
        .as_ref()
        .expect("synth stores the physical-loop certificate");
    assert_eq!(
        c.loop_name,
        PhysicalBox::Uncertain.loop_name(),
        "the 16-vertex box certifies"
    );
    assert_eq!(c.vertices.len(), 16);
    let l = physical_loop_vertices(&file, PhysicalBox::Uncertain).unwrap();
    c.recheck(&l.vertices).unwrap();
    let claim = physical_claim(&file).unwrap();
    let gamma = claim.l2_gain_bound.expect("bounded-real claim");
    let worst = c
        .vertices
        .iter()
        .min_by(|a, b| a.slack().total_cmp(&b.slack()))
        .unwrap();
    eprintln!(
        "load (all re-checks) {load:?}; gamma {gamma}; min eig P {:e} (allowance {:e}); worst \
         vertex {} max eig {:e} (allowance {:e}); cond of the balancing {:e}; multi-affinity \
         defect {:e}; states kept {}, removed {:?}",
        c.p_min_eig,
        c.p_allowance,
        worst.vertex,
        worst.extreme_eig,
        worst.allowance,
        l.scaling_condition(),
        l.multi_affine_defect,
        l.kept_states.len(),
        l.output_only_states
            .iter()
            .map(|i| l.state_names[*i].as_str())
            .collect::<Vec<_>>()
    );
    assert!(worst.slack() > 0.0 && c.p_min_eig > c.p_allowance);
    // independent route: the FMU's assembly at random interior points
    let p = c.p_matrix().unwrap();
    let b = &l.parameters;
    let mut seed = 0x2545_f491_4f6c_dd1du64;
    let mut uniform = || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut worst_lyap = f64::NEG_INFINITY;
    for _ in 0..200 {
        let theta: Vec<f64> = (0..b.len())
            .map(|k| b.lower()[k] + uniform() * (b.upper()[k] - b.lower()[k]))
            .collect();
        let s = l.system_at(&file, &theta).unwrap();
        let pa = &p * &s.a;
        let lyap = eig_range(&(&pa + pa.transpose())).1;
        worst_lyap = worst_lyap.max(lyap);
        assert!(lyap < 0.0, "A'P + PA = {lyap:e} at {theta:?}");
        let sa =
            s.a.complex_eigenvalues()
                .iter()
                .map(|z| z.re)
                .fold(f64::NEG_INFINITY, f64::max);
        assert!(sa < 0.0, "frozen loop unstable at {theta:?}: {sa:e}");
    }
    eprintln!("worst lambda_max(A'P + PA) at 200 interior points: {worst_lyap:e}");
}

fn refusal(v: &Value) -> String {
    ControllerFile::from_json(&serde_json::to_string(v).unwrap())
        .expect_err("tampered file accepted")
        .to_string()
}

#[test]
fn a_tampered_physical_certificate_is_refused_on_load() {
    let original: Value = serde_json::from_str(&text()).unwrap();
    // P, still positive definite, with a large weight on the first state
    let mut v = original.clone();
    let p0 = v["certificates"]["physical_loop"]["p"][0][0]
        .as_f64()
        .unwrap();
    v["certificates"]["physical_loop"]["p"][0][0] = Value::from(p0 * 1e6 + 1.0);
    let e = refusal(&v);
    assert!(e.contains("physical_loop") && e.contains("vertex"), "{e}");
    // a gamma far below the frozen norms
    let mut v = original.clone();
    v["certificates"]["physical_loop"]["claim"]["gamma"] = Value::from(1e-3);
    let e = refusal(&v);
    assert!(e.contains("physical_loop") && e.contains("vertex"), "{e}");
    // a truncated P
    let mut v = original.clone();
    v["certificates"]["physical_loop"]["p"]
        .as_array_mut()
        .unwrap()
        .pop();
    let e = refusal(&v);
    assert!(e.contains("physical_loop"), "{e}");
    // an unknown box
    let mut v = original;
    v["certificates"]["physical_loop"]["loop_name"] = Value::from("fmu_physical_loop_bigger");
    let e = refusal(&v);
    assert!(e.contains("loop_name"), "{e}");
}
