//! Study files: validation errors that name key and line, and the sampling designs'
//! properties (counts, bounds, strata, determinism).

use gearsweep::model::ParamKey;
use gearsweep::study::{parse_study, Sampling};
use gearsweep::util::sampling::{latin_hypercube, permute, sobol};

const GRID: &str = r#"
[study]
name = "t"
[[axis]]
key = "shaft1.stiffness"
from = 4000.0
to = 16000.0
count = 4
spacing = "log"
[[axis]]
keys = ["teeth.pinion1", "teeth.gear1"]
values = [[30, 75], [32, 80]]
[[axis]]
key = "mesh.kv_ratio"
values = [0.1, 0.2, 0.3]
[simulation]
t_end = 1.0
"#;

fn err(text: &str) -> String {
    parse_study(text).unwrap_err().to_string()
}

#[test]
fn a_grid_has_every_combination_once() {
    let s = parse_study(GRID).unwrap();
    assert_eq!(s.variant_count(), 4 * 2 * 3);
    let mut seen = std::collections::BTreeSet::new();
    for i in 0..s.variant_count() {
        let v = s.variant(i);
        let k1 = v.params.shafts[0].stiffness;
        assert!((4000.0 * (1.0 - 1e-12)..=16000.0 * (1.0 + 1e-12)).contains(&k1));
        // Coupled keys move together: the stage ratio is held.
        assert_eq!(v.params.teeth[1] / v.params.teeth[0], 2.5);
        seen.insert((
            k1.to_bits(),
            v.params.teeth[0] as u64,
            v.params.meshes[0].kv_ratio.to_bits(),
        ));
        assert_eq!(
            v.params.meshes[0].kv_ratio, v.params.meshes[1].kv_ratio,
            "mesh.kv_ratio sets both"
        );
        assert_eq!(v.id, s.variant(i).id, "ids are stable");
    }
    assert_eq!(seen.len(), 24);
    // Log spacing: equal ratios, ends exact.
    let k: Vec<f64> = [0, 6, 12, 18]
        .iter()
        .map(|&i| s.variant(i).params.shafts[0].stiffness)
        .collect();
    assert!((k[0] - 4000.0).abs() < 1e-9 && (k[3] - 16000.0).abs() < 1e-9);
    assert!((k[1] / k[0] - k[2] / k[1]).abs() < 1e-12);
}

#[test]
fn variant_ids_depend_on_the_parameters_only() {
    let s = parse_study(GRID).unwrap();
    let reordered = GRID.replace("values = [0.1, 0.2, 0.3]", "values = [0.3, 0.2, 0.1]");
    let t = parse_study(&reordered).unwrap();
    let ids_s: std::collections::BTreeSet<_> = (0..24).map(|i| s.variant(i).id).collect();
    let ids_t: std::collections::BTreeSet<_> = (0..24).map(|i| t.variant(i).id).collect();
    assert_eq!(ids_s, ids_t, "same gearboxes, same ids, whatever the order");
    assert_ne!(s.variant(0).id, s.variant(1).id);
}

fn sampled(method: &str, samples: u64, seed: u64) -> gearsweep::study::Study {
    let text = format!(
        "[study]\nname = \"s\"\n[[axis]]\nkey = \"shaft1.stiffness\"\nfrom = 1000.0\nto = 2000.0\n[[axis]]\nkey = \"shaft2.stiffness\"\nfrom = 10.0\nto = 1000.0\nspacing = \"log\"\n[[axis]]\nkey = \"teeth.gear2\"\nrange = [60, 69]\n[sampling]\nmethod = \"{method}\"\nsamples = {samples}\nseed = {seed}\n"
    );
    parse_study(&text).unwrap()
}

