//! Sobol indices from the Saltelli design against the published analytic indices of the
//! Ishigami and Sobol-G functions, and the design as a study draws it.

use gearsweep::model::ParamKey;
use gearsweep::sensitivity::{saltelli_coordinate, sobol_indices, SobolIndices};
use gearsweep::study::parse_study;

/// Evaluates `f` on the unit-cube Saltelli design over `d` inputs with `n` base rows: the
/// same coordinates a study's variants get.
fn indices(d: usize, n: u64, f: impl Fn(&[f64]) -> f64) -> SobolIndices {
    let values: Vec<f64> = (0..n * (d as u64 + 2))
        .map(|index| {
            let u: Vec<f64> = (0..d)
                .map(|i| saltelli_coordinate(index, d, i, 7))
                .collect();
            f(&u)
        })
        .collect();
    sobol_indices(&values, d, 500, 11).unwrap()
}

fn check(found: &SobolIndices, first: &[f64], total: &[f64], close: f64) {
    for (kind, got, want) in [("S", &found.first, first), ("ST", &found.total, total)] {
        for (i, (e, w)) in got.iter().zip(want).enumerate() {
            let at = format!("{kind}_{}", i + 1);
            assert!(
                e.low <= *w && *w <= e.high,
                "{at} = {w} outside [{}, {}]",
                e.low,
                e.high
            );
            assert!((e.value - w).abs() < close, "{at}: {} vs {w}", e.value);
        }
    }
}

#[test]
fn the_ishigami_function_has_its_analytic_indices() {
    // f = sin x1 + a sin^2 x2 + b x3^4 sin x1 on [-pi, pi]^3, a = 7, b = 0.1 (Ishigami and
    // Homma 1990): S = 0.3139, 0.4424, 0; ST = 0.5576, 0.4424, 0.2437.
    let (a, b) = (7.0, 0.1);
    let pi = std::f64::consts::PI;
    let found = indices(3, 8192, |u| {
        let x: Vec<f64> = u.iter().map(|v| -pi + 2.0 * pi * v).collect();
        x[0].sin() + a * x[1].sin().powi(2) + b * x[2].powi(4) * x[0].sin()
    });
    // The analytic values from the variance decomposition.
    let v1 = 0.5 * (1.0 + b * pi.powi(4) / 5.0).powi(2);
    let v2 = a * a / 8.0;
    let v13 = b * b * pi.powi(8) * (1.0 / 18.0 - 1.0 / 50.0);
    let v = v1 + v2 + v13;
    check(
        &found,
        &[v1 / v, v2 / v, 0.0],
        &[(v1 + v13) / v, v2 / v, v13 / v],
        0.02,
    );
    assert!((v1 / v - 0.3139).abs() < 1e-4 && ((v1 + v13) / v - 0.5576).abs() < 1e-4);
    assert_eq!(found.rows_dropped, 0);
}

#[test]
fn the_sobol_g_function_has_its_analytic_indices() {
    // g = prod (|4 x_i - 2| + a_i) / (1 + a_i): V_i = 1 / (3 (1 + a_i)^2).
    let a = [0.0, 1.0, 4.5, 9.0, 99.0, 99.0];
    let found = indices(6, 8192, |u| {
        u.iter()
            .zip(&a)
            .map(|(x, ai)| ((4.0 * x - 2.0).abs() + ai) / (1.0 + ai))
            .product()
    });
    let vi: Vec<f64> = a
        .iter()
        .map(|ai| 1.0 / (3.0 * (1.0 + ai) * (1.0 + ai)))
        .collect();
    let v = vi.iter().map(|x| 1.0 + x).product::<f64>() - 1.0;
    let first: Vec<f64> = vi.iter().map(|x| x / v).collect();
    let total: Vec<f64> = (0..a.len())
        .map(|i| {
            vi[i]
                * (0..a.len())
                    .filter(|j| *j != i)
                    .map(|j| 1.0 + vi[j])
                    .product::<f64>()
                / v
        })
        .collect();
    check(&found, &first, &total, 0.03);
}

#[test]
fn failed_runs_drop_their_whole_block_and_are_counted() {
    let d = 2;
    let mut values: Vec<f64> = (0..64 * (d as u64 + 2))
        .map(|index| {
            saltelli_coordinate(index, d, 0, 3) + 2.0 * saltelli_coordinate(index, d, 1, 3)
        })
        .collect();
    values[5] = f64::NAN; // block 1
    values[17] = f64::INFINITY; // block 4
    let found = sobol_indices(&values, d, 100, 1).unwrap();
    assert_eq!((found.rows_used, found.rows_dropped), (62, 2));
    // Additive: first = total, 1 : 4 in variance.
    assert!(
        (found.first[1].value - 0.8).abs() < 0.05,
        "{:?}",
        found.first
    );
    assert!(
        (found.total[0].value - 0.2).abs() < 0.05,
        "{:?}",
        found.total
    );
}

