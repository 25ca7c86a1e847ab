//! The user's request to stop (`gearsweep::util::interrupt`, a frontend's Ctrl-C): what it
//! stops, and that nothing cut short by it is kept. A test binary of its own, its tests one
//! at a time: the request is process-wide and would stop the suite's other tests.

use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use gearsweep::dataset::{Dataset, DatasetWriter, ReadPolicy, Resume, StudyFile};
use gearsweep::model::{GearboxParams, ParamKey, Preset};
use gearsweep::optimize::ego::KrigingState;
use gearsweep::optimize::kriging::KrigingError;
use gearsweep::optimize::Sample;
use gearsweep::runner::{run_study, run_study_until, Observer, Silent};
use gearsweep::simulation::{simulate, RunStatus, SimulationOptions};
use gearsweep::solver::{Method, Termination};
use gearsweep::util::interrupt::{self, Session};

/// The tests take turns: each one's request must not reach another's work.
static ONE_AT_A_TIME: Mutex<()> = Mutex::new(());

fn turn() -> std::sync::MutexGuard<'static, ()> {
    ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner())
}

fn scratch(name: &str) -> PathBuf {
    let dir =
        std::env::temp_dir().join(format!("gearsweep-interrupt-{}-{name}", std::process::id()));
    drop(std::fs::remove_dir_all(&dir));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Asks for a stop `after` from now, from another thread (as a frontend's signal poller).
fn request_after(after: Duration) -> std::thread::JoinHandle<()> {
    std::thread::spawn(move || {
        std::thread::sleep(after);
        interrupt::request();
    })
}

#[test]
fn a_request_lasts_while_a_session_is_open_and_only_then() {
    let _turn = turn();
    interrupt::request();
    assert!(
        !interrupt::requested(),
        "a request with no session open must do nothing"
    );
    let outer = Session::begin();
    let inner = Session::begin();
    assert!(!outer.interrupted());
    interrupt::request();
    assert!(outer.interrupted() && inner.interrupted());
    drop(inner);
    assert!(
        outer.interrupted(),
        "cleared while a session was still open"
    );
    drop(outer);
    assert!(
        !interrupt::requested(),
        "not cleared when the last session ended"
    );
}

#[test]
fn a_long_run_stops_within_a_step_of_the_request() {
    let _turn = turn();
    let gearbox = Preset::Seed.params().validate().unwrap();
    let options = SimulationOptions {
        t_end: 400.0,
        // Integrated (exact propagation would take milliseconds), tightly: some seconds.
        method: Method::Rk45,
        rtol: 1e-10,
        atol: 1e-13,
        ..Default::default()
    };
    let settings = options.clone().validate().unwrap();
    let session = Session::begin();
    let requester = request_after(Duration::from_millis(100));
    let started = Instant::now();
    let report = simulate(&gearbox, &settings).unwrap();
    let wall = started.elapsed();
    requester.join().unwrap();
    assert!(session.interrupted());
    assert_eq!(
        report.status,
        RunStatus::Interrupted,
        "{}",
        report.status_reason
    );
    let Termination::Interrupted { t } = report.solver.termination else {
        panic!("{:?}", report.solver.termination)
    };
    assert!(t > 0.0 && t < 400.0, "stopped at t = {t}");
    assert!(wall < Duration::from_secs(2), "took {wall:?} to stop");
    assert!(report.metrics.is_none() && report.spectrum.is_none());
    drop(session);
    // With the session over, the same run is not stopped (2 s of it, to be quick).
    let short = SimulationOptions {
        t_end: 2.0,
        ..options
    }
    .validate()
    .unwrap();
    assert!(simulate(&gearbox, &short).unwrap().status.is_ok());
}

/// A study of `n` seed variants over the first shaft's stiffness, each run for `t_end` s at
/// a tight tolerance (tens of ms each), 2 per chunk.
fn slow_study(dir: &Path, n: usize, t_end: f64) -> StudyFile {
    let values: Vec<String> = (0..n)
        .map(|i| format!("{}", 7000.0 + 100.0 * i as f64))
        .collect();
    let text = format!(
        r#"
[study]
name = "interrupted"
[[axis]]
key = "shaft1.stiffness"
values = [{}]
[simulation]
t_end = {t_end}
method = "rk45"
rtol = 1e-10
atol = 1e-13
nfft = 1024
[output]
spectra = "none"
chunk_size = 2
"#,
        values.join(", ")
    );
    let path = dir.join("interrupted.toml");
    std::fs::write(&path, text).unwrap();
    StudyFile::load(&path).unwrap()
}

/// Counts the variants written and requests a stop shortly after the first chunk is.
struct StopAfterFirstChunk {
    done: u64,
    requester: Option<std::thread::JoinHandle<()>>,
}

impl Observer for StopAfterFirstChunk {
    fn advanced(&mut self, n: u64) {
        // A progress callback told of nothing is a spurious call (it once came after the stop).
        assert!(n > 0, "told of no progress");
        self.done += n;
        if self.requester.is_none() {
            // Later than this call, so that it falls inside the next chunk's runs.
            self.requester = Some(request_after(Duration::from_millis(15)));
        }
    }
}

#[test]
fn a_study_run_keeps_what_finished_drops_what_was_cut_short_and_resumes_to_the_same_rows() {
    let _turn = turn();
    let dir = scratch("study");
    let file = slow_study(&dir, 10, 10.0);
    let out = dir.join("out");
    let session = Session::begin();
    let mut writer = DatasetWriter::open(&file, &out, None, Resume::Refuse).unwrap();
    let mut observer = StopAfterFirstChunk {
        done: 0,
        requester: None,
    };
    let never = std::sync::atomic::AtomicBool::new(false);
    let summary = run_study_until(
        &file.study,
        writer.range(),
        &mut writer,
        &mut observer,
        &never,
    )
    .unwrap();
    observer.requester.take().unwrap().join().unwrap();
    assert!(session.interrupted());
    drop(session);
    drop(writer);
    assert!(summary.stopped);
    assert!(summary.ran >= 2 && summary.ran < 10, "{summary:?}");
    assert_eq!(
        summary.statuses.get("ok").copied(),
        Some(summary.ran),
        "a run cut short was kept: {:?}",
        summary.statuses
    );
    let partial = Dataset::open(&out, &file, ReadPolicy::AllowIncomplete).unwrap();
    assert_eq!(partial.rows() as u64, summary.ran);

    // The resumed run does the rest; every row is the uninterrupted run's.
    let mut writer = DatasetWriter::open(&file, &out, None, Resume::Continue).unwrap();
    run_study(&file.study, writer.range(), &mut writer, &mut Silent).unwrap();
    drop(writer);
    let resumed = Dataset::open(&out, &file, ReadPolicy::Complete).unwrap();
    let whole = dir.join("whole");
    let mut writer = DatasetWriter::open(&file, &whole, None, Resume::Refuse).unwrap();
    run_study(&file.study, writer.range(), &mut writer, &mut Silent).unwrap();
    drop(writer);
    let whole = Dataset::open(&whole, &file, ReadPolicy::Complete).unwrap();
    for column in ["variant_index", "dynamic_factor_max", "signal_rms"] {
        assert_eq!(
            resumed.numeric(column).unwrap(),
            whole.numeric(column).unwrap(),
            "{column}"
        );
    }
}

#[test]
fn the_kriging_loop_ends_before_telling_a_round_the_request_cut_short() {
    let _turn = turn();
    let dir = scratch("kriging");
    let text = r#"
[study]
name = "kriging"
[[axis]]
key = "shaft1.stiffness"
from = 4000.0
to = 16000.0
[[axis]]
key = "shaft2.stiffness"
from = 20000.0
to = 80000.0
[sampling]
method = "lhs"
samples = 12
[optimize]
metric = "signal_rms"
surrogate = "kriging"
batch = 3
max_evaluations = 30
harmonics = 1
"#;
    std::fs::write(dir.join("k.toml"), text).unwrap();
    let file = StudyFile::load(&dir.join("k.toml")).unwrap();
    let spec = file.study.optimize.clone().unwrap();
    // A smooth stand-in for the true model over the scaled box.
    let bowl = |p: &GearboxParams| {
        let a = ParamKey::ShaftStiffness(1).get(p).unwrap() / 1e4 - 0.9;
        let b = ParamKey::ShaftStiffness(2).get(p).unwrap() / 5e4 - 0.7;
        1.0 + a * a + b * b
    };
    let samples: Vec<Sample> = (0..12)
        .map(|i| {
            let u = vec![
                (i as f64 / 11.0) * 2.0 - 1.0,
                ((i * 5 % 12) as f64 / 11.0) * 2.0 - 1.0,
            ];
            let y = bowl(&spec.design(&u));
            Sample { u, y }
        })
        .collect();
    let freq = |_: &[f64]| Some(Vec::new());
    let mut state = KrigingState::start(&spec, samples, &freq, 3).unwrap();
    let session = Session::begin();
    let mut round = 0;
    let mut evaluate = |designs: &[GearboxParams]| {
        round += 1;
        if round == 2 {
            interrupt::request();
        }
        designs.iter().map(|p| Some(bowl(p))).collect::<Vec<_>>()
    };
    let mut told = Vec::new();
    let result = state.run(&spec, &freq, &mut evaluate, &mut |s| {
        told.push(s.evaluations)
    });
    drop(session);
    assert!(
        matches!(result, Err(KrigingError::Interrupted)),
        "{result:?}"
    );
    assert_eq!(told, vec![3], "only round 1 may be told and saved");
}
