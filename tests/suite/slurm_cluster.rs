//! `gearsweep slurm` and cluster-provided shards: the scripts it writes, the Kubernetes index,
//! and (ignored here, run by `.ci/slurm-cluster` on a real one-node Slurm) a submitted job
//! array whose merged dataset must equal a single-machine run.

use crate::common;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use common::dataset::{assert_same_rows, read, u64_column};
use common::gearsweep;

/// Bounded wait for the array and merge jobs on the one-node cluster.
const JOB_TIMEOUT: Duration = Duration::from_secs(300);

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("gearsweep-slurm-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// 20 x 15 = 300 variants by shooting (about a second on two cores).
fn study(dir: &Path) -> PathBuf {
    let text = r#"
[study]
name = "cluster"
[[axis]]
key = "shaft1.stiffness"
from = 6000.0
to = 12000.0
count = 20
[[axis]]
key = "mesh.stiffness"
from = 3.5e6
to = 6.0e6
count = 15
[analysis]
steady_state = "periodic"
stability = "floquet"
[output]
chunk_size = 40
"#;
    let path = dir.join("cluster.toml");
    std::fs::write(&path, text).unwrap();
    path
}

fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn the_scripts_run_one_shard_per_task_and_merge_after_all() {
    let dir = scratch("scripts");
    let s = study(&dir);
    let out = dir.join("results");
    let o = gearsweep(&[
        "slurm",
        s.to_str().unwrap(),
        "--tasks",
        "4",
        "--partition",
        "compute",
        "--time",
        "0:30:00",
        "--cpus-per-task",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let printed = String::from_utf8_lossy(&o.stdout);
    assert!(printed.contains("--dependency=afterok:"), "{printed}");
    let array = std::fs::read_to_string(out.join("slurm/array.sbatch")).unwrap();
    for line in [
        "#SBATCH --array=0-3",
        "#SBATCH --cpus-per-task=2",
        "#SBATCH --partition=compute",
        "#SBATCH --time=0:30:00",
        "--shard \"${SLURM_ARRAY_TASK_ID}/4\"",
        "--threads \"${SLURM_CPUS_PER_TASK:-2}\"",
        "--resume",
    ] {
        assert!(array.contains(line), "{line} missing from\n{array}");
    }
    assert!(array.contains(&format!("'{}'", s.display())), "{array}");
    let merge = std::fs::read_to_string(out.join("slurm/merge.sbatch")).unwrap();
    assert!(
        merge.contains(&format!("merge '{}'", out.display())),
        "{merge}"
    );
    assert!(
        out.join("slurm/logs").is_dir(),
        "Slurm does not create log folders"
    );
    // The array script itself runs a shard when given a task's variables: task 2 of 4.
    let ran = Command::new("bash")
        .arg(out.join("slurm/array.sbatch"))
        .env("SLURM_ARRAY_TASK_ID", "2")
        .env("SLURM_CPUS_PER_TASK", "1")
        .output()
        .unwrap();
    assert!(ran.status.success(), "{}", stderr(&ran));
    assert_eq!(read(&out.join("shard=2/variants")).height(), 75);
    assert!(
        stderr(&ran).contains("shard 2 of 4 (from --shard)"),
        "{}",
        stderr(&ran)
    );
    // Bad requests are refused before anything is written.
    for (args, says) in [
        (vec!["--tasks", "0"], "--tasks 0"),
        (vec!["--tasks", "301"], "300 variants"),
        (vec!["--tasks", "2", "--time", "1 hour"], "--time"),
        (vec!["--tasks", "2", "--partition", "a;b"], "--partition"),
    ] {
        let fresh = dir.join("refused");
        let mut all = vec![
            "slurm",
            s.to_str().unwrap(),
            "--out",
            fresh.to_str().unwrap(),
        ];
        all.extend(args);
        let o = gearsweep(&all);
        assert_eq!(o.status.code(), Some(2), "{all:?}");
        assert!(stderr(&o).contains(says), "{all:?}: {}", stderr(&o));
        assert!(!fresh.exists());
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_kubernetes_index_with_its_count_picks_the_shard_and_says_so() {
    let dir = scratch("k8s");
    let s = study(&dir);
    let out = dir.join("results");
    let run = |env: &[(&str, &str)], extra: &[&str]| {
        let mut c = Command::new(env!("CARGO_BIN_EXE_gearsweep"));
        c.args(["run", s.to_str().unwrap(), "--out", out.to_str().unwrap()])
            .args(extra)
            .env_remove("SLURM_ARRAY_TASK_ID")
            .env_remove("SLURM_ARRAY_TASK_COUNT");
        for (k, v) in env {
            c.env(k, v);
        }
        c.output().unwrap()
    };
    let o = run(&[("JOB_COMPLETION_INDEX", "1")], &[]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--shard-count"), "{}", stderr(&o));
    let o = run(&[("JOB_COMPLETION_INDEX", "1")], &["--shard-count", "3"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains(
            "shard 1 of 3 (from JOB_COMPLETION_INDEX and --shard-count): variants 100..200"
        ),
        "{}",
        stderr(&o)
    );
    let df = read(&out.join("shard=1/variants"));
    let idx = u64_column(&df, "variant_index");
    assert_eq!(idx, (100..200).collect::<Vec<u64>>());
    // A Slurm array started at 1 (--array=1-3) is made 0-based with SLURM_ARRAY_TASK_MIN.
    let o = run(
        &[
            ("SLURM_ARRAY_TASK_ID", "3"),
            ("SLURM_ARRAY_TASK_COUNT", "3"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
        ],
        &[],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("shard 2 of 3 (from SLURM_ARRAY_TASK_ID"),
        "{}",
        stderr(&o)
    );
    // A count that disagrees with the index source is refused.
    let o = run(
        &[("JOB_COMPLETION_INDEX", "0")],
        &["--shard", "0/2", "--shard-count", "3"],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("disagrees"), "{}", stderr(&o));
    let _ = std::fs::remove_dir_all(&dir);
}

/// `scontrol show job ID -o`: one line per job (per array task), each with JobState=.
fn job_states(id: u64) -> Vec<String> {
    let o = Command::new("scontrol")
        .args(["show", "job", &id.to_string(), "-o"])
        .output()
        .expect("scontrol runs");
    String::from_utf8_lossy(&o.stdout)
        .lines()
        .filter_map(|l| {
            l.split_whitespace()
                .find_map(|f| f.strip_prefix("JobState=").map(str::to_string))
        })
        .collect()
}

fn logs(dir: &Path) -> String {
    let mut text = String::new();
    if let Ok(entries) = std::fs::read_dir(dir) {
        for e in entries.flatten() {
            text += &format!(
                "--- {}\n{}\n",
                e.path().display(),
                std::fs::read_to_string(e.path()).unwrap_or_default()
            );
        }
    }
    text
}

#[test]
#[ignore = "needs a running Slurm; .ci/slurm-cluster brings one up and runs this"]
fn a_real_slurm_array_equals_a_single_machine_run() {
    assert!(
        std::env::var_os("SLURM_CONF").is_some(),
        "SLURM_CONF is not set: run this through .ci/slurm-cluster, which starts the cluster"
    );
    let dir = scratch("cluster");
    let s = study(&dir);
    let single = dir.join("single");
    let o = gearsweep(&[
        "run",
        s.to_str().unwrap(),
        "--out",
        single.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));

    let sharded = dir.join("sharded");
    let o = gearsweep(&[
        "slurm",
        s.to_str().unwrap(),
        "--tasks",
        "4",
        "--out",
        sharded.to_str().unwrap(),
        "--submit",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let printed = String::from_utf8_lossy(&o.stdout).into_owned();
    println!("{printed}");
    let jobs: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(sharded.join("slurm/jobs.json")).unwrap())
            .unwrap();
    let (array, merge) = (
        jobs["array_job_id"].as_u64().unwrap(),
        jobs["merge_job_id"].as_u64().unwrap(),
    );
    assert!(
        printed.contains(&format!("array job {array}"))
            && printed.contains(&format!("merge job {merge}"))
    );

    let started = Instant::now();
    let log_dir = sharded.join("slurm/logs");
    loop {
        let tasks = job_states(array);
        let merged = job_states(merge);
        let failed = |s: &String| {
            !matches!(
                s.as_str(),
                "PENDING" | "RUNNING" | "COMPLETED" | "COMPLETING" | "CONFIGURING"
            )
        };
        if tasks.iter().chain(&merged).any(failed) {
            panic!(
                "a job failed: array {tasks:?}, merge {merged:?}\n{}",
                logs(&log_dir)
            );
        }
        if merged == ["COMPLETED"] {
            assert_eq!(tasks, vec!["COMPLETED"; 4], "every array task completed");
            break;
        }
        assert!(
            started.elapsed() < JOB_TIMEOUT,
            "jobs not done after {JOB_TIMEOUT:?}: array {tasks:?}, merge {merged:?}\n{}",
            logs(&log_dir)
        );
        std::thread::sleep(Duration::from_millis(500));
    }
    println!(
        "array and merge completed in {:.1} s",
        started.elapsed().as_secs_f64()
    );
    // Each task ran its own shard and said which.
    let text = logs(&log_dir);
    for i in 0..4 {
        assert!(
            text.contains(&format!(
                "shard {i} of 4 (from --shard): variants {}..{}",
                75 * i,
                75 * (i + 1)
            )),
            "{text}"
        );
        assert_eq!(
            read(&sharded.join(format!("shard={i}/variants"))).height(),
            75
        );
    }
    assert!(text.contains("merged 4 shards: 300 variants"), "{text}");
    // The merged dataset is the single-machine one: the same variant ids and every metric
    // bit for bit (wall time aside).
    let (a, b) = (
        read(&single.join("variants")),
        read(&sharded.join("variants")),
    );
    assert_eq!(a.height(), 300);
    assert!(a
        .column("variant_id")
        .unwrap()
        .as_materialized_series()
        .equals(b.column("variant_id").unwrap().as_materialized_series()));
    assert_same_rows(&a, &b);
    let _ = std::fs::remove_dir_all(&dir);
}