#[test]
fn a_saltelli_study_draws_the_paired_design() {
    let study = parse_study(
        "[study]\nname = \"s\"\n[[axis]]\nkey = \"shaft1.stiffness\"\nfrom = 4e3\nto = 16e3\n\
         [[axis]]\nkey = \"shaft3.stiffness\"\nfrom = 6e3\nto = 25e3\n\
         [[axis]]\nkey = \"mesh.kv_ratio\"\nfrom = 0.1\nto = 0.3\n\
         [sampling]\nmethod = \"saltelli\"\nsamples = 16\n",
    )
    .unwrap();
    assert_eq!(study.variant_count(), 16 * 5);
    let keys = [
        ParamKey::ShaftStiffness(1),
        ParamKey::ShaftStiffness(3),
        ParamKey::MeshKvRatio(1),
    ];
    let value = |index: u64, k: usize| keys[k].get(&study.variant(index).params).unwrap();
    for row in 0..16 {
        let (a, b) = (row * 5, row * 5 + 1);
        for i in 0..3 {
            let ab = row * 5 + 2 + i as u64;
            for k in 0..3 {
                let want = if k == i { value(b, k) } else { value(a, k) };
                assert_eq!(value(ab, k), want, "row {row}, AB_{i}, axis {k}");
            }
            assert_ne!(value(a, i), value(b, i));
        }
    }
    let e = parse_study(
        "[study]\nname = \"s\"\n[[axis]]\nkey = \"shaft1.stiffness\"\nfrom = 4e3\nto = 16e3\n\
         [sampling]\nmethod = \"saltelli\"\n",
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("sampling.samples"), "{e}");
}

#[test]
fn the_command_refuses_a_study_without_the_saltelli_design() {
    let study = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/studies/optimize-stiffness.toml"
    );
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_gearsweep"))
        .args(["sensitivity", study])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.starts_with("Error: ") && err.contains("method = \"saltelli\""),
        "{err}"
    );
}

