//! `hyperlpv synth` design-file refusals (no solver runs).
#![cfg(feature = "sdp")]

use hyperlpv::design::DesignConfig;

fn refused(text: &str, key: &str) {
    let e = DesignConfig::from_toml(text)
        .and_then(|c| c.setup().map(|_| ()))
        .expect_err(text);
    assert!(e.to_string().contains(key), "expected {key} in: {e}");
}

#[test]
fn default_config_is_the_spec_design() {
    let s = DesignConfig::from_toml("").unwrap().setup().unwrap();
    assert_eq!(s.plant.rigid.name(), "short_period");
    assert_eq!(s.options.disk_radius, Some(1e4));
    assert_eq!(s.options.backoff, 0.05);
    assert_eq!(s.temperature_range, [0.0, 5000.0]);
    assert_eq!(s.plant.model.uncertainty.damping, 0.20);
    assert_eq!(s.plant.model.uncertainty.frequency, 0.05);
    assert_eq!(s.plant.model.uncertainty.mode_shape, 0.05);
    assert_eq!(s.plant.model.weights.w_n, 0.01);
    let s =
        DesignConfig::from_toml("rigid_synthesis_model = \"four_state\"\npole_region = false\n")
            .unwrap()
            .setup()
            .unwrap();
    assert_eq!(s.plant.rigid.name(), "four_state");
    assert_eq!(s.options.disk_radius, None);
    // The smallest accepted grid has one interior point.
    let s = DesignConfig::from_toml("grid_points = 3\n")
        .unwrap()
        .setup()
        .unwrap();
    assert_eq!(s.grid_points, 3);
}

#[test]
fn bad_configs_are_refused_naming_the_key() {
    refused("unknown_key = 1\n", "unknown_key");
    refused("[uncertainty]\ndampng = 0.2\n", "dampng");
    refused("[uncertainty]\ndamping = nan\n", "uncertainty.damping");
    refused(
        "[uncertainty]\nfrequency = -0.05\n",
        "uncertainty.frequency",
    );
    refused(
        "[uncertainty]\nmode_shape = -1.0\n",
        "uncertainty.mode_shape",
    );
    refused("backoff = -0.1\n", "backoff");
    // 2 points are only the box ends: no interior temperature would be checked.
    refused("grid_points = 2\n", "grid_points");
    refused("grid_points = 0\n", "grid_points");
    refused("disk_radius_rad_s = nan\n", "disk_radius_rad_s");
    refused("disk_radius_rad_s = -5.0\n", "disk_radius_rad_s");
    refused(
        "temperature_range = [5000.0, 5000.0]\n",
        "temperature_range",
    );
    refused("temperature_range = [1.0, 0.0]\n", "temperature_range");
    refused("[weights]\nw_n = nan\n", "weights.w_n");
    refused(
        "[weights]\nw_k = { zeros = [-25.0], poles = [nan], gain = 1.0 }\n",
        "weights.w_k",
    );
    refused(
        "[weights]\nw_p = { zeros = [-1.0], poles = [1.0], gain = 1.0 }\n",
        "weights.w_p",
    );
    refused("[desired]\ndamping = 1.5\n", "desired");
    refused(
        "rigid_synthesis_model = \"full\"\n",
        "rigid_synthesis_model",
    );
}

