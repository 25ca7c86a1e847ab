//! A dataset's identity covers exactly what determines its rows (issue 40): a comment, the
//! description, `[optimize]`'s budget and batch, or the part size leave a dataset and an
//! optimization loop usable; a change of a row-determining setting is refused with that
//! setting named; a brute force of another gearbox is no comparison.

use std::path::{Path, PathBuf};

use gearsweep::dataset::StudyFile;

use crate::common::{self, gearsweep, stderr};

fn scratch(name: &str) -> PathBuf {
    common::scratch("identity", name)
}

/// A 24-variant periodic study over two stiffnesses, optimized by Kriging; `extra` is added
/// to its `[optimize]` section and `head` before everything.
fn study_text(dir: &Path, head: &str, optimize: &str) -> String {
    format!(
        r#"{head}
[study]
name = "identity"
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
samples = 24

[analysis]
steady_state = "periodic"
speed_range_rpm = [790.0, 850.0]

[optimize]
metric = "dynamic_factor_max"
resonance_margin = 0.04
harmonics = 3
{optimize}

[output]
dir = "{}"
"#,
        dir.join("data").display()
    )
}

fn write(dir: &Path, text: &str) -> PathBuf {
    let path = dir.join("study.toml");
    std::fs::write(&path, text).unwrap();
    path
}

fn ok(o: &std::process::Output) {
    assert!(o.status.success(), "{}", stderr(o));
}

fn refused(o: &std::process::Output, needle: &str) {
    assert_eq!(o.status.code(), Some(2), "{}", stderr(o));
    assert!(stderr(o).contains(needle), "{}", stderr(o));
}

#[test]
fn edits_that_change_no_row_keep_the_dataset_and_the_loop() {
    let dir = scratch("edits");
    let budget = "batch = 2\nmax_evaluations = 2";
    let s = write(&dir, &study_text(&dir, "", budget));
    let path = s.to_str().unwrap();
    ok(&gearsweep(&["run", path, "--quiet"]));
    let out = dir.join("loop");
    let out_s = out.to_str().unwrap();
    ok(&gearsweep(&[
        "optimize", path, "--ask", "2", "--out", out_s, "--quiet",
    ]));
    // A comment, a new description, a larger budget and batch, another part size: no row
    // changes, so the dataset and the loop's state both stay this study's.
    let edited = study_text(
        &dir,
        "# a note on why this study exists",
        "batch = 4\nmax_evaluations = 9\nei_tolerance = 1e-5",
    )
    .replace("seed = 3", "seed = 3\ndescription = \"now described\"")
    .replace("[output]", "[output]\nchunk_size = 7");
    write(&dir, &edited);
    let o = gearsweep(&["run", path, "--resume", "--quiet"]);
    ok(&o);
    let round = out.join("round-1.toml");
    ok(&gearsweep(&["run", round.to_str().unwrap(), "--quiet"]));
    ok(&gearsweep(&["optimize", path, "--tell", out_s, "--quiet"]));
    ok(&gearsweep(&[
        "optimize",
        path,
        "--out",
        dir.join("whole").to_str().unwrap(),
        "--surrogate",
        "quadratic",
        "--quiet",
    ]));

    // Another metric is another loop: the state refuses it, the dataset does not.
    write(
        &dir,
        &edited.replace("metric = \"dynamic_factor_max\"", "metric = \"signal_rms\""),
    );
    let o = gearsweep(&["optimize", path, "--tell", out_s, "--quiet"]);
    refused(
        &o,
        "first difference optimize.metric: \"signal_rms\" in this study, \"dynamic_factor_max\" in the saved loop's",
    );

    // A row-determining edit is refused, naming the setting and both values.
    write(&dir, &edited.replace("[790.0, 850.0]", "[790.0, 860.0]"));
    let o = gearsweep(&["optimize", path, "--quiet", "--surrogate", "quadratic"]);
    refused(
        &o,
        "analysis.speed_range_rpm: [790.0, 860.0] in this study, [790.0, 850.0] in the dataset's",
    );
    let o = gearsweep(&["run", path, "--resume", "--quiet"]);
    refused(&o, "analysis.speed_range_rpm");
}

