//! Every command keeps the dataset's guarantees (issue 25): the defects found when
//! `optimize`, `--tell`, `report`, `slurm`, `intervals` and the printing commands each read
//! and wrote folders their own way. Each test runs the binary; `GEARSWEEP_BIN` may name an
//! older build, to see a test fail before its fix.

use crate::common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use common::{bin, gearsweep, stderr};

fn scratch(name: &str) -> PathBuf {
    common::scratch("cmds", name)
}

fn refused(o: &Output, needle: &str) {
    assert_eq!(o.status.code(), Some(2), "{}", stderr(o));
    assert!(stderr(o).starts_with("Error: "), "{}", stderr(o));
    assert!(
        stderr(o).contains(needle),
        "wanted '{needle}' in: {}",
        stderr(o)
    );
}

fn ok(o: &Output) {
    assert!(o.status.success(), "{}", stderr(o));
}

/// A two-variable Kriging study of short periodic runs; `extra` lands in [optimize].
fn study(dir: &Path, kv: f64, margin: f64, extra: &str) -> PathBuf {
    let text = format!(
        r#"
[study]
name = "cmds"
seed = 3

[base.set]
"mesh.kv_ratio" = {kv}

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
samples = 24

[analysis]
steady_state = "periodic"
speed_range_rpm = [790.0, 850.0]

[optimize]
metric = "dynamic_factor_max"
surrogate = "kriging"
batch = 3
max_evaluations = 6
resonance_margin = {margin}
harmonics = 3
{extra}

[output]
dir = "{}"
"#,
        dir.join("data").display()
    );
    let path = dir.join("study.toml");
    std::fs::write(&path, text).unwrap();
    path
}

