//! The dataset's guarantees (issue 12): nothing overwritten that gearsweep did not make,
//! nothing mixed from two versions of a study or its inputs, no second writer, no file
//! written through a planted link, and bad input refused with exit code 2.
//!
//! Each test runs the binary; `GEARSWEEP_BIN` may name another build (an older one, to see a
//! test fail before its fix).

use crate::common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

use common::dataset::{read, u64_column};
use common::{bin, gearsweep};

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("gearsweep-guard-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).to_string()
}

/// A 6-variant study of short runs, 2 variants per part.
fn study(dir: &Path, extra_axis: &str) -> PathBuf {
    let text = format!(
        r#"
[study]
name = "guard"
[[axis]]
key = "shaft1.stiffness"
values = [7000.0, 8200.0, 9000.0]
[[axis]]
key = "shaft3.damping"
values = [0.517, 1.0]
{extra_axis}
[simulation]
t_end = 0.3
nfft = 2048
[output]
spectra = "peaks"
chunk_size = 2
"#
    );
    let path = dir.join("guard.toml");
    std::fs::write(&path, text).unwrap();
    path
}

fn run(study: &Path, out: &Path, extra: &[&str]) -> Output {
    let mut args = vec![
        "run",
        study.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ];
    args.extend_from_slice(extra);
    gearsweep(&args)
}

fn part_files(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|r| r.flatten().map(|e| e.path()).collect())
        .unwrap_or_default();
    v.retain(|p| p.extension().is_some_and(|e| e == "parquet"));
    v.sort();
    v
}

#[test]
fn run_refuses_a_folder_it_did_not_make() {
    let dir = scratch("foreign");
    let s = study(&dir, "");
    let out = dir.join("out");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("study.toml"), "precious").unwrap();
    let o = run(&s, &out, &[]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("not a gearsweep dataset"),
        "{}",
        stderr(&o)
    );
    assert_eq!(
        std::fs::read_to_string(out.join("study.toml")).unwrap(),
        "precious"
    );
    assert!(!out.join("variants").exists() && !out.join("manifest.json").exists());
    // An empty folder is fine.
    let empty = dir.join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    assert!(run(&s, &empty, &[]).status.success());
}