#[test]
fn the_command_gives_the_indices_of_a_run_study_and_refuses_an_incomplete_one() {
    let dir = tempfile::tempdir().unwrap();
    let study = dir.path().join("s.toml");
    let data = dir.path().join("data");
    std::fs::write(
        &study,
        "[study]\nname = \"s\"\n[[axis]]\nkey = \"shaft1.stiffness\"\nfrom = 6e3\nto = 10e3\n\
         [[axis]]\nkey = \"shaft3.stiffness\"\nfrom = 9e3\nto = 16e3\n\
         [sampling]\nmethod = \"saltelli\"\nsamples = 32\n[analysis]\nsteady_state = \"periodic\"\n\
         speed_range_rpm = [780.0, 860.0]\n[output]\nchunk_size = 32\n",
    )
    .unwrap();
    let gearsweep = |args: &[&str]| {
        std::process::Command::new(env!("CARGO_BIN_EXE_gearsweep"))
            .args(args)
            .output()
            .unwrap()
    };
    let (s, d) = (study.to_str().unwrap(), data.to_str().unwrap());
    let ran = gearsweep(&["run", s, "--out", d, "--quiet"]);
    assert!(
        ran.status.success(),
        "{}",
        String::from_utf8_lossy(&ran.stderr)
    );
    let out = gearsweep(&[
        "sensitivity",
        s,
        "--data",
        d,
        "--json",
        "--metric",
        "dynamic_factor_max",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let r = &json["results"][0];
    assert_eq!(r["sobol"]["rows_used"], 32);
    // Shaft 3 (into the load) barely strains in the modes the meshes excite: its total index
    // for the dynamic factor is far below shaft 1's.
    let total = |i: usize| r["sobol"]["total"][i]["value"].as_f64().unwrap();
    assert!(total(1) < 0.1 * total(0), "{r}");
    assert!(data
        .join("sensitivity/sobol_dynamic_factor_max.png")
        .is_file());
    // The figures folder is the dataset's own: a resume is not refused because of it.
    let resumed = gearsweep(&["run", s, "--out", d, "--resume", "--quiet"]);
    assert!(
        resumed.status.success(),
        "{}",
        String::from_utf8_lossy(&resumed.stderr)
    );
    // A vector metric: one set of indices per matching column, one chart for the family.
    let out = gearsweep(&[
        "sensitivity",
        s,
        "--data",
        d,
        "--json",
        "--metric",
        "mode*_hz",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let results = json["results"].as_array().unwrap();
    let names: Vec<&str> = results
        .iter()
        .map(|r| r["metric"].as_str().unwrap())
        .collect();
    assert_eq!(
        names,
        ["mode1_hz", "mode2_hz", "mode3_hz", "mode4_hz", "mode5_hz"]
    );
    assert!(results.iter().all(|r| r["family"] == "mode*_hz"));
    // The load-inertia mode (mode 5) is set by shaft 3 and the load, not by shaft 1.
    let total = |r: &serde_json::Value, i: usize| r["sobol"]["total"][i]["value"].as_f64().unwrap();
    assert!(
        total(&results[4], 1) > 10.0 * total(&results[4], 0),
        "{}",
        results[4]
    );
    assert!(data.join("sensitivity/sobol_modeall_hz.png").is_file());
    let out = gearsweep(&["sensitivity", s, "--data", d, "--metric", "nothing*"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("matches no numeric column"));
    // One part removed: the estimators need every run.
    let part = std::fs::read_dir(data.join("variants"))
        .unwrap()
        .next()
        .unwrap()
        .unwrap()
        .path();
    std::fs::remove_file(part).unwrap();
    let out = gearsweep(&["sensitivity", s, "--data", d]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("need every run"));
}

#[test]
fn morris_effects_of_a_linear_function_are_its_coefficients() {
    use gearsweep::sensitivity::{morris_coordinate, morris_effects};
    let c = [1.0, -2.0, 0.5, 0.0];
    let (d, r, levels, seed) = (4, 50u64, 4, 9);
    let values: Vec<f64> = (0..r * (d as u64 + 1))
        .map(|index| {
            (0..d)
                .map(|i| c[i] * morris_coordinate(index, d, i, levels, seed))
                .sum()
        })
        .collect();
    let effects = morris_effects(&values, d, levels, seed);
    for (e, ci) in effects.iter().zip(c) {
        assert!((e.mu_star - ci.abs()).abs() < 1e-12, "{e:?} vs {ci}");
        assert!((e.mu - ci).abs() < 1e-12, "{e:?} vs {ci}");
        assert!(e.sigma < 1e-12, "{e:?}");
        assert_eq!(e.effects, r as usize);
    }
    // A nonlinear input has a spread of effects: f = u0^2.
    let square: Vec<f64> = (0..r * (d as u64 + 1))
        .map(|index| morris_coordinate(index, d, 0, levels, seed).powi(2))
        .collect();
    assert!(morris_effects(&square, d, levels, seed)[0].sigma > 0.1);
}

#[test]
fn a_morris_study_moves_one_axis_per_step_on_the_grid() {
    let study = parse_study(
        "[study]\nname = \"m\"\n[[axis]]\nkey = \"shaft1.stiffness\"\nfrom = 4e3\nto = 16e3\n\
         [[axis]]\nkey = \"shaft3.stiffness\"\nfrom = 6e3\nto = 24e3\n\
         [sampling]\nmethod = \"morris\"\nsamples = 10\nlevels = 4\n",
    )
    .unwrap();
    assert_eq!(study.variant_count(), 10 * 3);
    let keys = [ParamKey::ShaftStiffness(1), ParamKey::ShaftStiffness(3)];
    let spans = [12e3, 18e3];
    let at = |index: u64| keys.map(|k| k.get(&study.variant(index).params).unwrap());
    for t in 0..10 {
        let mut moved = [false; 2];
        for k in 0..2 {
            let (a, b) = (at(t * 3 + k), at(t * 3 + k + 1));
            let changed: Vec<usize> = (0..2).filter(|i| a[*i] != b[*i]).collect();
            assert_eq!(changed.len(), 1, "trajectory {t} step {k}: {a:?} -> {b:?}");
            let i = changed[0];
            // Delta = p / (2 (p - 1)) = 2/3 of the range for p = 4.
            assert!(((b[i] - a[i]).abs() / spans[i] - 2.0 / 3.0).abs() < 1e-9);
            moved[i] = true;
        }
        assert_eq!(moved, [true, true]);
    }
    let e = parse_study(
        "[study]\nname = \"m\"\n[[axis]]\nkey = \"shaft1.stiffness\"\nfrom = 4e3\nto = 16e3\n\
         [sampling]\nmethod = \"morris\"\nsamples = 10\nlevels = 3\n",
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("sampling.levels"), "{e}");
}