#[test]
fn latin_hypercube_puts_one_point_in_every_stratum() {
    let n = 200;
    let s = sampled("lhs", n, 3);
    assert_eq!(s.variant_count(), n);
    assert!(matches!(
        s.sampling,
        Sampling::LatinHypercube {
            samples: 200,
            seed: 3
        }
    ));
    let mut strata = vec![0; n as usize];
    let mut log_strata = vec![0; n as usize];
    let mut teeth = vec![0; 10];
    for i in 0..n {
        let p = s.variant(i).params;
        let k1 = p.shafts[0].stiffness;
        assert!((1000.0..2000.0).contains(&k1));
        strata[((k1 - 1000.0) / 1000.0 * n as f64) as usize] += 1;
        let k2 = p.shafts[1].stiffness;
        log_strata[((k2 / 10.0).log10() / 2.0 * n as f64) as usize] += 1;
        teeth[(p.teeth[3] - 60.0) as usize] += 1;
    }
    assert!(
        strata.iter().all(|c| *c == 1),
        "linear axis strata {strata:?}"
    );
    assert!(log_strata.iter().all(|c| *c == 1), "log axis strata");
    assert!(
        teeth.iter().all(|c| *c == 20),
        "discrete axis evenly used: {teeth:?}"
    );
    // Deterministic by seed, different across seeds.
    let again = sampled("lhs", n, 3);
    let other = sampled("lhs", n, 4);
    assert_eq!(s.variant(17).params, again.variant(17).params);
    assert_ne!(s.variant(17).params, other.variant(17).params);
}

#[test]
fn permutations_are_bijections() {
    for n in [1u64, 2, 3, 7, 64, 1000, 4097] {
        let mut seen = vec![false; n as usize];
        for i in 0..n {
            let p = permute(i, n, 99);
            assert!(!seen[p as usize], "n {n}: {p} twice");
            seen[p as usize] = true;
        }
    }
    assert!((0..1000)
        .map(|i| latin_hypercube(i, 1000, 0, 1))
        .all(|u| (0.0..1.0).contains(&u)));
}

#[test]
fn sobol_points_stratify_every_dimension_and_pair() {
    // The first 2^k points of a Sobol sequence put one point in every dyadic interval of
    // length 2^-k of each dimension (the digital shift keeps this).
    let k = 10;
    for d in 0..16 {
        let mut cells = vec![0; 1 << k];
        for i in 0..(1u64 << k) {
            cells[(sobol(i, d, 5) * f64::from(1 << k)) as usize] += 1;
        }
        assert!(cells.iter().all(|c| *c == 1), "dimension {d}");
    }
    // Dimensions 0 and 1 form a (0, 2)-sequence: 256 points put one point in every dyadic
    // box of area 1/256, whatever its shape.
    for a_bits in 0..=8 {
        let b_bits = 8 - a_bits;
        let mut cells = vec![0; 256];
        for i in 0..256 {
            let x = (sobol(i, 0, 9) * f64::from(1 << a_bits)) as usize;
            let y = (sobol(i, 1, 9) * f64::from(1 << b_bits)) as usize;
            cells[(x << b_bits) | y] += 1;
        }
        assert!(
            cells.iter().all(|c| *c == 1),
            "boxes 2^-{a_bits} x 2^-{b_bits}"
        );
    }
    // Every pair of the 16 dimensions: 1024 points fill a 4 x 4 grid exactly evenly (the
    // pairs' t-values are small; with only 16 points some pairs are still correlated, as in
    // every Sobol sequence, so a test at 16 points would be wrong).
    for a in 0..16 {
        for b in a + 1..16 {
            let mut cells = [0; 16];
            for i in 0..1024 {
                let (x, y) = (
                    (sobol(i, a, 0) * 4.0) as usize,
                    (sobol(i, b, 0) * 4.0) as usize,
                );
                cells[4 * x + y] += 1;
            }
            assert_eq!(cells, [64; 16], "pair ({a}, {b})");
        }
    }
    let s = sampled("sobol", 64, 2);
    for i in 0..64 {
        let p = s.variant(i).params;
        assert!((1000.0..2000.0).contains(&p.shafts[0].stiffness));
    }
    let r = sampled("random", 50, 2);
    assert_eq!(
        r.variant(3).params,
        sampled("random", 50, 2).variant(3).params
    );
}

