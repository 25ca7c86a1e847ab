//! The command line as a user meets it: `simulate --json`, `--out`, and bad input.

use crate::common;

use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};

use common::gearsweep;

fn scratch(name: &str) -> PathBuf {
    static COUNTER: AtomicUsize = AtomicUsize::new(0);
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let dir = std::env::temp_dir().join(format!("gearsweep-cli-{}-{n}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

#[test]
fn simulate_json_on_the_seed_preset() {
    let out = gearsweep(&["simulate", "--preset", "seed", "--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("one JSON object");
    assert_eq!(v["status"], "ok");
    let fn_hz: Vec<f64> = serde_json::from_value(v["natural_frequencies_hz"].clone()).unwrap();
    assert_eq!(fn_hz.len(), 5, "rigid-body mode excluded");
    assert!(fn_hz.windows(2).all(|w| w[0] < w[1]));
    assert_eq!(v["damping_ratios"].as_array().unwrap().len(), 5);
    let fm: Vec<f64> = serde_json::from_value(v["mesh_frequencies_hz"].clone()).unwrap();
    assert!((fm[0] - 437.3333).abs() < 1e-3 && (fm[1] - 262.4).abs() < 1e-9);
    let names: Vec<&str> = v["characteristic_frequencies"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["name"].as_str().unwrap())
        .collect();
    for n in [
        "f_r1", "f_r2", "f_r3", "f_m1", "f_m2", "2f_m1", "f_ap1", "f_ap2", "f_tr1", "f_tr2",
    ] {
        assert!(names.contains(&n), "{n} missing from {names:?}");
    }
    let peaks = v["peaks"].as_array().unwrap();
    assert!(peaks.len() > 5);
    let rel: Vec<f64> = peaks
        .iter()
        .map(|p| p["rel_amplitude"].as_f64().unwrap())
        .collect();
    assert!(rel.windows(2).all(|w| w[0] >= w[1]), "largest first");
    assert_eq!(rel[0], 1.0);
    assert_eq!(peaks[0]["label"], "2f_m2");
    assert!(
        peaks[0]["freq_hz"].as_f64().unwrap() > 524.0
            && peaks[0]["freq_hz"].as_f64().unwrap() < 525.6
    );
    let solver = &v["solver"];
    // `auto` propagates the seed exactly: one period's eleven columns integrated together by
    // DOP853 (twelve stages an attempt, three more for an accepted step's interpolant, two
    // to start), each joint evaluation counted once per column.
    assert_eq!(solver["method"], "transition");
    let count = |k: &str| solver[k].as_u64().unwrap();
    assert!(count("steps") > 100);
    let attempts = count("steps") + count("rejected_steps");
    assert_eq!(
        count("rhs_evals"),
        11 * (12 * attempts + 3 * count("steps") + 2)
    );
    assert!(solver["wall_s"].as_f64().unwrap() > 0.0);
    assert_eq!(v["parameters"]["mesh1.kv_ratio"], 0.2);
    assert!(v["notes"]
        .as_array()
        .unwrap()
        .iter()
        .any(|n| n.as_str().unwrap().contains("kv = 0.2 km")));
}

#[test]
fn simulate_out_writes_spectrum_series_and_plots() {
    let dir = scratch("out");
    let out = gearsweep(&[
        "simulate",
        "--t-end",
        "2",
        "--method",
        "bdf",
        "--signal",
        "mesh1.force",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let spectrum = std::fs::read_to_string(dir.join("spectrum.csv")).unwrap();
    assert_eq!(spectrum.lines().count(), 1 + 8192 / 2 + 1);
    assert!(spectrum.starts_with("freq_hz,amplitude,rel_amplitude"));
    let series = std::fs::read_to_string(dir.join("timeseries.csv")).unwrap();
    assert_eq!(series.lines().count(), 1 + 8192);
    assert!(series.starts_with("t_s,mesh1.force_N"));
    for png in ["spectrum_0-1500Hz.png", "spectrum_0-500Hz.png"] {
        let bytes = std::fs::read(dir.join(png)).unwrap();
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{png}");
        assert!(bytes.len() > 20_000, "{png} has content");
    }
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("report.json")).unwrap()).unwrap();
    assert_eq!(report["solver"]["method"], "bdf");
    assert_eq!(report["signal"]["name"], "mesh1.force");
    // No temporary files are left behind.
    assert!(std::fs::read_dir(&dir).unwrap().all(|e| !e
        .unwrap()
        .file_name()
        .to_string_lossy()
        .starts_with(".partial")));
    let _ = std::fs::remove_dir_all(&dir);
}

/// Runs a bad command: exit code 2, an `Error:` line containing `needle`, nothing written.
fn rejects(args: &[&str], needle: &str) {
    let dir = scratch("bad");
    let mut all: Vec<&str> = args.to_vec();
    let d = dir.to_str().unwrap().to_string();
    all.extend(["--out", &d]);
    let out = gearsweep(&all);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
    assert!(stderr.starts_with("Error: "), "{stderr}");
    assert!(
        stderr.contains(needle),
        "{args:?}: expected '{needle}' in {stderr}"
    );
    assert!(!dir.exists(), "{args:?} wrote {}", dir.display());
    assert!(out.stdout.is_empty());
}

#[test]
fn an_unknown_key_lists_the_valid_ones() {
    rejects(
        &["simulate", "--set", "shaft1.stifness=9000"],
        "did you mean 'shaft1.stiffness'",
    );
    rejects(
        &["simulate", "--set", "gearbox.colour=3"],
        "valid keys: module_mm, teeth.pinion1",
    );
}

#[test]
fn a_non_number_is_rejected() {
    rejects(
        &["simulate", "--set", "shaft1.stiffness=stiff"],
        "shaft1.stiffness: 'stiff' is not a finite number",
    );
    rejects(
        &["simulate", "--set", "shaft1.stiffness=nan"],
        "not a finite number",
    );
    rejects(
        &["simulate", "--set", "shaft1.stiffness"],
        "is not KEY=VALUE",
    );
    rejects(&["simulate", "--rtol", "tight"], "invalid value 'tight'");
}

#[test]
fn non_physical_values_are_rejected() {
    rejects(
        &["simulate", "--set", "inertia.load=0"],
        "inertia.load = 0 is not physical: it must be greater than zero",
    );
    rejects(
        &["simulate", "--set", "inertia.driver=-7.5e-3"],
        "inertia.driver = -0.0075 is not physical",
    );
    rejects(
        &["simulate", "--set", "shaft3.stiffness=-1"],
        "shaft3.stiffness",
    );
    rejects(
        &["simulate", "--set", "teeth.gear2=0"],
        "teeth.gear2 = 0 is not physical: it must be a whole number of teeth",
    );
    rejects(
        &["simulate", "--set", "teeth.pinion1=31.5"],
        "teeth.pinion1 = 31.5",
    );
    rejects(
        &["simulate", "--set", "mesh.kv_ratio=1.2"],
        "mesh1.kv_ratio = 1.2 is not physical",
    );
    rejects(&["simulate", "--rtol", "0"], "rtol = 0 is not allowed");
}

#[test]
fn an_fft_longer_than_the_steady_window_is_rejected() {
    rejects(
        &["simulate", "--t-end", "0.3"],
        "nfft = 8192 samples at 20000 Hz needs 0.4096 s",
    );
    rejects(
        &["simulate", "--t-end", "1", "--t-settle", "0.8"],
        "lengthen t_end, shorten t_settle or lower nfft",
    );
}

#[test]
fn other_bad_choices_are_named() {
    // Named choices are parsed by clap from the enum's declaration: the message lists the
    // possible values and the near miss.
    rejects(
        &["simulate", "--method", "rk4"],
        "invalid value 'rk4' for '--method <METHOD>'",
    );
    rejects(
        &["simulate", "--method", "rk4"],
        "[possible values: rk45, bdf, dop853, transition, auto]",
    );
    rejects(
        &["simulate", "--method", "rk4"],
        "a similar value exists: 'rk45'",
    );
    rejects(
        &["simulate", "--mesh-shape", "contact-length"],
        "[possible values: sinusoid, rectangular, contact_length]",
    );
    rejects(
        &["simulate", "--signal", "speed.lod"],
        "did you mean 'speed.load'",
    );
    rejects(
        &["simulate", "--preset", "diehl"],
        "invalid value 'diehl' for '--preset <PRESET>'",
    );
}

#[test]
fn an_unstable_variant_exits_3_with_its_report() {
    let dir = scratch("unstable");
    let out = gearsweep(&[
        "simulate",
        "--set",
        "mesh.kv_ratio=0.3",
        "--set",
        "speed_rpm=1074",
        "--t-end",
        "2",
        "--json",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(
        out.status.code(),
        Some(3),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["status"], "unstable");
    assert!(v["status_reason"]
        .as_str()
        .unwrap()
        .contains("by more than 100x"));
    assert!(v["peaks"].as_array().unwrap().is_empty());
    assert!(dir.join("report.json").exists() && dir.join("timeseries.csv").exists());
    assert!(
        !dir.join("spectrum.csv").exists(),
        "no spectrum of a diverged response"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn keys_lists_every_canonical_key() {
    let out = gearsweep(&["keys"]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    for k in [
        "module_mm",
        "teeth.gear2",
        "inertia.load",
        "shaft3.damping",
        "mesh2.kv_ratio",
        "mesh.stiffness",
        "speed_rpm",
        "power_w",
    ] {
        assert!(text.contains(k), "{k}");
    }
}

#[test]
fn response_and_orbits_refuse_what_they_cannot_do() {
    rejects(&["response", "--points", "1"], "--points 1 is outside");
    rejects(&["response", "--speed-range", "900:800"], "speed range");
    rejects(&["response", "--sweep-time=-1"], "--sweep-time");
    rejects(
        &["response", "--max-period", "0"],
        "--max-period 0 is outside [1, 8]",
    );
    rejects(
        &["response", "--search-points", "101"],
        "--search-points 101 is above 100",
    );
    rejects(
        &[
            "response",
            "--set",
            "mesh.backlash=1e-5",
            "--mesh-phase",
            "rotation",
        ],
        "periodic system",
    );
    rejects(&["simulate", "--orbits"], "--orbits needs backlash");
}

#[test]
fn response_json_holds_the_branch_and_both_sweeps() {
    let out = gearsweep(&[
        "response",
        "--set",
        "mesh.backlash=20e-6",
        "--speed-range",
        "810:830",
        "--points",
        "4",
        "--sweep-time",
        "0.5",
        "--search-points",
        "0",
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let primary = &v["branches"][0];
    assert_eq!(primary["origin"]["source"].as_str(), Some("primary"));
    assert_eq!(primary["period_multiple"].as_u64(), Some(1));
    assert_eq!(v["branch_at_peak"].as_u64().map(|_| ()), Some(()));
    let branch = primary["points"].as_array().unwrap();
    assert!(branch.len() >= 4, "{} points", branch.len());
    let first = branch[0]["speed_rpm"].as_f64().unwrap();
    assert!((first - 810.0).abs() < 1e-9);
    assert!(branch
        .iter()
        .all(|p| p["dynamic_factor"][0].as_f64().unwrap() > 1.0));
    assert_eq!(v["backlash_m"][0].as_f64(), Some(20e-6));
    for sweep in ["run_up", "run_down"] {
        assert!(
            !v[sweep]["points"].as_array().unwrap().is_empty(),
            "{sweep}"
        );
    }
    assert!(primary["end"]["kind"].as_str() == Some("completed"));
    // Each sweep bin names the branch it was on, or null.
    let bins = v["run_up"]["points"].as_array().unwrap();
    assert!(bins
        .iter()
        .all(|p| p["branch"].is_null() || p["branch"].as_u64().is_some()));
}
