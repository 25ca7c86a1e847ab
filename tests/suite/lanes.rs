//! Variants integrated together in SIMD lanes (`simulate_lanes`) give, bit for bit, the
//! reports each gives alone, whatever its lane-mates and whichever CPU path runs: grouping
//! must never change a dataset's rows.

use gearsweep::model::{DriverModel, GearboxParams, LoadModel, ParamKey, Preset, TorqueProfile};
use gearsweep::simulation::{simulate, simulate_lanes, SimulationOptions, SimulationSettings};
use gearsweep::solver::cpu::{self, CpuPath};
use gearsweep::solver::Method;

fn seed_with(shaft1: f64, kv: f64) -> GearboxParams {
    let mut p = Preset::Seed.params();
    p.set(ParamKey::ShaftStiffness(1), shaft1);
    p.set(ParamKey::MeshKvRatio(1), kv);
    p.set(ParamKey::MeshKvRatio(2), kv);
    p
}

fn settings(t_end: f64) -> SimulationSettings {
    SimulationOptions {
        t_end,
        method: Method::Rk45,
        ..Default::default()
    }
    .validate()
    .unwrap()
}

/// The report as JSON without its wall time (the one thing lanes share out) and its CPU
/// path (which another test here switches, process-wide).
fn comparable(r: &gearsweep::simulation::SimulationReport) -> serde_json::Value {
    let mut v = serde_json::to_value(r).unwrap();
    let solver = v["solver"].as_object_mut().unwrap();
    solver.remove("wall_s");
    solver.remove("cpu");
    v
}

/// Four variants in lanes against each alone: equal reports, and the group really ran in
/// lanes (a wall time shared out equally).
fn assert_lanes_match(params: [GearboxParams; 4], t_end: f64) {
    let s = settings(t_end);
    let boxes = params.map(|p| p.validate().unwrap());
    let together = simulate_lanes([&boxes[0], &boxes[1], &boxes[2], &boxes[3]], &s);
    let walls: Vec<f64> = together
        .iter()
        .map(|r| r.as_ref().unwrap().solver.wall_s)
        .collect();
    assert!(
        walls.iter().all(|w| *w == walls[0]),
        "not run in lanes: {walls:?}"
    );
    for (l, (g, r)) in boxes.iter().zip(&together).enumerate() {
        let alone = simulate(g, &s).unwrap();
        let r = r.as_ref().unwrap();
        assert_eq!(r.solver.stats, alone.solver.stats, "lane {l}");
        assert_eq!(r.series.values, alone.series.values, "lane {l}");
        assert_eq!(comparable(r), comparable(&alone), "lane {l}");
    }
}

#[test]
fn seed_variants_in_lanes_are_bit_for_bit_their_single_runs_on_every_cpu_path() {
    let params = [
        seed_with(7000.0, 0.1),
        seed_with(8200.0, 0.2),
        seed_with(9100.0, 0.15),
        seed_with(9900.0, 0.12),
    ];
    for path in [CpuPath::Baseline, cpu::detected()] {
        // Process-wide, but results do not depend on it (that is what is tested).
        cpu::choose(path);
        assert_lanes_match(params.clone(), 1.0);
    }
    cpu::choose(cpu::detected());
}

#[test]
fn sinusoidal_torques_in_every_lane_are_their_single_runs() {
    // Every lane's torques sinusoids or constant: the lanes evaluate them all at once (not
    // lane by lane), which must still give each single run's bits.
    let sine = |p: &mut GearboxParams, driver: bool, amplitude, frequency_hz, phase_rad| {
        let profile = TorqueProfile::Sinusoid {
            amplitude,
            frequency_hz,
            phase_rad,
        };
        if driver {
            p.loading.driver = profile;
        } else {
            p.loading.load = profile;
        }
    };
    let mut a = seed_with(7000.0, 0.1);
    sine(&mut a, false, 0.05, 7.0, 0.3);
    let mut b = seed_with(8200.0, 0.2);
    sine(&mut b, true, 0.2, 3.1, -1.0);
    sine(&mut b, false, 0.1, 11.3, 2.0);
    let c = seed_with(9100.0, 0.15);
    let mut d = seed_with(9900.0, 0.12);
    sine(&mut d, false, 0.3, 41.0, 0.0);
    assert_lanes_match([a, b, c, d], 1.0);
}