#[test]
fn broken_study_files_name_the_key_and_line() {
    let cases: Vec<(String, &str)> = vec![
        (GRID.replace("key = \"shaft1.stiffness\"", "key = \"shaft1.stifness\""), "line 5: axis[0].key: unknown parameter key 'shaft1.stifness' (did you mean 'shaft1.stiffness'?)"),
        (GRID.replace("count = 4", "cont = 4"), "line 8: cont: unknown field (did you mean 'count'?)"),
        (GRID.replace("[simulation]\nt_end = 1.0", "[simulation]\nt_end = \"long\""), "line 17: t_end: invalid type"),
        (GRID.replace("values = [0.1, 0.2, 0.3]", "values = [0.1, 0.2, 1.3]"), "axis[2].mesh.kv_ratio: value 1.3 is not physical"),
        (GRID.replace("values = [[30, 75], [32, 80]]", "values = [[30, 75], [32]]"), "line 12: axis[1].values: must be lists of 2 finite numbers"),
        (GRID.replace("count = 4\n", ""), "needs `count`"),
        (GRID.replace("[simulation]\nt_end = 1.0", "[simulation]\nt_end = 0.2"), "line 17: simulation.nfft: nfft = 8192 samples"),
        (GRID.replace("from = 4000.0", "from = -4000.0"), "log spacing needs from > 0"),
        (GRID.replace("name = \"t\"", "name = \"a b\""), "line 3: study.name"),
        (format!("{GRID}\n[sampling]\nmethod = \"lhs\"\n"), "lhs sampling needs `samples`"),
        (format!("{GRID}\n[sampling]\nmethod = \"halton\"\n"), "line 20: sampling.method: unknown sampling method 'halton'; valid: grid, lhs, sobol, random"),
        ("[study]\nname = \"x\"\n[base]\nmesh_shap = \"rectangular\"\n".to_string(), "line 4: base.mesh_shap: unknown field of [base] 'mesh_shap' (did you mean 'mesh_shape'?); valid: preset, set, mesh_phase, driver, load, mesh_shape, mesh_stiffness"),
        ("[study]\nname = \"x\"\n[base]\nmesh_shape = \"rectangle\"\n".to_string(), "line 4: base.mesh_shape: unknown mesh shape 'rectangle' (did you mean 'rectangular'?)"),
        ("[study]\nname = \"x\"\n[base]\ndriver = 3\n".to_string(), "line 4: base.driver: must be a name in quotes, one of torque, induction_motor, prescribed_speed"),
        (format!("{GRID}\n[[axis]]\nkey = \"mesh1.kv_ratio\"\nvalues = [0.1]\n"), "already varied by axis[2]"),
        ("[study]\nname = \"x\"\n[[axis]]\nkey = \"teeth.gear1\"\nfrom = 70.0\nto = 90.0\n[sampling]\nmethod = \"lhs\"\nsamples = 5\n".to_string(), "tooth counts are whole numbers"),
        ("[base]\npreset = \"seed\"\n".to_string(), "study"),
        ("[study]\nname = \"x\"\n[base]\npreset = \"seed\"\n[base.set]\n\"inertia.load\" = -1.0\n".to_string(), "line 6: base: inertia.load = -1 is not physical"),
        // A semantic error names the key's own line, not its table's header.
        ("[study]\nname = \"x\"\n[intervals]\nvary = [\"shaft1.stiffness\"]\nmargin = 1.5\n".to_string(), "line 5: intervals.margin"),
        ("[study]\nname = \"x\"\n[intervals]\nvary = [\"shaft1.stiffness\"]\n\ntolerance = 0.5\nmargin = 0.1\n".to_string(), "line 6: intervals.tolerance"),
    ];
    for (text, needle) in cases {
        let e = err(&text);
        assert!(e.contains(needle), "expected '{needle}' in: {e}");
    }
}

#[test]
fn amplitude_columns_follow_the_characteristic_frequencies() {
    let s = parse_study(GRID).unwrap();
    let cf = gearsweep::model::CharacteristicFrequencies::of(&s.base.validate().unwrap());
    let named: Vec<String> = cf
        .named(s.simulation.options().harmonics)
        .into_iter()
        .map(|f| f.name)
        .collect();
    assert_eq!(s.characteristic_names(), named);
    assert_eq!(
        ParamKey::columns().count(),
        s.variant(0).params.columns().len()
    );
}