#[test]
fn temporaries_never_follow_a_planted_link() {
    let dir = scratch("links");
    let victim = dir.join("victim");
    std::fs::write(&victim, "untouched").unwrap();
    let out = dir.join("sim");
    std::fs::create_dir_all(&out).unwrap();
    for name in [".partial-report.json", ".partial-timeseries.csv"] {
        std::os::unix::fs::symlink(&victim, out.join(name)).unwrap();
    }
    let o = gearsweep(&[
        "simulate",
        "--t-end",
        "0.5",
        "--nfft",
        "2048",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "untouched");
    let report = std::fs::symlink_metadata(out.join("report.json")).unwrap();
    assert!(report.file_type().is_file());

    let s = study(&dir, "");
    let data = dir.join("data");
    std::fs::create_dir_all(&data).unwrap();
    run(&s, &data, &[]);
    for name in [".partial-manifest.json", ".partial-study.toml"] {
        std::os::unix::fs::symlink(&victim, data.join(name)).unwrap();
    }
    let o = run(&s, &data, &["--resume"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "untouched");
}

#[test]
fn a_changed_csv_profile_is_a_changed_study() {
    let dir = scratch("csv");
    std::fs::write(dir.join("gust.csv"), "time_s,factor\n0,1\n0.1,1.5\n0.3,1\n").unwrap();
    let axis = "[[axis]]\ntorque = \"load\"\nprofiles = [{ kind = \"constant\" }, { kind = \"csv\", path = \"gust.csv\" }]\n";
    let s = study(&dir, axis);
    let out = dir.join("out");
    assert!(run(&s, &out, &[]).status.success());
    let ids_before = read(&out.join("variants"));
    // A killed run: its last part is gone. Then the profile changes.
    let last = part_files(&out.join("variants")).pop().unwrap();
    std::fs::remove_file(last).unwrap();
    std::fs::write(dir.join("gust.csv"), "time_s,factor\n0,1\n0.1,3.0\n0.3,1\n").unwrap();
    let o = run(&s, &out, &["--resume"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("a file the study reads differs"),
        "{}",
        stderr(&o)
    );
    // And the ids of the variants that use the profile follow its content.
    let fresh = dir.join("fresh");
    assert!(run(&s, &fresh, &[]).status.success());
    let (a, b) = (ids_before, read(&fresh.join("variants")));
    let id = |df: &polars::prelude::DataFrame, i: usize| {
        df.column("variant_id")
            .unwrap()
            .str()
            .unwrap()
            .get(i)
            .unwrap()
            .to_string()
    };
    assert_eq!(
        id(&a, 0),
        id(&b, 0),
        "the constant-profile variant keeps its id"
    );
    assert_ne!(
        id(&a, 1),
        id(&b, 1),
        "the csv-profile variant's id follows the file"
    );
}

#[test]
fn merge_yields_exactly_the_union_of_the_shards() {
    let dir = scratch("merge");
    let s = study(&dir, "");
    let out = dir.join("out");
    assert!(run(&s, &out, &[]).status.success());
    for i in 0..3 {
        assert!(run(&s, &out, &["--shard", &format!("{i}/3")])
            .status
            .success());
    }
    let o = gearsweep(&["merge", out.to_str().unwrap()]);
    // Either refused with nothing changed, or the old parts replaced: never both mixed.
    let rows = read(&out.join("variants"));
    let idx = u64_column(&rows, "variant_index");
    assert_eq!(
        idx.len(),
        6,
        "{}{}",
        stderr(&o),
        String::from_utf8_lossy(&o.stdout)
    );
    let mut sorted = idx.clone();
    sorted.dedup();
    assert_eq!(sorted.len(), 6);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("already holds"), "{}", stderr(&o));

    // Into a folder holding only shards, merge writes a complete manifest.
    let clean = dir.join("clean");
    for i in 0..3 {
        assert!(run(&s, &clean, &["--shard", &format!("{i}/3")])
            .status
            .success());
    }
    let o = gearsweep(&["merge", clean.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(clean.join("manifest.json")).unwrap())
            .unwrap();
    assert_eq!(m["study"], "guard");
    assert_eq!(m["variant_range"], serde_json::json!([0, 6]));
    // Merging again replaces the merged table, saying so, and still holds each row once.
    let o = gearsweep(&["merge", clean.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("replaced"));
    assert_eq!(
        u64_column(&read(&clean.join("variants")), "variant_index").len(),
        6
    );
}

#[test]
fn a_second_writer_is_refused_and_a_stale_lock_is_not() {
    let dir = scratch("lock");
    let s = study(&dir, "");
    let out = dir.join("out");
    assert!(run(&s, &out, &[]).status.success());
    let lock = out.join(".gearsweep.lock");
    assert!(lock.exists(), "the run leaves its lock file");
    // A stale lock (its process gone) does not block a resume.
    assert!(run(&s, &out, &["--resume"]).status.success());
    // A held lock does.
    let f = std::fs::OpenOptions::new().write(true).open(&lock).unwrap();
    f.try_lock().unwrap();
    std::fs::write(&lock, "pid 4242 on testhost since now\n").unwrap();
    let o = run(&s, &out, &["--resume"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("pid 4242 on testhost"),
        "{}",
        stderr(&o)
    );
    drop(f);
}

#[test]
fn parts_carry_the_study_identity() {
    let dir = scratch("identity");
    let s = study(&dir, "");
    let out = dir.join("out");
    assert!(run(&s, &out, &[]).status.success());
    let last = part_files(&out.join("variants")).pop().unwrap();
    std::fs::remove_file(last).unwrap();
    std::fs::remove_file(out.join("manifest.json")).unwrap();
    let edited = std::fs::read_to_string(&s)
        .unwrap()
        .replace("t_end = 0.3", "t_end = 0.4");
    std::fs::write(&s, edited).unwrap();
    let o = run(&s, &out, &["--resume"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("simulation.t_end: 0.4 in this study, 0.3 in the dataset's"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn a_closed_stdout_ends_quietly() {
    for args in [
        vec!["keys"],
        vec!["simulate", "--t-end", "0.5", "--nfft", "2048", "--json"],
    ] {
        let mut child = Command::new(bin())
            .args(&args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        drop(child.stdout.take());
        let o = child.wait_with_output().unwrap();
        let err = stderr(&o);
        assert!(
            !err.contains("panicked") && !err.contains("Broken pipe"),
            "{args:?}: {err}"
        );
        assert_ne!(o.status.code(), Some(101), "{args:?}");
    }
}

#[test]
fn unreadable_inputs_are_bad_input() {
    let dir = scratch("inputs");
    let s = study(&dir, "");
    let missing = dir.join("missing.toml");
    let bad_utf8 = dir.join("bad.toml");
    std::fs::write(&bad_utf8, [0x5b, 0xff, 0xfe, 0x5d]).unwrap();
    let file = dir.join("a-file");
    std::fs::write(&file, "x").unwrap();
    let cases: Vec<Vec<String>> = vec![
        vec!["check".into(), missing.display().to_string()],
        vec!["check".into(), dir.display().to_string()],
        vec!["check".into(), bad_utf8.display().to_string()],
        vec!["merge".into(), dir.join("nowhere").display().to_string()],
        vec![
            "run".into(),
            s.display().to_string(),
            "--out".into(),
            file.display().to_string(),
        ],
        vec![
            "simulate".into(),
            "--out".into(),
            file.display().to_string(),
        ],
    ];
    for args in cases {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let started = std::time::Instant::now();
        let o = gearsweep(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(
            stderr(&o).starts_with("Error: "),
            "{args:?}: {}",
            stderr(&o)
        );
        // `simulate --out FILE` is refused before its 100 s simulation runs.
        assert!(started.elapsed().as_secs_f64() < 0.9, "{args:?} ran first");
    }
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "x");
}

#[test]
fn conflicting_repeated_and_unused_settings_are_refused() {
    let cases: [(&[&str], &str); 2] = [
        (
            &[
                "simulate",
                "--set",
                "mesh.kv_ratio=0.1",
                "--set",
                "mesh1.kv_ratio=0.2",
            ],
            "--set mesh.kv_ratio and --set mesh1.kv_ratio both set the same value",
        ),
        (
            &[
                "simulate",
                "--set",
                "shaft1.stiffness=9000",
                "--set",
                "shaft1.stiffness=9500",
            ],
            "--set shaft1.stiffness and --set shaft1.stiffness both set",
        ),
    ];
    for (args, needle) in cases {
        let o = gearsweep(args);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        assert!(stderr(&o).contains(needle), "{args:?}: {}", stderr(&o));
    }
    let base = "[study]\nname = \"x\"\n";
    let studies = [
        (
            format!("{base}[base.set]\n\"shaft1.stiffness\" = 9000.0\n[[axis]]\nkey = \"shaft1.stiffness\"\nvalues = [1.0e4, 2.0e4]\n"),
            "line 4: base.set.shaft1.stiffness: shaft1.stiffness is also varied by axis[0]",
        ),
        (
            format!("{base}[base.set]\n\"mesh.kv_ratio\" = 0.1\n[[axis]]\nkey = \"mesh2.kv_ratio\"\nvalues = [0.1, 0.2]\n"),
            "mesh.kv_ratio is also varied by axis[0] (mesh2.kv_ratio)",
        ),
        (
            format!("{base}[[axis]]\nkey = \"shaft1.stiffness\"\nfrom = 1.0e4\nto = 2.0e4\ncount = 5\n[sampling]\nmethod = \"lhs\"\nsamples = 8\n"),
            "axis[0].count: `count` is only used on a grid",
        ),
        (
            format!("{base}[[axis]]\nkey = \"shaft1.stiffness\"\nvalues = [1.0e4, 2.0e4, 1.0e4]\n"),
            "axis[0].values: [10000.0] is listed twice",
        ),
        (
            format!("{base}[base.set]\n\"mesh.stiffness\" = 4.0e6\n\"mesh1.stiffness\" = 5.0e6\n"),
            "mesh.stiffness and mesh1.stiffness both set the same value",
        ),
    ];
    for (text, needle) in studies {
        let e = gearsweep::study::parse_study(&text)
            .unwrap_err()
            .to_string();
        assert!(e.contains(needle), "expected '{needle}' in {e}");
    }
}

#[test]
fn grid_ends_are_exactly_the_values_given() {
    let text = "[study]\nname = \"x\"\n[[axis]]\nkey = \"shaft1.stiffness\"\nfrom = 4.1e3\nto = 2.3e4\ncount = 7\nspacing = \"log\"\n[[axis]]\nkey = \"shaft2.stiffness\"\nfrom = 0.1\nto = 0.7\ncount = 3\n";
    let s = gearsweep::study::parse_study(text).unwrap();
    let first = s.variant(0).params;
    let last = s.variant(s.variant_count() - 1).params;
    assert_eq!(first.shafts[0].stiffness, 4.1e3);
    assert_eq!(last.shafts[0].stiffness, 2.3e4);
    assert_eq!(first.shafts[1].stiffness, 0.1);
    assert_eq!(last.shafts[1].stiffness, 0.7);
}

#[test]
fn printed_slurm_commands_quote_their_paths() {
    let dir = scratch("slurm");
    let s = study(&dir, "");
    let out = dir.join("res$(id)");
    let o = gearsweep(&[
        "slurm",
        s.to_str().unwrap(),
        "--tasks",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    let array = out.join("slurm/array.sbatch");
    assert!(
        text.contains(&format!("sbatch --parsable '{}'", array.display())),
        "{text}"
    );
    for bad in ["res dir", "res%j", "res'q"] {
        let o = gearsweep(&[
            "slurm",
            s.to_str().unwrap(),
            "--tasks",
            "2",
            "--out",
            dir.join(bad).to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(2), "{bad}: {}", stderr(&o));
        assert!(
            stderr(&o).contains("#SBATCH --output cannot take"),
            "{}",
            stderr(&o)
        );
    }
}

#[test]
fn columns_are_typed_and_named_as_the_study_names_them() {
    let dir = scratch("columns");
    let s = dir.join("alias.toml");
    std::fs::write(
        &s,
        "[study]\nname = \"alias\"\n[[axis]]\nkey = \"mesh.kv_ratio\"\nvalues = [0.1, 0.2]\n[[axis]]\nkey = \"teeth.gear1\"\nvalues = [79, 80]\n[simulation]\nt_end = 0.3\nnfft = 2048\n",
    )
    .unwrap();
    let out = dir.join("out");
    let o = run(&s, &out, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let df = read(&out.join("variants"));
    use polars::prelude::DataType;
    assert_eq!(df.column("teeth.gear1").unwrap().dtype(), &DataType::Int64);
    assert_eq!(df.column("error.seed").unwrap().dtype(), &DataType::Int64);
    let values = |name: &str| -> Vec<Option<f64>> {
        df.column(name).unwrap().f64().unwrap().iter().collect()
    };
    assert_eq!(values("mesh.kv_ratio"), values("mesh1.kv_ratio"));
    assert_eq!(values("mesh.kv_ratio")[0], Some(0.1));

    // Strings are plain UTF-8 for pyarrow compute (string_view has no kernels there). CI
    // installs pyarrow and sets GEARSWEEP_REQUIRE_PYARROW; elsewhere the check needs it.
    let script = "import sys, glob, pyarrow.parquet as pq, pyarrow.compute as pc\n\
        t = pq.read_table(sorted(glob.glob(sys.argv[1] + '/*.parquet'))[0])\n\
        assert str(t.schema.field('status').type) in ('string', 'large_string'), t.schema.field('status').type\n\
        t.sort_by('status'); print(pc.sum(pc.equal(t['status'], 'ok')).as_py())";
    let py = Command::new("python3")
        .args(["-c", script, out.join("variants").to_str().unwrap()])
        .output();
    match py {
        Ok(o) if o.status.success() => {
            assert_eq!(String::from_utf8_lossy(&o.stdout).trim(), "4");
        }
        Ok(o)
            if std::env::var_os("GEARSWEEP_REQUIRE_PYARROW").is_none()
                && String::from_utf8_lossy(&o.stderr).contains("No module named 'pyarrow'") =>
        {
            eprintln!("pyarrow not installed: the string-type check is skipped here");
        }
        Ok(o) => panic!("pyarrow could not read the dataset: {}", stderr(&o)),
        Err(e) => assert!(
            std::env::var_os("GEARSWEEP_REQUIRE_PYARROW").is_none(),
            "{e}"
        ),
    }
}

#[test]
fn every_study_error_names_its_key_and_line() {
    let axis = "[[axis]]\nkey = \"shaft1.stiffness\"\nvalues = [1.0e4, 2.0e4]\n";
    let base = format!("[study]\nname = \"x\"\n{axis}");
    let mut keys: Vec<String> = ["driver", "pinion1", "gear1", "pinion2", "gear2", "load"]
        .map(|d| format!("inertia.{d}"))
        .to_vec();
    keys.extend((1..=3).flat_map(|i| [format!("shaft{i}.stiffness"), format!("shaft{i}.damping")]));
    keys.extend((1..=2).flat_map(|i| {
        [
            format!("mesh{i}.kv_ratio"),
            format!("mesh{i}.damping_ratio"),
        ]
    }));
    keys.push("speed_rpm".into());
    let seventeen: String = keys
        .iter()
        .map(|k| format!("[[axis]]\nkey = \"{k}\"\nfrom = 0.1\nto = 0.2\n"))
        .collect();
    assert_eq!(keys.len(), 17);
    let cases = [
        (
            format!("{base}[simulation]\nt_end = -1.0\n"),
            "line 7: simulation.t_end:",
        ),
        (
            format!("{base}[simulation]\nnfft = 3\n"),
            "line 7: simulation.nfft:",
        ),
        (
            format!("{base}[simulation]\nt_end = 0.2\n"),
            "line 7: simulation.nfft: nfft = 8192 samples",
        ),
        (
            format!("{base}[output]\nchunk_size = 0\n"),
            "line 7: output.chunk_size: must be between 1 and 10000000 variants per part",
        ),
        (
            format!("{base}[simulation]\nsample_rate_hz = 1e12\n"),
            "line 7: simulation.sample_rate_hz",
        ),
        (
            format!("{base}[base.set]\n\"teeth.gear1\" = 1.0e9\n"),
            "line 7: base: teeth.gear1 = 1e9 is outside its physical range",
        ),
        (
            format!("{base}[base.set]\nspeed_rpm = 1e300\n"),
            "is outside its physical range [1e-2, 1e5] rpm",
        ),
        (
            format!(
                "[study]\nname = \"x\"\n{seventeen}[sampling]\nmethod = \"sobol\"\nsamples = 8\n"
            ),
            "line 72: sampling.method: sobol supports at most 16 axes",
        ),
    ];
    for (text, needle) in cases {
        let e = gearsweep::study::parse_study(&text)
            .unwrap_err()
            .to_string();
        assert!(e.contains(needle), "expected '{needle}' in {e}");
    }
    // And on the command line, before anything runs.
    let dir = scratch("bounds");
    let s = study(&dir, "");
    let s = s.to_str().unwrap();
    for (args, needle) in [
        (vec!["simulate", "--sample-rate", "1e12"], "sample_rate_hz"),
        (
            vec!["simulate", "--set", "teeth.gear1=1e9"],
            "outside its physical range",
        ),
        (
            vec!["simulate", "--set", "power_w=1e300"],
            "outside its physical range",
        ),
        (
            vec!["run", s, "--threads", "10000"],
            "--threads 10000 must be between 1 and 1024",
        ),
        (
            vec!["modes", "--stability-points", "1000000000"],
            "--stability-points must be at most",
        ),
    ] {
        let o = gearsweep(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(needle), "{args:?}: {}", stderr(&o));
    }
}

#[test]
fn a_huge_study_is_checked_estimated_and_started_without_allocating_per_variant() {
    let dir = scratch("huge");
    let s = dir.join("huge.toml");
    std::fs::write(
        &s,
        "[study]\nname = \"huge\"\n[[axis]]\nkey = \"shaft1.stiffness\"\nfrom = 7000.0\nto = 9000.0\n[sampling]\nmethod = \"lhs\"\nsamples = 1000000000000\n[simulation]\nt_end = 0.3\nnfft = 2048\n",
    )
    .unwrap();
    let o = gearsweep(&["check", s.to_str().unwrap(), "--estimate"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("1000000000000 variants"), "{text}");
    assert!(
        text.contains("estimate: ") && text.contains("years"),
        "{text}"
    );
    // `run` starts working instead of aborting on a 10^12-entry allocation.
    let out = dir.join("out");
    let mut child = Command::new(bin())
        .args([
            "run",
            s.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--quiet",
            "--threads",
            "1",
        ])
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_secs(2));
    let still_running = child.try_wait().unwrap().is_none();
    let _ = child.kill();
    let o = child.wait_with_output().unwrap();
    assert!(
        still_running,
        "run ended early: {:?} {}",
        o.status,
        stderr(&o)
    );
}

#[test]
fn a_kill_between_spectra_and_variants_leaves_no_orphan_spectra() {
    let dir = scratch("orphans");
    let s = study(&dir, "");
    let out = dir.join("out");
    // The injected fault stops the run right after the first chunk's spectra are written.
    let o = Command::new(bin())
        .args([
            "run",
            s.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--quiet",
        ])
        .env("GEARSWEEP_FAULT_AFTER_SPECTRA", "1")
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(137),
        "the run was not stopped: {}",
        stderr(&o)
    );
    // What a reader sees: no spectra part, since no variants part was committed.
    assert!(part_files(&out.join("variants")).is_empty());
    assert!(
        part_files(&out.join("spectra")).is_empty(),
        "orphan spectra are visible"
    );
    // The resume completes the dataset; every spectrum's id is a row's.
    assert!(run(&s, &out, &["--resume"]).status.success());
    use polars::prelude::{ParquetReader, SerReader};
    let ids = |dir: &Path| -> std::collections::BTreeSet<String> {
        let mut out = std::collections::BTreeSet::new();
        for p in part_files(dir) {
            let df = ParquetReader::new(std::fs::File::open(p).unwrap())
                .finish()
                .unwrap();
            let col = df.column("variant_id").unwrap().str().unwrap().clone();
            out.extend(col.iter().flatten().map(String::from));
        }
        out
    };
    let (rows, spectra) = (ids(&out.join("variants")), ids(&out.join("spectra")));
    assert_eq!(rows.len(), 6);
    assert_eq!(
        spectra, rows,
        "every row has its spectrum and no spectrum lacks its row"
    );
}