/// Runs `args` and waits at most `limit`; a hang fails the test instead of stalling it.
fn within(args: &[&str], limit: Duration) -> Output {
    let mut child = Command::new(bin())
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let started = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if started.elapsed() > limit {
            child.kill().unwrap();
            panic!("gearsweep {args:?} still running after {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    child.wait_with_output().unwrap()
}

fn partials(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .map(|r| {
            r.flatten()
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .collect::<Vec<String>>()
        })
        .unwrap_or_default()
        .into_iter()
        .filter(|n: &String| n.starts_with(".partial-"))
        .collect()
}

#[test]
fn optimize_refuses_the_dataset_of_the_study_before_an_edit() {
    let dir = scratch("edited");
    let s = study(&dir, 0.2, 0.04, "");
    ok(&gearsweep(&["run", s.to_str().unwrap(), "--quiet"]));
    study(&dir, 0.35, 0.04, "");
    let o = gearsweep(&["optimize", s.to_str().unwrap(), "--quiet"]);
    refused(&o, "another study");
    assert!(!dir.join("data/optimize/optimum.json").exists());
    // --compare takes only a brute force of the same gearbox.
    let o = gearsweep(&[
        "optimize",
        s.to_str().unwrap(),
        "--compare",
        dir.join("data").to_str().unwrap(),
        "--quiet",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
}

#[test]
fn no_feasible_candidate_ends_without_a_hang_or_a_panic() {
    let dir = scratch("infeasible");
    let s = study(&dir, 0.2, 0.3, "");
    ok(&gearsweep(&["run", s.to_str().unwrap(), "--quiet"]));
    let o = within(
        &["optimize", s.to_str().unwrap(), "--quiet"],
        Duration::from_secs(300),
    );
    // Written, but no design to recommend: the optimization's own failure, exit 3.
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    assert!(stderr(&o).contains("no feasible design"), "{}", stderr(&o));
    let out = dir.join("data/optimize");
    assert!(out.join("optimum.json").exists(), "{}", stderr(&o));
    assert!(std::fs::metadata(out.join("parity.png")).unwrap().len() > 1000);
    assert!(partials(&out).is_empty(), "{:?}", partials(&out));
    // The quadratic surrogate ends the same way (it exited 2 and wrote nothing): one outcome
    // for both surrogates (issue 40).
    let quadratic = dir.join("quadratic");
    let o = within(
        &[
            "optimize",
            s.to_str().unwrap(),
            "--surrogate",
            "quadratic",
            "--out",
            quadratic.to_str().unwrap(),
            "--quiet",
        ],
        Duration::from_secs(300),
    );
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    assert!(stderr(&o).contains("no feasible design"), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("lower resonance_margin"),
        "{}",
        stderr(&o)
    );
    let optimum: serde_json::Value =
        serde_json::from_slice(&std::fs::read(quadratic.join("optimum.json")).unwrap()).unwrap();
    assert!(optimum["recommended"].is_null(), "{optimum}");
}

#[test]
fn a_state_under_tolerances_reads_back() {
    let dir = scratch("robust");
    let tol = "[optimize.tolerances]\nsamples = 4\nspread.\"shaft2.stiffness\" = { normal = 0.05 }";
    let s = study(&dir, 0.2, 0.04, tol);
    ok(&gearsweep(&["run", s.to_str().unwrap(), "--quiet"]));
    let steps = dir.join("steps");
    let st = steps.to_str().unwrap();
    ok(&gearsweep(&[
        "optimize",
        s.to_str().unwrap(),
        "--ask",
        "3",
        "--out",
        st,
        "--quiet",
    ]));
    // Asking again reads the state (the start round's mean is NaN).
    ok(&gearsweep(&[
        "optimize",
        s.to_str().unwrap(),
        "--ask",
        "3",
        "--out",
        st,
        "--quiet",
    ]));
}

#[test]
fn tell_takes_only_the_round_s_own_results_and_the_loop_s_batch() {
    let dir = scratch("tell");
    let s = study(&dir, 0.2, 0.04, "");
    let ss = s.to_str().unwrap();
    ok(&gearsweep(&["run", ss, "--quiet"]));
    let steps = dir.join("steps");
    let st = steps.to_str().unwrap();
    // The README's `--ask 8` on a study of batch 3: --tell goes on with 8.
    ok(&gearsweep(&[
        "optimize", ss, "--ask", "8", "--out", st, "--quiet",
    ]));
    let round = steps.join("round-1.toml");
    let text = std::fs::read_to_string(&round).unwrap();
    // An edit that changes the round's rows (its seed) makes its results another study's.
    assert!(text.contains("seed = 3"), "{text}");
    std::fs::write(&round, text.replace("seed = 3", "seed = 4")).unwrap();
    ok(&gearsweep(&["run", round.to_str().unwrap(), "--quiet"]));
    refused(
        &gearsweep(&["optimize", ss, "--tell", st, "--quiet"]),
        "edited",
    );
    std::fs::write(&round, &text).unwrap();
    let _ = std::fs::remove_dir_all(steps.join("round-1"));
    // Another study's dataset copied into the round's folder.
    let copy = |from: &Path, to: &Path| {
        let o = Command::new("cp")
            .arg("-r")
            .arg(from)
            .arg(to)
            .output()
            .unwrap();
        assert!(o.status.success());
    };
    copy(&dir.join("data"), &steps.join("round-1"));
    refused(
        &gearsweep(&["optimize", ss, "--tell", st, "--quiet"]),
        "another study",
    );
    let _ = std::fs::remove_dir_all(steps.join("round-1"));
    // A comment changes no row: the round is still the one asked (issue 40).
    std::fs::write(&round, format!("{text}\n# run on the cluster\n")).unwrap();
    ok(&gearsweep(&["run", round.to_str().unwrap(), "--quiet"]));
    ok(&gearsweep(&["optimize", ss, "--tell", st, "--quiet"]));
    // The round used up the budget: the loop has its answer.
    assert!(steps.join("optimum.json").exists());
}

#[test]
fn a_fresh_optimization_never_discards_an_unfinished_one() {
    let dir = scratch("unfinished");
    let s = study(&dir, 0.2, 0.04, "");
    let ss = s.to_str().unwrap();
    ok(&gearsweep(&["run", ss, "--quiet"]));
    let steps = dir.join("steps");
    let st = steps.to_str().unwrap();
    ok(&gearsweep(&[
        "optimize", ss, "--ask", "3", "--out", st, "--quiet",
    ]));
    let state = std::fs::read(steps.join("state.json")).unwrap();
    refused(
        &gearsweep(&["optimize", ss, "--out", st, "--quiet"]),
        "--resume",
    );
    assert_eq!(std::fs::read(steps.join("state.json")).unwrap(), state);
    // Another --ask N while a round is asked and not told is refused; once told, any N.
    refused(
        &gearsweep(&["optimize", ss, "--ask", "5", "--out", st, "--quiet"]),
        "not yet told",
    );
}

#[test]
fn a_quadratic_run_over_a_kriging_folder_leaves_none_of_its_files() {
    let dir = scratch("replace");
    let s = study(&dir, 0.2, 0.04, "");
    let ss = s.to_str().unwrap();
    ok(&gearsweep(&["run", ss, "--quiet"]));
    ok(&gearsweep(&["optimize", ss, "--quiet"]));
    let out = dir.join("data/optimize");
    assert!(out.join("history.png").exists() && out.join("state.json").exists());
    ok(&gearsweep(&[
        "optimize",
        ss,
        "--surrogate",
        "quadratic",
        "--quiet",
    ]));
    assert!(out.join("optimum.json").exists());
    assert!(!out.join("history.png").exists());
    assert!(!out.join("state.json").exists());
}

/// A small grid study for the commands that read datasets (no optimization).
fn grid(dir: &Path) -> PathBuf {
    let text = r#"
[study]
name = "grid"
[[axis]]
key = "shaft1.stiffness"
values = [7000.0, 8200.0, 9000.0, 9900.0]
[simulation]
t_end = 0.2
nfft = 1024
[output]
chunk_size = 1
spectra = "peaks"
"#;
    let path = dir.join("grid.toml");
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn report_reads_a_merged_sharded_dataset_and_says_when_one_is_incomplete() {
    let dir = scratch("report");
    let g = grid(&dir);
    let out = dir.join("out");
    let (gs, os) = (g.to_str().unwrap(), out.to_str().unwrap());
    for shard in ["0/2", "1/2"] {
        ok(&gearsweep(&[
            "run", gs, "--out", os, "--shard", shard, "--quiet",
        ]));
    }
    refused(&gearsweep(&["report", os]), "gearsweep merge");
    ok(&gearsweep(&["merge", os]));
    ok(&gearsweep(&["report", os]));
    let page = std::fs::read_to_string(out.join("report/index.html")).unwrap();
    assert!(
        page.contains("merged from 2 shards"),
        "the page says what it shows"
    );
    // A run stopped before its last chunk (its last part lost): the page says so.
    let part = dir.join("part");
    ok(&gearsweep(&[
        "run",
        gs,
        "--out",
        part.to_str().unwrap(),
        "--quiet",
    ]));
    std::fs::remove_file(part.join("variants/part-000000000003.parquet")).unwrap();
    ok(&gearsweep(&["report", part.to_str().unwrap()]));
    let page = std::fs::read_to_string(part.join("report/index.html")).unwrap();
    assert!(
        page.contains("This dataset is incomplete"),
        "no note of the missing variants"
    );
}

#[test]
fn report_open_says_when_the_browser_could_not_be_started() {
    use std::os::unix::fs::PermissionsExt as _;
    let dir = scratch("open");
    let g = grid(&dir);
    let out = dir.join("out");
    let os = out.to_str().unwrap();
    ok(&gearsweep(&[
        "run",
        g.to_str().unwrap(),
        "--out",
        os,
        "--quiet",
    ]));
    // An xdg-open that fails, first on the PATH.
    let bin = dir.join("bin");
    std::fs::create_dir_all(&bin).unwrap();
    let opener = bin.join("xdg-open");
    std::fs::write(&opener, "#!/bin/sh\nexit 4\n").unwrap();
    std::fs::set_permissions(&opener, std::fs::Permissions::from_mode(0o755)).unwrap();
    let path = format!(
        "{}:{}",
        bin.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let o = std::process::Command::new(common::bin())
        .args(["report", os, "--open"])
        .env("PATH", path)
        .output()
        .unwrap();
    ok(&o);
    let err = stderr(&o);
    assert!(
        err.contains("xdg-open failed") && err.contains("open "),
        "{err}"
    );
    assert!(!err.contains("opened"), "{err}");
}

#[test]
fn report_never_writes_through_a_planted_link() {
    let dir = scratch("link");
    let g = grid(&dir);
    let out = dir.join("out");
    ok(&gearsweep(&[
        "run",
        g.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]));
    let foreign = dir.join("foreign");
    std::fs::create_dir_all(&foreign).unwrap();
    std::fs::write(foreign.join("index.html"), "precious").unwrap();
    std::os::unix::fs::symlink(&foreign, out.join("report")).unwrap();
    refused(
        &gearsweep(&["report", out.to_str().unwrap()]),
        "symbolic link",
    );
    assert_eq!(
        std::fs::read_to_string(foreign.join("index.html")).unwrap(),
        "precious"
    );
}

#[test]
fn a_closed_stdout_loses_no_output_file() {
    let dir = scratch("pipe");
    let out = dir.join("sim");
    let script = format!(
        "'{}' simulate --t-end 0.5 --out '{}' | head -c 1 > /dev/null",
        bin(),
        out.display()
    );
    let o = Command::new("sh").arg("-c").arg(&script).output().unwrap();
    assert!(o.status.success());
    assert!(out.join("report.json").exists(), "{}", stderr(&o));
    assert!(!stderr(&o).contains("panicked"), "{}", stderr(&o));
}

#[test]
fn slurm_refuses_arrays_certain_to_fail() {
    let dir = scratch("slurm");
    let g = grid(&dir);
    let gs = g.to_str().unwrap();
    let out = dir.join("out");
    let os = out.to_str().unwrap();
    refused(
        &gearsweep(&[
            "slurm",
            gs,
            "--tasks",
            "2",
            "--cpus-per-task",
            "100000",
            "--out",
            os,
        ]),
        "--cpus-per-task",
    );
    refused(
        &gearsweep(&["slurm", gs, "--tasks", "2", "--time=-5", "--out", os]),
        "--time",
    );
    ok(&gearsweep(&["run", gs, "--out", os, "--quiet"]));
    refused(
        &gearsweep(&["slurm", gs, "--tasks", "2", "--out", os]),
        "unsharded",
    );
    let foreign = dir.join("foreign");
    std::fs::create_dir_all(&foreign).unwrap();
    std::fs::write(foreign.join("notes.txt"), "mine").unwrap();
    refused(
        &gearsweep(&[
            "slurm",
            gs,
            "--tasks",
            "2",
            "--out",
            foreign.to_str().unwrap(),
        ]),
        "notes.txt",
    );
    assert!(!foreign.join("slurm").exists());
}

#[test]
fn check_refuses_what_optimize_would_fail_on_late() {
    let dir = scratch("costs");
    let base = "objectives = [\"dynamic_factor_max\", \"stiffness\"]\n[[optimize.cost]]\nname = \"{name}\"\nterms = {{ \"shaft2.stiffness\" = {a} }}";
    let s = study(
        &dir,
        0.2,
        0.04,
        &base
            .replace("{name}", "stiffness")
            .replace("{a}", "1e308")
            .replace("{{", "{")
            .replace("}}", "}"),
    );
    refused(&gearsweep(&["check", s.to_str().unwrap()]), "coefficient");
    let named = base
        .replace("{name}", "dynamic_factor_max")
        .replace("{a}", "1.0")
        .replace("{{", "{")
        .replace("}}", "}")
        .replace("\"stiffness\"]", "\"dynamic_factor_max\"]");
    let s = study(&dir, 0.2, 0.04, &named);
    let o = gearsweep(&["check", s.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
}

#[test]
fn intervals_refuse_an_alias_beside_its_own_mesh() {
    let o = gearsweep(&["intervals", "--vary", "mesh.stiffness,mesh1.stiffness"]);
    refused(&o, "overlap");
    let dir = scratch("intervals");
    let text = "[study]\nname = \"i\"\n[[axis]]\nkey = \"shaft1.stiffness\"\nvalues = [7000.0]\n[intervals]\nvary = [\"mesh.stiffness\", \"mesh1.stiffness\"]\n";
    std::fs::write(dir.join("i.toml"), text).unwrap();
    refused(
        &gearsweep(&["check", dir.join("i.toml").to_str().unwrap()]),
        "overlaps",
    );
}

#[test]
fn a_setting_given_twice_is_refused_not_silently_dropped() {
    let o = gearsweep(&[
        "intervals",
        "--vary",
        "mesh1.stiffness",
        "--range",
        "mesh1.stiffness=1e6:2e7",
        "--range",
        "mesh1.stiffness=2e6:3e7",
    ]);
    refused(&o, "given twice");
}

#[test]
fn an_infinite_margin_is_written_as_a_number_json_can_read_back() {
    // No mode carries all of its strain energy in the meshes: no mode counts, the margin is
    // infinite (JSON's null said nothing of that).
    let o = gearsweep(&["modes", "--json", "--critical-energy", "1"]);
    ok(&o);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(
        v["critical_margin"]["margin"], "inf",
        "{}",
        v["critical_margin"]
    );
}

#[test]
fn optimum_json_gives_each_key_of_a_tooth_pair_its_number() {
    let dir = scratch("pair");
    let text = format!(
        r#"
[study]
name = "pair"
seed = 5
[[axis]]
keys = ["teeth.pinion1", "teeth.gear1"]
values = [[32, 80], [40, 100]]
[[axis]]
key = "mesh.stiffness"
from = 2.31e6
to = 9.24e6
[sampling]
method = "lhs"
samples = 16
[analysis]
steady_state = "periodic"
speed_range_rpm = [790.0, 850.0]
[optimize]
metric = "dynamic_factor_max"
surrogate = "kriging"
batch = 2
max_evaluations = 2
resonance_margin = 0.02
harmonics = 3
[output]
dir = "{}"
"#,
        dir.join("data").display()
    );
    let s = dir.join("pair.toml");
    std::fs::write(&s, text).unwrap();
    ok(&gearsweep(&["run", s.to_str().unwrap(), "--quiet"]));
    ok(&gearsweep(&["optimize", s.to_str().unwrap(), "--quiet"]));
    let v: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("data/optimize/optimum.json")).unwrap())
            .unwrap();
    let design = &v["recommended"]["design"];
    let (p, g) = (
        design["teeth.pinion1"].as_f64(),
        design["teeth.gear1"].as_f64(),
    );
    assert!(
        matches!((p, g), (Some(32.0), Some(80.0)) | (Some(40.0), Some(100.0))),
        "{design}"
    );
    let label = v["recommended"]["levels"]["teeth.pinion1+teeth.gear1"]
        .as_str()
        .unwrap();
    assert_eq!(label, format!("{}/{}", p.unwrap(), g.unwrap()));
}

#[test]
fn one_motion_found_from_two_starts_is_one_orbit() {
    // Backlash too small to open: the teeth never part, so there is one periodic motion,
    // whichever start Newton came from (a rigid rotation of the train separates the starts).
    let o = gearsweep(&[
        "simulate",
        "--set",
        "mesh.backlash=1e-12",
        "--orbits",
        "--t-end",
        "0.5",
        "--json",
    ]);
    ok(&o);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let orbits = v["periodic_orbits"]["orbits"].as_array().unwrap();
    assert_eq!(orbits.len(), 1, "{}", v["periodic_orbits"]["attempts"]);
}

#[test]
fn check_describes_a_kriging_study_with_its_own_settings_and_discrete_variables() {
    let study = format!("{}/studies/optimize-teeth.toml", env!("CARGO_MANIFEST_DIR"));
    let o = gearsweep(&["check", &study]);
    ok(&o);
    let text = String::from_utf8_lossy(&o.stdout);
    let line = text.lines().find(|l| l.starts_with("optimize:")).unwrap();
    assert!(line.contains("Kriging EGO, batches of 4"), "{line}");
    assert!(line.contains("teeth.pinion1+teeth.gear1 {24/60"), "{line}");
    assert!(!line.contains("quadratic"), "{line}");
}

#[test]
fn check_refuses_settings_run_would_refuse_or_ignore() {
    let dir = scratch("check");
    let axis =
        "[study]\nname = \"c\"\n[[axis]]\nkey = \"shaft1.stiffness\"\nfrom = 5000.0\nto = 9000.0\n";
    let cases = [
        (
            "[sampling]\nmethod = \"saltelli\"\nsamples = 8\nlevels = 4\n",
            "sampling.levels",
        ),
        (
            "[sampling]\nmethod = \"lhs\"\nsamples = 4\n[analysis]\nspeed_range_rpm = [820.0, 820.0]\nresponse_points = 8\n[base.set]\n\"mesh.backlash\" = 5e-5\n",
            "range of speeds",
        ),
        (
            "[sampling]\nmethod = \"lhs\"\nsamples = 4\n[base]\ndriver = \"induction_motor\"\n[analysis]\nspeed_range_rpm = [700.0, 900.0]\nresponse_points = 8\n",
            "analysis.response_points: a speed response needs the periodic form",
        ),
        (
            "[sampling]\nmethod = \"lhs\"\nsamples = 4\n[analysis]\nspeed_range_rpm = [700.0, 900.0]\nresponse_search_points = 3\n[base.set]\n\"mesh.backlash\" = 5e-5\n",
            "analysis.response_search_points: searches the speed response: set analysis.response_points too",
        ),
        (
            "[sampling]\nmethod = \"lhs\"\nsamples = 4\n[analysis]\nspeed_range_rpm = [700.0, 900.0]\nresponse_points = 8\nresponse_search_points = 101\n[base.set]\n\"mesh.backlash\" = 5e-5\n",
            "analysis.response_search_points: 101 is above 100",
        ),
    ];
    for (i, (extra, needle)) in cases.iter().enumerate() {
        let path = dir.join(format!("c{i}.toml"));
        std::fs::write(&path, format!("{axis}{extra}")).unwrap();
        refused(&gearsweep(&["check", path.to_str().unwrap()]), needle);
    }
    let spread = "[optimize.tolerances]\nsamples = 4\nspread.\"mesh.stiffness\" = { normal = 0.05 }\nspread.\"mesh1.stiffness\" = { normal = 0.05 }";
    let s = study(&dir, 0.2, 0.04, spread);
    refused(&gearsweep(&["check", s.to_str().unwrap()]), "overlaps");
    let unused =
        "[optimize.tolerances]\nsamples = 4\nspread.\"driver.rated_slip\" = { normal = 0.05 }";
    let s = study(&dir, 0.2, 0.04, unused);
    refused(
        &gearsweep(&["check", s.to_str().unwrap()]),
        "driver.rated_slip has no effect in this study",
    );
    // A spread is relative to the value: the seed's backlash is 0, so scattering it changed
    // nothing, and check passed it (issue 40).
    let zero = "[optimize.tolerances]\nsamples = 4\nspread.\"mesh1.backlash\" = { normal = 0.05 }";
    let s = study(&dir, 0.2, 0.04, zero);
    refused(
        &gearsweep(&["check", s.to_str().unwrap()]),
        "mesh1.backlash is 0 in this study's base and no design variable moves it",
    );
}

#[test]
fn sensitivity_skips_a_default_metric_that_has_no_value_and_refuses_a_named_one() {
    let dir = scratch("undefined");
    // No mode carries all of its energy in the meshes: the critical margin is infinite in
    // every row, so it has no indices (its rows did not fail).
    let text = format!(
        "[study]\nname = \"u\"\n[[axis]]\nkey = \"shaft1.stiffness\"\nfrom = 5000.0\nto = 9000.0\n[[axis]]\nkey = \"shaft2.stiffness\"\nfrom = 30000.0\nto = 50000.0\n[sampling]\nmethod = \"saltelli\"\nsamples = 8\n[simulation]\nt_end = 0.3\nnfft = 1024\n[analysis]\ncritical_energy = 1.0\n[output]\ndir = \"{}\"\n",
        dir.join("data").display()
    );
    let s = dir.join("u.toml");
    std::fs::write(&s, text).unwrap();
    let ss = s.to_str().unwrap();
    ok(&gearsweep(&["run", ss, "--quiet"]));
    let o = gearsweep(&["sensitivity", ss, "--json"]);
    ok(&o);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let results = v["results"].as_array().unwrap();
    let margin = results
        .iter()
        .find(|r| r["metric"] == "critical_margin")
        .unwrap();
    assert!(
        margin["undefined"]
            .as_str()
            .unwrap()
            .contains("no finite value"),
        "{margin}"
    );
    let df = results
        .iter()
        .find(|r| r["metric"] == "dynamic_factor_max")
        .unwrap();
    assert!(df["sobol"].is_object(), "{df}");
    let o = gearsweep(&["sensitivity", ss, "--metric", "critical_margin"]);
    refused(&o, "no finite value");
}

#[test]
fn a_response_with_no_stable_orbit_says_so_in_words() {
    // Above about 1040 rpm the seed is parametrically unstable: the branch has no stable orbit.
    let o = gearsweep(&[
        "response",
        "--speed-range",
        "1045:1060",
        "--points",
        "4",
        "--sweep-time",
        "0",
    ]);
    ok(&o);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("no stable orbit on any branch"), "{text}");
    assert!(!text.contains("NaN"), "{text}");
}

#[test]
fn a_response_range_too_slow_to_shoot_is_refused_up_front() {
    // At 0.01 rpm one mesh period is minutes long: the start orbit was searched for seconds
    // and the run exited 3 ("no answer") for what is the request's range (issue 40).
    let o = gearsweep(&["response", "--speed-range", "0.01:100000"]);
    refused(&o, "below 8.2 rpm (1 % of the gearbox's 820 rpm)");
    assert!(String::from_utf8_lossy(&o.stderr).contains("--speed-range from 8.2 rpm up"));
    // The floor itself is a range that runs.
    let o = gearsweep(&[
        "response",
        "--speed-range",
        "8.2:9",
        "--points",
        "4",
        "--sweep-time",
        "0",
        "--search-points",
        "0",
    ]);
    ok(&o);
}

#[test]
fn a_sweep_too_short_for_a_jump_says_so_in_words() {
    // One speed bin has no neighbour: the jump used to print as "at NaN rpm".
    let o = gearsweep(&[
        "response",
        "--speed-range",
        "985:1000",
        "--points",
        "10",
        "--search-points",
        "0",
        "--sweep-time=1e-9",
    ]);
    ok(&o);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("too few speed bins for a jump"), "{text}");
    assert!(!text.contains("NaN"), "{text}");
}

#[test]
fn a_floquet_scan_speed_that_cannot_be_analysed_loses_nothing_else() {
    // At 0.01 rpm one mesh period outlasts the step budget: it exited 1 with the enum's
    // Debug text and lost the modes and API 684's table (issue 40).
    let o = gearsweep(&[
        "modes",
        "--speed-range",
        "0.01:100",
        "--stability-points",
        "2",
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let answer: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(answer["modes"].as_array().unwrap().len(), 5);
    assert_eq!(answer["stability_scan"].as_array().unwrap().len(), 1);
    let skipped = &answer["stability_skipped"][0];
    assert_eq!(skipped["speed_rpm"], 0.01);
    let why = skipped["why"].as_str().unwrap();
    assert!(why.contains("took its 1000000 steps"), "{why}");
    assert!(!why.contains("MaxSteps {"), "{why}");
    assert_eq!(answer["stability_summary"]["skipped"], 1);
}

#[test]
fn a_negative_time_gets_the_range_message_and_check_keeps_the_commands_bounds() {
    let o = gearsweep(&["simulate", "--t-end", "-1"]);
    refused(&o, "t_end = -1 is not allowed");
    // A study's response_points has the bounds of `response --points` (4-2000), 0 for none.
    let dir = scratch("bounds");
    let s = study(&dir, 0.2, 0.04, "");
    let text = std::fs::read_to_string(&s).unwrap().replace(
        "steady_state = \"periodic\"",
        "steady_state = \"periodic\"\nresponse_points = 1",
    );
    std::fs::write(&s, text).unwrap();
    let o = gearsweep(&["check", s.to_str().unwrap()]);
    refused(&o, "analysis.response_points");
    assert!(
        stderr(&o).contains("1 is outside [4, 2000]"),
        "{}",
        stderr(&o)
    );
}