#[test]
fn the_shipped_studies_are_valid() {
    for (file, count) in [
        ("seed", 1),
        ("shaft-stiffness", 2500),
        ("teeth", 63),
        ("lhs-stiffness", 1000),
        ("backlash", 15),
        ("report-demo", 192),
        ("optimize-teeth", 200),
        ("optimize-teeth-brute", 20000),
        ("optimize-pareto", 300),
        ("optimize-robust", 300),
    ] {
        let path = format!("{}/studies/{file}.toml", env!("CARGO_MANIFEST_DIR"));
        let s = parse_study(&std::fs::read_to_string(&path).unwrap())
            .unwrap_or_else(|e| panic!("{path}: {e}"));
        assert_eq!(s.variant_count(), count, "{file}");
    }
    // The mixed-integer study's tooth pairs are discrete variables at their held ratios,
    // and the Pareto study's second objective is its cost.
    let read = |file: &str| {
        let path = format!("{}/studies/{file}.toml", env!("CARGO_MANIFEST_DIR"));
        parse_study(&std::fs::read_to_string(path).unwrap()).unwrap()
    };
    let teeth = read("optimize-teeth").optimize.unwrap();
    assert_eq!(teeth.discrete.len(), 2);
    assert_eq!(teeth.variables.len(), 3);
    for d in &teeth.discrete {
        let ratios: Vec<f64> = d
            .levels
            .iter()
            .map(|l| match l {
                gearsweep::optimize::Level::Values(v) => v[1] / v[0],
                gearsweep::optimize::Level::Model(_) => unreachable!(),
            })
            .collect();
        assert!(
            ratios.iter().all(|r| (r - ratios[0]).abs() < 1e-12),
            "{ratios:?}"
        );
    }
    let pareto = read("optimize-pareto").optimize.unwrap();
    assert_eq!(pareto.costs[0].name, "total_shaft_stiffness");
}

#[test]
fn torque_axes_take_profiles_and_reseed_gusts_per_variant() {
    let text = r#"
[study]
name = "tp"
seed = 5
[base]
mesh_phase = "rotation"
[[axis]]
torque = "load"
profiles = [{ kind = "constant" }, { kind = "gusts", intensity = 0.02, cutoff_hz = 4.0 }, { kind = "csv", path = "w.csv" }]
[[axis]]
key = "shaft1.stiffness"
values = [8000.0, 9000.0]
"#;
    let read = |path: &str| {
        if path == "w.csv" {
            Ok("time_s,factor\n0,1\n1,1.1\n".to_string())
        } else {
            Err("no such file".to_string())
        }
    };
    let s = gearsweep::study::parse_study_with(text, &read).unwrap();
    assert_eq!(s.variant_count(), 6);
    assert_eq!(
        s.base.models.mesh_phase,
        gearsweep::model::MeshPhase::Rotation
    );
    let gust = |i| s.variant(i).params.loading.load.clone();
    assert!(matches!(
        gust(2),
        gearsweep::model::TorqueProfile::Gusts { .. }
    ));
    assert_ne!(
        gust(2).to_string(),
        gust(3).to_string(),
        "each variant its own realisation"
    );
    assert_eq!(gust(2), gust(2), "and the same one every time");
    assert_ne!(s.variant(2).id, s.variant(3).id);
    assert_ne!(
        s.variant(0).id,
        s.variant(4).id,
        "the profile is part of the id"
    );
    assert_eq!(s.variant(4).params.loading.load.factor(0.5), 1.05);
    // Without a reader, and with bad files, the error names the profile.
    let e = parse_study(text).unwrap_err().to_string();
    assert!(e.contains("axis[0].profiles[2].path"), "{e}");
    let bad = |csv: &'static str| {
        gearsweep::study::parse_study_with(text, &move |_| Ok(csv.to_string()))
            .unwrap_err()
            .to_string()
    };
    assert!(bad("time_s,factor\n0,1\n0,2\n").contains("times must increase"));
    assert!(bad("0,1\n").contains("at least two rows"));
    let e = err(&text.replace("intensity = 0.02", "intensity = -0.02"));
    assert!(
        e.contains("axis[0].profiles[1].intensity: must be greater than zero"),
        "{e}"
    );
    let e = err(&text.replace("kind = \"constant\"", "kind = \"steady\""));
    assert!(e.contains("unknown profile 'steady'"), "{e}");
}