#[test]
fn a_dataset_written_under_the_raw_text_identity_is_still_this_studys() {
    let dir = scratch("legacy");
    let s = write(&dir, &study_text(&dir, "", ""));
    let file = StudyFile::load(&s).unwrap();
    let legacy = gearsweep::dataset::identity::legacy_identity(&file.text, &[]);
    assert_eq!(file.legacy_identity, legacy);
    assert_ne!(file.identity, legacy);
    assert!(file.made(&legacy) && file.made(&file.identity));
    assert!(!file.made("0123456789abcdef"));
    // The variant ids do not depend on the identity: the same study, the same ids.
    assert_eq!(
        file.study.variant(5).id,
        StudyFile::load(&s).unwrap().study.variant(5).id
    );
}

#[test]
fn a_brute_force_of_another_gearbox_is_no_comparison() {
    let dir = scratch("compare");
    let s = write(&dir, &study_text(&dir, "", "surrogate = \"quadratic\""));
    let path = s.to_str().unwrap();
    ok(&gearsweep(&["run", path, "--quiet"]));
    // A "brute force" that also varies kv, which the study holds at 0.2.
    let brute = dir.join("brute");
    std::fs::create_dir_all(&brute).unwrap();
    let other = study_text(&brute, "", "")
        .replace("name = \"identity\"", "name = \"brute\"")
        .replace(
            "[sampling]",
            "[[axis]]\nkey = \"mesh.kv_ratio\"\nfrom = 0.1\nto = 0.3\n\n[sampling]",
        );
    let b = write(&brute, &other);
    ok(&gearsweep(&["run", b.to_str().unwrap(), "--quiet"]));
    let compare = brute.join("data");
    let o = gearsweep(&[
        "optimize",
        path,
        "--compare",
        compare.to_str().unwrap(),
        "--quiet",
    ]);
    refused(&o, "axis mesh.kv_ratio, which this optimization holds");
    assert!(!dir.join("data/optimize/optimum.json").exists());

    // Another speed range is another question: named as the setting.
    let slower = dir.join("slower");
    std::fs::create_dir_all(&slower).unwrap();
    let other = study_text(&slower, "", "").replace("[790.0, 850.0]", "[700.0, 850.0]");
    let b = write(&slower, &other);
    ok(&gearsweep(&["run", b.to_str().unwrap(), "--quiet"]));
    let o = gearsweep(&[
        "optimize",
        path,
        "--compare",
        slower.join("data").to_str().unwrap(),
        "--quiet",
    ]);
    refused(&o, "analysis.speed_range_rpm: [790.0, 850.0] in this study");

    // The same gearbox over the same variables is compared.
    let same = dir.join("same");
    std::fs::create_dir_all(&same).unwrap();
    let other = study_text(&same, "# the brute force", "")
        .replace("samples = 24", "samples = 60")
        .replace("seed = 3", "seed = 9");
    let b = write(&same, &other);
    ok(&gearsweep(&["run", b.to_str().unwrap(), "--quiet"]));
    let o = gearsweep(&[
        "optimize",
        path,
        "--compare",
        same.join("data").to_str().unwrap(),
    ]);
    ok(&o);
    assert!(
        String::from_utf8_lossy(&o.stdout).contains("brute force"),
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );
}

/// A study whose loop takes batches of 2 up to 2 runs, written into `scratch(name)` and run:
/// (the folder, the study file, the loop's output folder).
fn run_a_two_run_loop_study(name: &str) -> (PathBuf, PathBuf, PathBuf) {
    let dir = scratch(name);
    let s = write(
        &dir,
        &study_text(&dir, "", "batch = 2\nmax_evaluations = 2"),
    );
    ok(&gearsweep(&["run", s.to_str().unwrap(), "--quiet"]));
    let out = dir.join("loop");
    (dir, s, out)
}

#[test]
fn a_loop_stopped_at_its_budget_goes_on_under_a_larger_one() {
    let (dir, s, out) = run_a_two_run_loop_study("budget");
    let (path, out_s) = (s.to_str().unwrap(), out.to_str().unwrap());
    let evaluations = || -> u64 {
        let text = std::fs::read_to_string(out.join("optimum.json")).unwrap();
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        v["evaluations"].as_u64().unwrap()
    };
    ok(&gearsweep(&["optimize", path, "--out", out_s, "--quiet"]));
    assert_eq!(evaluations(), 2);
    // It stopped at max_evaluations = 2; under 6 the same loop goes on (it reported the old
    // answer again, "stopped at max_evaluations", before).
    write(
        &dir,
        &study_text(&dir, "", "batch = 2\nmax_evaluations = 6"),
    );
    ok(&gearsweep(&[
        "optimize", path, "--out", out_s, "--resume", "--quiet",
    ]));
    assert_eq!(evaluations(), 6);
    // A fresh loop under other settings replaces a finished one's folder (it was refused as
    // "another study"); an unfinished one's it still keeps.
    write(
        &dir,
        &study_text(&dir, "", "batch = 2\nmax_evaluations = 2").replace("0.04", "0.03"),
    );
    ok(&gearsweep(&["optimize", path, "--out", out_s, "--quiet"]));
    assert_eq!(evaluations(), 2);
}

