//! `gearsweep modes` and `gearsweep optimize` as a user meets them, and their bad input.

use crate::common;

use std::path::{Path, PathBuf};

use common::gearsweep;
use gearsweep::study::parse_study;
use polars::prelude::*;

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("gearsweep-design-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn modes_lists_the_crossings_and_draws_the_diagram() {
    let dir = scratch("modes");
    let o = gearsweep(&[
        "modes",
        "--speed-range",
        "780:900",
        "--stability-points",
        "7",
        "--json",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let crossings = v["campbell"]["crossings"].as_array().unwrap();
    // 2 f_m2 = 0.64 Hz/rpm x speed meets the 535.1 Hz mode at 836.1 rpm.
    let c = crossings
        .iter()
        .find(|c| c["description"] == "2f_m2 = f_n2")
        .expect("the seed's 2f_m2 crossing");
    assert!(
        (c["speed_rpm"].as_f64().unwrap() - 836.1).abs() < 0.1,
        "{c}"
    );
    assert_eq!(v["campbell"]["margin"]["margin"].as_f64().unwrap(), 0.0);
    assert_eq!(v["stability_scan"].as_array().unwrap().len(), 7);
    assert!(v["stability_scan"][0]["stable"].as_bool().unwrap());
    let png = std::fs::read(dir.join("campbell.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    assert!(dir.join("modes.json").exists());
}

#[test]
fn modes_rejects_a_reversed_speed_range() {
    let o = gearsweep(&["modes", "--speed-range", "900:800"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).starts_with("Error: speed range [900, 800]"),
        "{}",
        stderr(&o)
    );
}

fn optimization_study(dir: &Path, with_section: bool) -> PathBuf {
    let mut text = format!(
        r#"
[study]
name = "opt"
seed = 3

[[axis]]
key = "shaft2.stiffness"
from = 19.95e3
to = 79.8e3

[[axis]]
key = "mesh.stiffness"
from = 2.31e6
to = 9.24e6

[sampling]
method = "lhs"
samples = 60

[analysis]
steady_state = "periodic"
speed_range_rpm = [790.0, 850.0]

[output]
dir = "{}"
"#,
        dir.join("data").display()
    );
    if with_section {
        text.push_str(
            r#"
[optimize]
metric = "dynamic_factor_max"
surrogate = "quadratic"
resonance_margin = 0.04
harmonics = 3
refine_samples = 20

[[optimize.constraint]]
name = "mesh budget"
terms = { "mesh.stiffness" = 1.0 }
max = 8.0e6
"#,
        );
    }
    let path = dir.join(if with_section {
        "opt.toml"
    } else {
        "plain.toml"
    });
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn optimize_writes_the_optimum_its_candidates_and_a_plot() {
    let dir = scratch("optimize");
    let study = optimization_study(&dir, true);
    let s = study.to_str().unwrap();
    let o = gearsweep(&["optimize", s, "--quiet"]);
    assert_eq!(o.status.code(), Some(2), "before any run");
    assert!(stderr(&o).contains("run the study first"), "{}", stderr(&o));

    let o = gearsweep(&["run", s, "--quiet"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = gearsweep(&["optimize", s, "--quiet"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.starts_with("recommended (converged)"), "{stdout}");

    let out = dir.join("data").join("optimize");
    let v: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("optimum.json")).unwrap()).unwrap();
    let rec = &v["recommended"];
    let mesh = rec["design"]["mesh.stiffness"].as_f64().unwrap();
    assert!(
        (2.31e6..=8.0e6 * (1.0 + 1e-9)).contains(&mesh),
        "budget and bounds hold: {mesh}"
    );
    assert!(rec["resonance_margin"]["margin"].as_f64().unwrap() >= 0.04 - 1e-9);
    assert!(v["baseline"]["resonance_margin"].as_f64().unwrap() < 0.04);
    assert_eq!(rec["floquet"]["stable"], true);
    let t = rec["true"].as_f64().unwrap();
    let p = rec["predicted"].as_f64().unwrap();
    assert!(
        (t - p).abs() <= 0.05 * t + 1e-12,
        "converged means agreed: {p} vs {t}"
    );
    assert_eq!(
        rec["true_metrics"]["dynamic_factor_max"].as_f64().unwrap(),
        t
    );

    let c = ParquetReader::new(std::fs::File::open(out.join("candidates.parquet")).unwrap())
        .finish()
        .unwrap();
    for col in [
        "round",
        "rank",
        "shaft2.stiffness",
        "mesh.stiffness",
        "predicted",
        "true",
        "resonance_margin",
    ] {
        assert!(c.column(col).is_ok(), "column {col}");
    }
    assert!(c.height() >= 1);
    assert_eq!(
        &std::fs::read(out.join("parity.png")).unwrap()[1..4],
        b"PNG"
    );
}

#[test]
fn the_kriging_path_keeps_the_best_known_design_and_compares_with_a_brute_force() {
    let dir = scratch("kriging");
    let study = optimization_study(&dir, true);
    let text = std::fs::read_to_string(&study).unwrap();
    let text = text.replace(
        "refine_samples = 20\n",
        "refine_samples = 20\nbatch = 3\nmax_evaluations = 6\n",
    );
    std::fs::write(&study, text).unwrap();
    let s = study.to_str().unwrap();
    let o = gearsweep(&["run", s, "--quiet"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let bad = gearsweep(&["optimize", s, "--surrogate", "gp", "--quiet"]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(stderr(&bad).contains("--surrogate") && stderr(&bad).contains("kriging"));
    // The study's own dataset as the "brute force": the answer can only match or beat its
    // best feasible run, since the loop keeps every known design.
    let data = dir.join("data");
    let o = gearsweep(&[
        "optimize",
        s,
        "--surrogate",
        "kriging",
        "--compare",
        data.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = data.join("optimize");
    let v: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("optimum.json")).unwrap()).unwrap();
    assert_eq!(v["surrogate"], "kriging");
    assert_eq!(v["stop"], "budget");
    assert_eq!(v["kriging_rounds"].as_array().unwrap().len(), 2);
    let gap = v["brute_force"]["gap_percent"].as_f64().unwrap();
    assert!(
        gap <= 1e-9,
        "the answer is never worse than a known feasible run: {gap}"
    );
    assert_eq!(v["brute_force"]["loop_evaluations"], 6);
    let rec = &v["recommended"];
    assert!(rec["resonance_margin"]["margin"].as_f64().unwrap() >= 0.04 - 1e-9);
    let mesh = rec["design"]["mesh.stiffness"].as_f64().unwrap();
    assert!(mesh <= 8.0e6 * (1.0 + 1e-9), "budget holds: {mesh}");
    for png in ["history.png", "parity.png"] {
        assert_eq!(
            &std::fs::read(out.join(png)).unwrap()[1..4],
            b"PNG",
            "{png}"
        );
    }
    // A folder that is not a dataset: exit 2 before any run.
    let o = gearsweep(&["optimize", s, "--compare", dir.to_str().unwrap(), "--quiet"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--compare"), "{}", stderr(&o));
}

#[test]
fn optimize_needs_its_section() {
    let dir = scratch("nosection");
    let study = optimization_study(&dir, false);
    let o = gearsweep(&["optimize", study.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("has no [optimize] section"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn optimize_sections_are_validated_with_their_line() {
    let base = r#"[study]
name = "x"

[[axis]]
key = "shaft1.stiffness"
from = 4e3
to = 9e3

[[axis]]
key = "shaft2.damping"
values = [10.0, 20.0]

[sampling]
method = "lhs"
samples = 10

[optimize]
"#;
    let e = parse_study(&format!(
        "{base}metric = \"dynamic_factr_max\"\nvariables = [\"shaft1.stiffness\"]\n"
    ))
    .unwrap_err();
    assert_eq!(e.key, "optimize.metric");
    assert!(
        e.message.contains("did you mean 'dynamic_factor_max'"),
        "{e}"
    );
    assert_eq!(e.line, Some(18), "the metric's own line, not [optimize]'s");
    let e = parse_study(&format!("{base}variables = [\"shaft2.damping\"]\n")).unwrap_err();
    assert!(e.message.contains("not a sampled range axis"), "{e}");
    // A listed-values axis is a discrete design variable, which only Kriging takes: the
    // default takes it, the quadratic path refuses it.
    let quadratic = "surrogate = \"quadratic\"\nvariables = [\"shaft1.stiffness\"]\n";
    let e = parse_study(&format!("{base}{quadratic}")).unwrap_err();
    assert_eq!(e.key, "optimize.surrogate");
    assert!(e.message.contains("need surrogate = \"kriging\""), "{e}");
    let spec = parse_study(&format!("{base}surrogate = \"kriging\"\n"))
        .unwrap()
        .optimize
        .unwrap();
    assert_eq!(spec.discrete.len(), 1);
    assert_eq!(spec.discrete[0].levels.len(), 2);
    let default = parse_study(&format!("{base}variables = [\"shaft1.stiffness\"]\n"))
        .unwrap()
        .optimize
        .unwrap();
    assert_eq!(
        default.surrogate,
        gearsweep::optimize::SurrogateKind::Kriging
    );
    let one_axis = base.replace(
        "[[axis]]\nkey = \"shaft2.damping\"\nvalues = [10.0, 20.0]\n\n",
        "",
    );
    let e = parse_study(&format!("{one_axis}resonance_margin = 1.5\n")).unwrap_err();
    assert_eq!(e.key, "optimize.resonance_margin");
    // Spectra cannot be kept when the steady state comes from shooting.
    let periodic = one_axis.replace(
        "[optimize]\n",
        "[analysis]\nsteady_state = \"periodic\"\n\n[output]\nspectra = \"peaks\"\n",
    );
    let e = parse_study(&periodic).unwrap_err();
    assert_eq!(e.key, "output.spectra");
    assert!(parse_study(&periodic.replace("\"peaks\"", "\"none\"")).is_ok());
}

#[test]
fn the_api684_criterion_sets_its_separation_and_orders() {
    let base = "[study]\nname = \"a\"\n[[axis]]\nkey = \"shaft1.stiffness\"\nfrom = 4e3\nto = 9e3\n[sampling]\nmethod = \"lhs\"\nsamples = 10\n[optimize]\nvariables = [\"shaft1.stiffness\"]\n";
    let s = parse_study(&format!("{base}criterion = \"api684\"\n")).unwrap();
    let r = s.optimize.unwrap().resonance;
    assert_eq!(r.criterion, gearsweep::optimize::ResonanceCriterion::Api684);
    assert_eq!(r.margin, 0.10);
    assert_eq!(r.orders.shaft_orders, 2);
    assert!(
        r.excitations.iter().any(|e| e.order == "2f_r3"),
        "{:?}",
        r.excitations
    );
    let s = parse_study(base).unwrap();
    assert_eq!(s.optimize.unwrap().resonance.margin, 0.05);
    let e = parse_study(&format!(
        "{base}criterion = \"api684\"\nresonance_margin = 0.2\n"
    ))
    .unwrap_err();
    assert_eq!(e.key, "optimize.resonance_margin");
    assert_eq!(e.line, Some(13), "{e}");
    let e = parse_study(&format!("{base}criterion = \"api617\"\n")).unwrap_err();
    assert!(e.to_string().contains("api684"), "{e}");
}

#[test]
fn dynamic_factor_worst_is_a_metric_of_periodic_studies_only() {
    let base = "[study]\nname = \"w\"\n[[axis]]\nkey = \"shaft1.stiffness\"\nfrom = 4e3\nto = 9e3\n[sampling]\nmethod = \"lhs\"\nsamples = 10\n[optimize]\nvariables = [\"shaft1.stiffness\"]\nmetric = \"dynamic_factor_worst\"\n";
    let e = parse_study(base).unwrap_err();
    assert_eq!(e.key, "optimize.metric");
    assert!(e.message.contains("steady_state = \"periodic\""), "{e}");
    let periodic = format!("{base}[analysis]\nsteady_state = \"periodic\"\n");
    let s = parse_study(&periodic).unwrap();
    let metric = s.optimize.as_ref().unwrap().metric.clone();
    assert_eq!(metric.column(), "dynamic_factor_worst");
    // Its value is the row's worst over the attractors (for this linear gearbox, its orbit's).
    let row = gearsweep::variant_run::run_variant(&s, 0).row;
    assert_eq!(row.attractors, 1);
    assert_eq!(metric.of_row(&row), row.dynamic_factor_worst);
    assert_eq!(row.dynamic_factor_worst, row.dynamic_factor_max());
}
