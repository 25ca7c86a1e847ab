//! A study over backlash, run with `gearsweep run` and read back with Polars: nonlinear
//! shooting where a stable orbit exists, integration with the reason where none does, the
//! contact and speed-response columns; and the optimizer's range metric refused without a
//! speed response.

use crate::common;

use common::dataset::read;
use common::gearsweep;
use gearsweep::study::parse_study;
use polars::prelude::*;

fn f64s(df: &DataFrame, name: &str) -> Vec<f64> {
    df.column(name)
        .unwrap()
        .f64()
        .unwrap()
        .into_no_null_iter()
        .collect()
}

fn strs(df: &DataFrame, name: &str) -> Vec<String> {
    let col = df.column(name).unwrap().str().unwrap().clone();
    (0..col.len())
        .map(|i| col.get(i).unwrap_or("").to_string())
        .collect()
}

#[test]
fn backlash_variants_are_shot_or_integrated_with_their_contact_columns() {
    let dir = std::env::temp_dir().join(format!("gearsweep-backlash-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let study = dir.join("bl.toml");
    std::fs::write(
        &study,
        r#"
[study]
name = "bl"
[[axis]]
key = "mesh.backlash"
values = [0.0, 10e-6, 100e-6]
[simulation]
t_end = 3.0
[analysis]
steady_state = "periodic"
speed_range_rpm = [800.0, 840.0]
response_points = 4
[output]
spectra = "none"
"#,
    )
    .unwrap();
    let out = dir.join("out");
    let o = gearsweep(&[
        "run",
        study.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let df = read(&out.join("variants"));
    assert_eq!(strs(&df, "status"), ["ok", "ok", "ok"]);
    assert_eq!(
        strs(&df, "steady_method"),
        ["periodic", "periodic", "integrate"]
    );
    assert_eq!(
        strs(&df, "impact_1"),
        ["no_impact", "double_sided", "double_sided"]
    );
    let reason = strs(&df, "status_reason");
    assert!(
        reason[2].contains("no stable periodic orbit") && reason[2].contains("integrated instead"),
        "{}",
        reason[2]
    );
    let df1 = f64s(&df, "dynamic_factor_1");
    assert!(
        (df1[0] - 1.857).abs() < 1e-3 && (df1[1] - 2.070).abs() < 2e-3,
        "{df1:?}"
    );
    let apart = f64s(&df, "contact_loss_fraction_1");
    assert_eq!(apart[0], 0.0);
    assert!(apart[1] > 0.0 && apart[2] > apart[1], "{apart:?}");
    let orbits: Vec<u32> = df
        .column("periodic_orbits")
        .unwrap()
        .u32()
        .unwrap()
        .into_no_null_iter()
        .collect();
    assert_eq!(
        orbits[0], 0,
        "the linear variant is not shot by the nonlinear method"
    );
    assert!(orbits[1] >= 1);
    let events: Vec<u64> = df
        .column("events")
        .unwrap()
        .u64()
        .unwrap()
        .into_no_null_iter()
        .collect();
    assert!(events[1] > 0 && events[2] > 1000, "{events:?}");
    // The speed response over 800-840 rpm: every variant has a peak at least its
    // operating-point value (820 rpm is inside the range), where its orbit is stable.
    let peak = f64s(&df, "dynamic_factor_peak");
    let at = f64s(&df, "speed_at_peak_rpm");
    let df_max = f64s(&df, "dynamic_factor_max");
    for i in 0..2 {
        assert!(
            peak[i] >= df_max[i] - 1e-3,
            "variant {i}: peak {} < {}",
            peak[i],
            df_max[i]
        );
        assert!((800.0..=840.0).contains(&at[i]));
    }
    assert!(f64s(&df, "hysteresis_rpm").iter().all(|h| *h >= 0.0));
    // The peak's branch is named by its period; every variant traced at least one branch.
    let column = |name: &str| -> Vec<u32> {
        df.column(name)
            .unwrap()
            .u32()
            .unwrap()
            .into_no_null_iter()
            .collect()
    };
    assert!(
        column("peak_period_multiple").iter().all(|n| *n >= 1),
        "{:?}",
        column("peak_period_multiple")
    );
    assert!(column("response_branches").iter().all(|n| *n >= 1));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_range_metric_needs_a_speed_response() {
    let base = r#"
[study]
name = "o"
[[axis]]
key = "mesh.backlash"
from = 0.0
to = 50e-6
[sampling]
method = "lhs"
samples = 10
[analysis]
steady_state = "periodic"
speed_range_rpm = [800.0, 840.0]
"#;
    let without = format!("{base}[optimize]\nmetric = \"dynamic_factor_peak\"\n");
    let e = parse_study(&without).unwrap_err().to_string();
    assert!(e.contains("response_points"), "{e}");
    let with =
        format!("{base}response_points = 10\n[optimize]\nmetric = \"dynamic_factor_peak\"\n");
    let s = parse_study(&with).unwrap();
    assert_eq!(s.optimize.unwrap().metric.column(), "dynamic_factor_peak");
}

#[test]
fn check_says_what_the_speed_response_traces() {
    // `check` named the resonance margin's range but not the response run over it.
    let o = gearsweep(&["check", "studies/backlash.toml"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains(
            "speed response: 25 points over the range, period-doubled branches followed, no attractor search"
        ),
        "{text}"
    );
}