#[test]
fn a_shard_is_refused_beside_the_shards_of_another_study() {
    let dir = scratch("shards");
    let s = write(&dir, &study_text(&dir, "", ""));
    let path = s.to_str().unwrap();
    ok(&gearsweep(&["run", path, "--shard", "0/2", "--quiet"]));
    // Another speed range is other rows: its shard would have mixed into the dataset until
    // merge refused it.
    write(
        &dir,
        &study_text(&dir, "# edited", "").replace("[790.0, 850.0]", "[790.0, 860.0]"),
    );
    let o = gearsweep(&["run", path, "--shard", "1/2", "--quiet"]);
    refused(&o, "analysis.speed_range_rpm: [790.0, 860.0] in this study");
    assert!(!dir.join("data/shard=1").exists());
    // The same rows (only a comment added) run and merge.
    write(&dir, &study_text(&dir, "# edited", ""));
    ok(&gearsweep(&["run", path, "--shard", "1/2", "--quiet"]));
    ok(&gearsweep(&["merge", dir.join("data").to_str().unwrap()]));
}

#[test]
fn a_hand_edited_state_json_is_checked_on_resume_as_from_state_is() {
    let (dir, s, out) = run_a_two_run_loop_study("edited-state");
    let (path, out_s) = (s.to_str().unwrap(), out.to_str().unwrap());
    ok(&gearsweep(&["optimize", path, "--out", out_s, "--quiet"]));
    let state = out.join("state.json");
    let mut saved: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&state).unwrap()).unwrap();
    saved["state"]["known"][0]["sample"]["u"][0] = serde_json::json!(-7.5);
    std::fs::write(&state, saved.to_string()).unwrap();
    // Only Optimizer.from_state checked a restored state; --resume took it as it was.
    write(
        &dir,
        &study_text(&dir, "", "batch = 2\nmax_evaluations = 4"),
    );
    let o = gearsweep(&["optimize", path, "--out", out_s, "--resume", "--quiet"]);
    refused(&o, "outside the study's box");
}

#[test]
fn a_dataset_under_the_raw_text_identity_opens_and_resumes_under_it() {
    use gearsweep::dataset::{Dataset, DatasetWriter, ReadPolicy, Resume};
    use gearsweep::runner::{run_study, Silent};
    let dir = scratch("legacy-dataset");
    let s = write(
        &dir,
        &study_text(&dir, "", "").replace("[output]", "[output]\nchunk_size = 8"),
    );
    // A dataset as an earlier gearsweep wrote it: every part and the manifest under the hash
    // of the raw text.
    let mut old = StudyFile::load(&s).unwrap();
    old.identity = old.legacy_identity.clone();
    let data = dir.join("data");
    let mut w = DatasetWriter::open(&old, &data, None, Resume::Refuse).unwrap();
    run_study(&old.study, (0, 8), &mut w, &mut Silent).unwrap();
    drop(w);
    // This gearsweep's study file opens it, and a resume writes the rest under the same
    // identity, so that the dataset stays one study's.
    let now = StudyFile::load(&s).unwrap();
    assert_ne!(now.identity, now.legacy_identity);
    let partial = Dataset::open(&data, &now, ReadPolicy::AllowIncomplete).unwrap();
    assert_eq!(partial.rows(), 8);
    let mut w = DatasetWriter::open(&now, &data, None, Resume::Continue).unwrap();
    let range = w.range();
    run_study(&now.study, range, &mut w, &mut Silent).unwrap();
    drop(w);
    let whole = Dataset::open(&data, &now, ReadPolicy::Complete).unwrap();
    assert_eq!(whole.rows(), 24);
    assert_eq!(whole.manifest().study_hash, now.legacy_identity);
    // A study whose rows differ is still refused.
    let other = write(
        &dir,
        &study_text(&dir, "", "").replace("seed = 3", "seed = 4"),
    );
    let e = Dataset::open(
        &data,
        &StudyFile::load(&other).unwrap(),
        ReadPolicy::Complete,
    )
    .unwrap_err();
    assert!(
        e.to_string()
            .contains("first difference study.seed: 4 in this study, 3 in the dataset's"),
        "{e}"
    );
}
