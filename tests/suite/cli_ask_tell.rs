//! The Kriging loop a round at a time through studies (`optimize --ask N`, `gearsweep run`,
//! `optimize --tell DIR`) against the same loop run here, `--resume`, and their bad input.

use crate::common;

use std::path::{Path, PathBuf};

use common::gearsweep;

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("gearsweep-asktell-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn study(dir: &Path) -> PathBuf {
    let text = format!(
        r#"
[study]
name = "asktell"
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
samples = 40

[analysis]
steady_state = "periodic"
speed_range_rpm = [790.0, 850.0]

[optimize]
metric = "dynamic_factor_max"
surrogate = "kriging"
batch = 3
max_evaluations = 6
resonance_margin = 0.04
harmonics = 3

[output]
dir = "{}"
"#,
        dir.join("data").display()
    );
    let path = dir.join("study.toml");
    std::fs::write(&path, text).unwrap();
    path
}

fn optimum(dir: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(dir.join("optimum.json")).unwrap()).unwrap()
}

#[test]
fn ask_run_tell_gives_the_local_loop_s_answer_and_resume_adds_nothing() {
    let dir = scratch("loop");
    let study = study(&dir);
    let s = study.to_str().unwrap();
    assert!(gearsweep(&["run", s, "--quiet"]).status.success());
    let local = dir.join("local");
    let o = gearsweep(&["optimize", s, "--out", local.to_str().unwrap(), "--quiet"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(local.join("state.json").exists());

    let steps = dir.join("steps");
    let st = steps.to_str().unwrap();
    let o = gearsweep(&["optimize", s, "--ask", "3", "--out", st, "--quiet"]);
    assert!(o.status.success(), "{}", stderr(&o));
    for round in 1..=2 {
        let file = steps.join(format!("round-{round}.toml"));
        assert!(file.exists(), "round {round}");
        // Telling before the round has run: exit 2, the state kept.
        if round == 1 {
            let early = gearsweep(&["optimize", s, "--tell", st, "--quiet"]);
            assert_eq!(early.status.code(), Some(2));
            assert!(
                stderr(&early).contains("gearsweep run"),
                "{}",
                stderr(&early)
            );
        }
        let o = gearsweep(&["run", file.to_str().unwrap(), "--quiet"]);
        assert!(o.status.success(), "{}", stderr(&o));
        let o = gearsweep(&["optimize", s, "--tell", st, "--quiet"]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    assert!(!steps.join("round-3.toml").exists());
    let (a, b) = (optimum(&local), optimum(&steps));
    assert_eq!(a["stop"], "budget");
    assert_eq!(a["recommended"]["scaled"], b["recommended"]["scaled"]);
    assert_eq!(a["recommended"]["true"], b["recommended"]["true"]);
    assert_eq!(a["kriging_rounds"], b["kriging_rounds"]);

    // Resuming a finished loop runs nothing and answers the same.
    let o = gearsweep(&[
        "optimize",
        s,
        "--resume",
        "--out",
        local.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let c = optimum(&local);
    assert_eq!(c["recommended"]["scaled"], a["recommended"]["scaled"]);
    assert_eq!(c["evaluations"], a["evaluations"]);

    // Nothing left to tell; --ask with --tell; a folder with no state: exit 2.
    for args in [
        vec!["optimize", s, "--tell", st, "--quiet"],
        vec!["optimize", s, "--ask", "2", "--tell", st, "--quiet"],
        vec!["optimize", s, "--tell", dir.to_str().unwrap(), "--quiet"],
        vec![
            "optimize",
            s,
            "--surrogate",
            "quadratic",
            "--resume",
            "--quiet",
        ],
    ] {
        let o = gearsweep(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(stderr(&o).starts_with("Error: "), "{}", stderr(&o));
    }
}

#[test]
fn ask_under_tolerances_writes_a_study_of_every_scattered_copy() {
    let dir = scratch("tolerances");
    let study = study(&dir);
    // A tolerance on a design variable (shaft2.stiffness) and on another key.
    let text = std::fs::read_to_string(&study).unwrap().replace(
        "[output]",
        "[optimize.tolerances]\nsamples = 4\nquantile = 0.75\n\
         spread.\"shaft2.stiffness\" = { normal = 0.05 }\n\
         spread.\"speed_rpm\" = { uniform = 0.02 }\n\n[output]",
    );
    std::fs::write(&study, text).unwrap();
    let s = study.to_str().unwrap();
    assert!(gearsweep(&["run", s, "--quiet"]).status.success());
    let steps = dir.join("steps");
    let o = gearsweep(&[
        "optimize",
        s,
        "--ask",
        "3",
        "--out",
        steps.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    // The robust start: 10 study designs per coordinate (20), each in 4 scattered copies.
    let round = steps.join("round-0.toml");
    let o = gearsweep(&["check", round.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout).into_owned() + &stderr(&o);
    assert!(out.contains("80 variants"), "{out}");
    let text = std::fs::read_to_string(&round).unwrap();
    assert_eq!(
        text.matches("\"shaft2.stiffness\"").count(),
        1,
        "{text:.400}"
    );
}