#[test]
fn example_design_file_spells_out_the_defaults() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/design.toml");
    let text = std::fs::read_to_string(path).unwrap();
    let from_file = DesignConfig::from_toml(&text).unwrap().setup().unwrap();
    let default = DesignConfig::default().setup().unwrap();
    assert_eq!(format!("{from_file:?}"), format!("{default:?}"));
    // every key of the schema appears in the example: the schema's own list of fields,
    // read from serde's refusal of an unknown key at each level (so a key added to
    // DesignConfig without an example line fails here)
    let example: toml::Table = toml::from_str(&text).unwrap();
    let fields = |probe: &str| -> Vec<String> {
        let e = DesignConfig::from_toml(probe).unwrap_err().to_string();
        // serde: "unknown field `x`, expected one of `a`, `b`, `c`" or "expected `a` or `b`"
        let list = e
            .split("unknown field `not_a_key`, expected ")
            .nth(1)
            .unwrap_or_else(|| panic!("no field list in: {e}"));
        let list = list.lines().next().unwrap();
        list.split('`')
            .skip(1)
            .step_by(2)
            .map(str::to_string)
            .collect()
    };
    let top = fields("not_a_key = 1\n");
    assert!(
        top.len() >= 11 && top.contains(&"method".to_string()),
        "{top:?}"
    );
    for key in &top {
        // `[robust]` switches the D-K design on (issue 12), so the default example cannot
        // carry it: its keys are spelled out in examples/design_robust.toml
        if key == "robust" {
            let robust = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/design_robust.toml");
            let rt: toml::Table =
                toml::from_str(&std::fs::read_to_string(robust).unwrap()).unwrap();
            let table = rt["robust"].as_table().unwrap();
            for sub in fields("[robust]\nnot_a_key = 1\n") {
                assert!(
                    table.contains_key(&sub),
                    "examples/design_robust.toml lacks robust.{sub}"
                );
            }
            continue;
        }
        // `[rate_bounded]` switches the rate-bounded grid design on (issue 13): its keys are
        // spelled out in examples/design_rate.toml
        if key == "rate_bounded" {
            let rate = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/design_rate.toml");
            let rt: toml::Table = toml::from_str(&std::fs::read_to_string(rate).unwrap()).unwrap();
            let table = rt["rate_bounded"].as_table().unwrap();
            for sub in fields("[rate_bounded]\nnot_a_key = 1\n") {
                assert!(
                    table.contains_key(&sub),
                    "examples/design_rate.toml lacks rate_bounded.{sub}"
                );
            }
            continue;
        }
        let v = example
            .get(key)
            .unwrap_or_else(|| panic!("examples/design.toml lacks the key {key}"));
        if let Some(table) = v.as_table() {
            for sub in fields(&format!("[{key}]\nnot_a_key = 1\n")) {
                assert!(
                    table.contains_key(&sub),
                    "examples/design.toml lacks the key {key}.{sub}"
                );
            }
        }
    }
}

/// `weights.w_n_desired` (issue 12): its own noise weight on alpha_desired, defaulting to
/// `w_n`, in row 2 (alpha_desired) of D21 only; 0 is refused (D21 would lose row rank).
#[test]
fn w_n_desired_defaults_to_w_n_and_refuses_zero() {
    let s = DesignConfig::from_toml("[weights]\nw_n = 0.02\n")
        .unwrap()
        .setup()
        .unwrap();
    assert_eq!(s.plant.model.weights.w_n_desired, 0.02);
    let s = DesignConfig::from_toml("[weights]\nw_n_desired = 1.0e-4\n")
        .unwrap()
        .setup()
        .unwrap();
    assert_eq!(s.plant.model.weights.w_n, 0.01);
    assert_eq!(s.plant.model.weights.w_n_desired, 1e-4);
    let p = hyperlpv::interconnect::plant_at_unscaled(&s.plant, 2500.0).unwrap();
    let (wn1, wn2) = (6, 7);
    assert_eq!(p.d21[(0, wn1)], 0.01);
    assert_eq!(p.d21[(1, wn2)], 1e-4);
    assert_eq!(p.d21[(1, wn1)], 0.0);
    assert_eq!(p.d21[(0, wn2)], 0.0);
    for bad in ["0.0", "-1.0", "nan"] {
        let e = DesignConfig::from_toml(&format!("[weights]\nw_n_desired = {bad}\n"))
            .and_then(|c| c.setup().map(|_| ()))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("weights.w_n_desired") && e.contains("row rank"),
            "{bad}: {e}"
        );
    }
}
