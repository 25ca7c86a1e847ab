//! `gearsweep run`, `--resume`, `--shard` and `merge`, read back with Polars.

use crate::common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use common::dataset::{assert_same_rows, read, u64_column};
use common::gearsweep;
use polars::prelude::*;

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("gearsweep-sweep-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A small study: 3 x 4 x 2 = 24 variants of 0.5 s, one of them parametrically unstable.
fn small_study(dir: &Path, chunk: u64) -> PathBuf {
    let text = format!(
        r#"
[study]
name = "small"
[base.set]
"mesh.kv_ratio" = 0.3
[[axis]]
key = "speed_rpm"
values = [820, 1000, 1074]
[[axis]]
key = "shaft1.stiffness"
from = 6000.0
to = 12000.0
count = 4
[[axis]]
key = "shaft3.damping"
values = [0.517, 1.0]
[simulation]
t_end = 0.5
nfft = 4096
[output]
spectra = "peaks"
chunk_size = {chunk}
"#
    );
    let path = dir.join("small.toml");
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
    let o = gearsweep(&args);
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

#[test]
fn a_sweep_reads_back_with_every_row_and_column() {
    let dir = scratch("read");
    let study = small_study(&dir, 10);
    let out = dir.join("out");
    let o = run(&study, &out, &["--threads", "2"]);
    assert!(o.stderr.is_empty(), "--quiet prints nothing");
    let df = read(&out.join("variants"));
    assert_eq!(df.height(), 24);
    let idx = u64_column(&df, "variant_index");
    assert_eq!(idx, (0..24).collect::<Vec<u64>>());
    for c in [
        "variant_id",
        "status",
        "status_reason",
        "shaft1.stiffness",
        "teeth.gear2",
        "mesh2.kv_ratio",
        "f_n1_hz",
        "zeta_5",
        "resonance_margin",
        "resonance_mode",
        "resonance_order",
        "amp_f_r1",
        "amp_2f_m2",
        "amp_f_ap1",
        "amp_f_tr2",
        "signal_rms",
        "dynamic_factor_1",
        "dynamic_factor_2",
        "steps",
        "rhs_evals",
        "wall_s",
    ] {
        assert!(df.column(c).is_ok(), "missing column {c}");
    }
    let status: Vec<String> = df
        .column("status")
        .unwrap()
        .str()
        .unwrap()
        .iter()
        .map(|s| s.unwrap().to_string())
        .collect();
    // 1074 rpm with kv 0.3 puts f_m1 on 2 f_n1 (and 1000 rpm is inside the wide instability
    // region of some shaft stiffnesses); the seed's 820 rpm is stable throughout.
    let unstable = status.iter().filter(|s| *s == "unstable").count();
    assert!((1..=16).contains(&unstable), "{status:?}");
    assert_eq!(status.iter().filter(|s| *s == "ok").count(), 24 - unstable);
    let rpm = df.column("speed_rpm").unwrap().f64().unwrap();
    let margin = df.column("dynamic_factor_1").unwrap().f64().unwrap();
    for (i, st) in status.iter().enumerate() {
        if st == "unstable" {
            assert!(rpm.get(i) != Some(820.0), "row {i}");
            assert!(
                margin.get(i).unwrap().is_nan(),
                "no metrics from a diverged run"
            );
        } else {
            assert!(margin.get(i).unwrap() > 1.0);
        }
    }
    let spectra = read_spectra(&out);
    assert!(spectra.height() > 24 && spectra.column("label").is_ok());
    let _ = std::fs::remove_dir_all(&dir);
}

fn read_spectra(out: &Path) -> DataFrame {
    let p = std::fs::read_dir(out.join("spectra"))
        .unwrap()
        .next()
        .unwrap()
        .unwrap()
        .path();
    ParquetReader::new(std::fs::File::open(p).unwrap())
        .finish()
        .unwrap()
}

#[test]
fn one_and_two_threads_give_identical_rows() {
    let dir = scratch("threads");
    let study = small_study(&dir, 7);
    run(&study, &dir.join("one"), &["--threads", "1"]);
    run(&study, &dir.join("two"), &["--threads", "2"]);
    assert_same_rows(
        &read(&dir.join("one/variants")),
        &read(&dir.join("two/variants")),
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_killed_run_resumes_to_exactly_the_uninterrupted_rows() {
    let dir = scratch("resume");
    let study = small_study(&dir, 3);
    run(&study, &dir.join("whole"), &[]);
    let out = dir.join("killed");
    let mut child = Command::new(env!("CARGO_BIN_EXE_gearsweep"))
        .args([
            "run",
            study.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--quiet",
            "--threads",
            "1",
        ])
        .spawn()
        .unwrap();
    // Kill it once some, but not all, parts are written.
    let vdir = out.join("variants");
    let started = std::time::Instant::now();
    loop {
        let n = std::fs::read_dir(&vdir)
            .map(|d| {
                d.filter(|e| {
                    e.as_ref()
                        .unwrap()
                        .file_name()
                        .to_string_lossy()
                        .starts_with("part-")
                })
                .count()
            })
            .unwrap_or(0);
        if n >= 2 || started.elapsed().as_secs() > 60 {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let partial = read(&vdir).height();
    assert!(partial < 24, "the run was killed part-way ({partial} rows)");
    // A leftover temporary file, as a kill during a write would leave.
    std::fs::write(
        vdir.join(".partial-part-000000000099.parquet"),
        b"half a file",
    )
    .unwrap();
    // Without --resume the existing results are refused, not overwritten.
    let refused = gearsweep(&[
        "run",
        study.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert_eq!(refused.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&refused.stderr).contains("pass --resume"));
    assert_eq!(read(&vdir).height(), partial, "nothing lost");
    run(&study, &out, &["--resume", "--threads", "2"]);
    assert_same_rows(&read(&dir.join("whole/variants")), &read(&vdir));
    assert!(!vdir.join(".partial-part-000000000099.parquet").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn two_shards_merged_equal_the_whole() {
    let dir = scratch("shards");
    let study = small_study(&dir, 5);
    run(&study, &dir.join("whole"), &[]);
    let out = dir.join("sharded");
    run(&study, &out, &["--shard", "0/2"]);
    // Too early: the merge refuses an incomplete set of shards.
    let early = gearsweep(&["merge", out.to_str().unwrap()]);
    assert_eq!(
        early.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&early.stderr)
    );
    // The second shard from the Slurm variables, as an array task would run it.
    let o = Command::new(env!("CARGO_BIN_EXE_gearsweep"))
        .args([
            "run",
            study.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--quiet",
        ])
        .env("SLURM_ARRAY_TASK_ID", "1")
        .env("SLURM_ARRAY_TASK_COUNT", "2")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.join("shard=1/variants").exists());
    let a = read(&out.join("shard=0/variants")).height();
    let b = read(&out.join("shard=1/variants")).height();
    assert_eq!((a, b), (12, 12));
    let m = gearsweep(&["merge", out.to_str().unwrap()]);
    assert!(m.status.success(), "{}", String::from_utf8_lossy(&m.stderr));
    assert_same_rows(
        &read(&dir.join("whole/variants")),
        &read(&out.join("variants")),
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn check_reports_the_variants_and_rejects_broken_files() {
    let dir = scratch("check");
    let study = small_study(&dir, 5);
    let o = gearsweep(&["check", study.to_str().unwrap()]);
    assert!(o.status.success());
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("24 variants") && text.contains("shaft1.stiffness"),
        "{text}"
    );
    let broken = dir.join("broken.toml");
    std::fs::write(
        &broken,
        std::fs::read_to_string(&study)
            .unwrap()
            .replace("speed_rpm", "speed_rmp"),
    )
    .unwrap();
    let o = gearsweep(&["check", broken.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.starts_with("Error: ")
            && e.contains("line 7: axis[0].key")
            && e.contains("did you mean 'speed_rpm'"),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