#[test]
fn torque_histories_motors_and_fans_in_lanes_are_their_single_runs() {
    let mut sine = seed_with(8200.0, 0.2);
    sine.models.mesh_phase = gearsweep::model::MeshPhase::Rotation;
    sine.loading.load = TorqueProfile::Sinusoid {
        amplitude: 0.3,
        frequency_hz: 7.3,
        phase_rad: 0.4,
    };
    let mut motor = seed_with(7600.0, 0.2);
    motor.models.driver = DriverModel::InductionMotor;
    motor.models.load = LoadModel::Fan;
    motor.set(ParamKey::RatedSlip, 0.02);
    let mut prescribed = seed_with(9000.0, 0.18);
    prescribed.models.driver = DriverModel::PrescribedSpeed;
    let mut step = seed_with(8800.0, 0.1);
    step.loading.driver = TorqueProfile::Step {
        at_s: 0.3,
        factor: 1.4,
    };
    assert_lanes_match([sine, motor, prescribed, step], 1.0);
}

#[test]
fn a_lane_that_fails_ends_alone_and_its_neighbours_run_on() {
    // kv = 0.3 km at 1074 rpm: parametrically unstable (tests/suite/floquet.rs), stopped by
    // the divergence check; a lane at another speed beside it.
    let mut unstable = seed_with(8200.0, 0.3);
    unstable.set(ParamKey::SpeedRpm, 1074.0);
    let params = [
        seed_with(7000.0, 0.1),
        unstable,
        seed_with(9100.0, 0.15),
        seed_with(9900.0, 0.12),
    ];
    let boxes = params.clone().map(|p| p.validate().unwrap());
    let alone = simulate(&boxes[1], &settings(2.0)).unwrap();
    assert_eq!(alone.status.name(), "unstable", "the case must fail alone");
    assert_lanes_match(params, 2.0);
}

#[test]
fn a_group_lanes_cannot_take_is_run_one_by_one_with_the_same_reports() {
    let mut backlash = seed_with(8200.0, 0.2);
    backlash.set(ParamKey::MeshBacklash(1), 50e-6);
    let boxes = [
        seed_with(7000.0, 0.1),
        backlash,
        seed_with(9100.0, 0.15),
        seed_with(9900.0, 0.12),
    ]
    .map(|p| p.validate().unwrap());
    let s = settings(0.5);
    let together = simulate_lanes([&boxes[0], &boxes[1], &boxes[2], &boxes[3]], &s);
    for (g, r) in boxes.iter().zip(&together) {
        assert_eq!(
            comparable(r.as_ref().unwrap()),
            comparable(&simulate(g, &s).unwrap())
        );
    }
}

/// A study's rows, run `chunk` variants at a time (so grouped into lanes differently), with
/// their wall times.
fn rows_in_chunks_of(chunk: usize) -> (Vec<String>, Vec<f64>) {
    let text = format!(
        r#"
[study]
name = "lanes"
[[axis]]
key = "shaft1.stiffness"
values = [7000.0, 7400.0, 7800.0, 8200.0, 8600.0, 9000.0, 9400.0]
[[axis]]
key = "mesh.kv_ratio"
values = [0.1, 0.2]
[base]
preset = "seed"
[simulation]
t_end = 0.5
method = "rk45"
nfft = 1024
[output]
chunk_size = {chunk}
"#
    );
    let study = gearsweep::study::parse_study(&text).unwrap();
    let mut sink = gearsweep::runner::MemorySink::default();
    let n = study.variant_count();
    let summary =
        gearsweep::runner::run_study(&study, (0, n), &mut sink, &mut gearsweep::runner::Silent)
            .unwrap();
    assert_eq!(summary.ran, 14);
    let walls = sink.results.iter().map(|r| r.row.wall_s).collect();
    let rows = sink
        .results
        .into_iter()
        .map(|r| {
            let mut row = r.row;
            row.wall_s = 0.0;
            format!("{row:?}")
        })
        .collect();
    (rows, walls)
}

#[test]
fn a_studys_rows_do_not_depend_on_how_its_variants_were_grouped_into_lanes() {
    // Chunks of 14: three lane groups and two variants alone; chunks of 1: every one alone.
    let (grouped, walls) = rows_in_chunks_of(14);
    let (alone, _) = rows_in_chunks_of(1);
    assert_eq!(grouped.len(), 14);
    // The runner really grouped them: a lane group shares its wall time out equally.
    assert!(
        walls[0] > 0.0 && walls[..4].iter().all(|w| *w == walls[0]),
        "{walls:?}"
    );
    for (i, (a, b)) in grouped.iter().zip(&alone).enumerate() {
        assert_eq!(a, b, "variant {i}");
    }
}

#[test]
fn the_benchmark_finds_the_lanes_reports_equal_to_the_single_runs() {
    // `gearsweep bench` compares the lanes' reports with the single runs' and says so; a
    // line the window cannot resolve reports NaN, which must still compare equal (a plain
    // PartialEq comparison called every report different once NaN amplitudes appeared).
    let out = crate::common::gearsweep(&["bench", "--repeats", "1", "--t-end", "0.5"]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    let lanes = text
        .lines()
        .find(|l| l.trim_start().starts_with("lanes:"))
        .unwrap();
    assert!(lanes.ends_with("the same reports"), "{lanes}");
}
