//! `gearsweep optimize STUDY`: read the study's results, fit the surrogate, minimise it away
//! from resonance, and refine against the true model; the outputs are written by
//! [`super::optimize_output`].

use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;
use std::time::Instant;

use rayon::prelude::*;
use serde_json::json;

use gearsweep::floquet;
use gearsweep::modal;
use gearsweep::model::GearboxParams;
use gearsweep::optimize::{optimise, OptimizeSpec, Outcome, Sample, StopReason, SurrogateKind};
use gearsweep::row::{RowStatus, VariantRow};
use gearsweep::study::{Study, VariantId};
use gearsweep::sweep::run_params;
use gearsweep::util::named::Named;

use gearsweep::dataset::{Dataset, OutputFolder, OutputKind, ReadPolicy, StudyFile};

use super::optimize_data::{brute_force_best, design_rows, BruteForce};
use super::optimize_output::{base_margin, metric_meaning, optimum_json, write_results};
use super::optimize_steps::{prepare_folder, Drive, Loop};
use super::threads::thread_pool;
use super::{CliError, OptimizeArgs};

/// Variant indices of the loop's own evaluations start here, far above any study's.
const LOOP_INDEX_BASE: u64 = 1 << 48;
/// Most proposals one `--ask` writes.
const MAX_ASK: usize = 10_000;

/// A true evaluation's metric: None unless it completed and is not unstable.
fn metric_of(spec: &OptimizeSpec, row: &VariantRow) -> Option<f64> {
    let v = spec.metric.of_row(row);
    (row.status == RowStatus::Ok && row.stable != Some(false) && v.is_finite()).then_some(v)
}

pub fn run(args: &OptimizeArgs) -> Result<(), CliError> {
    let file = StudyFile::load(&args.study)?;
    let study = &file.study;
    let Some(mut spec) = study.optimize.clone() else {
        return Err(CliError::Input(format!(
            "{} has no [optimize] section; add one with at least `metric` (see docs/analysis.md)",
            args.study.display()
        )));
    };
    if let Some(kind) = &args.surrogate {
        spec.surrogate = SurrogateKind::parse_name(kind)
            .map_err(|e| CliError::Input(format!("--surrogate: {e}")))?;
    }
    let drive = Drive::of(args)?;
    if let Some(n) = args.ask {
        if !(1..=MAX_ASK).contains(&n) {
            return Err(CliError::Input(format!(
                "--ask {n}: give 1 to {MAX_ASK} proposals"
            )));
        }
    }
    if spec.surrogate == SurrogateKind::Quadratic {
        if let Some(what) = spec.needs_kriging() {
            return Err(CliError::Input(format!("{what} need --surrogate kriging")));
        }
        if drive.is_stepwise() {
            return Err(CliError::Input(
                "--ask, --tell and --resume drive the Kriging loop; add --surrogate kriging (or set optimize.surrogate)".into(),
            ));
        }
    }
    // Read before the loop runs: a bad --compare folder fails at once.
    let brute = args
        .compare
        .as_deref()
        .map(|dir| brute_force_best(&spec, study, dir))
        .transpose()?;
    let data = args
        .data
        .clone()
        .unwrap_or_else(|| PathBuf::from(&study.output.dir));
    let (out, flag) = match &drive {
        Drive::Tell(dir) => (dir.clone(), "--tell"),
        _ => (
            args.out.clone().unwrap_or_else(|| data.join("optimize")),
            "--out",
        ),
    };
    let pool = thread_pool(args.threads)?;
    // A round told needs no dataset of the study: its samples are in the saved state.
    let study_data = match drive {
        Drive::Tell(_) => None,
        _ => Some(Dataset::open(&data, &file, ReadPolicy::Complete)?),
    };
    let folder = OutputFolder::claim(&out, OutputKind::Optimize, flag)?;
    spec.kriging.batch = prepare_folder(&folder, &drive, &file, args.ask, spec.kriging.batch)?;
    let started = Instant::now();
    let (study_rows, rows) = match &study_data {
        None => (Vec::new(), 0),
        Some(d) => design_rows(&spec, d, "the study's dataset")?,
    };
    let samples: Vec<Sample> = study_rows
        .into_iter()
        .map(|r| Sample { u: r.u, y: r.y })
        .collect();
    if !args.quiet {
        eprintln!(
            "gearsweep optimize: study '{}', metric {} ({}), {} of {} variants usable, {} design variables, margin {} over {:.1}-{:.1} rpm from {}; modes held to it (at least {:.0} % mesh strain energy somewhere in the box): {}",
            study.name,
            spec.metric.column(),
            metric_meaning(study, &spec),
            samples.len(),
            rows,
            spec.dimension(),
            spec.resonance.margin,
            spec.resonance.range.min_rpm,
            spec.resonance.range.max_rpm,
            spec.resonance.orders.describe(),
            100.0 * spec.resonance.critical_energy,
            held_modes(&spec.resonance.critical_modes),
        );
    }
    let truth = TrueModel {
        study,
        spec: &spec,
        pool: &pool,
        next_index: AtomicU64::new(LOOP_INDEX_BASE),
        evaluated: Mutex::new(Vec::new()),
        quiet: args.quiet,
    };
    let freq = |u: &[f64]| truth.natural_frequencies(u);
    let mut evaluate = |designs: &[GearboxParams]| truth.evaluate(designs);
    let outcome = match spec.surrogate {
        SurrogateKind::Quadratic => optimise(&spec, samples, &freq, &mut evaluate, study.seed)
            .map_err(|e| CliError::Input(format!("optimisation failed: {e}")))?,
        SurrogateKind::Kriging => {
            let driver = Loop {
                spec: &spec,
                freq: &freq,
                identity: &file.identity,
                study_text: &file.text,
                folder: &folder,
                quiet: args.quiet,
            };
            match driver.drive(&drive, samples, study.seed, &mut evaluate)? {
                Some(outcome) => outcome,
                None => return Ok(()),
            }
        }
    };
    if !args.quiet {
        print_rounds(&spec, &outcome);
    }
    // The baseline (the study's base design) and the recommendation, with true metrics.
    let base = &study.base;
    let base_row = run_params(study, LOOP_INDEX_BASE - 1, VariantId::of(base), base).row;
    // The recommendation may be one of the study's own runs (Kriging keeps the best known
    // design): its full row is then run again.
    let best_row = outcome.best.as_ref().map(|b| {
        let p = spec.params_at(base, &b.u);
        truth
            .row_at(&p)
            .unwrap_or_else(|| run_params(study, LOOP_INDEX_BASE - 2, VariantId::of(&p), &p).row)
    });
    let best_floquet = outcome.best.as_ref().and_then(|b| {
        let g = spec.params_at(base, &b.u).validate().ok()?;
        g.is_periodic().then(|| floquet::analyse(&g).ok()).flatten()
    });
    let wall = started.elapsed().as_secs_f64();
    let optimum = optimum_json(
        study,
        &spec,
        &outcome,
        &base_row,
        best_row.as_ref(),
        best_floquet.as_ref(),
        wall,
    );
    let optimum = with_comparison(optimum, brute.as_ref(), &outcome, rows);
    write_results(
        &folder,
        &spec,
        &outcome,
        &optimum,
        &file.identity,
        brute.as_ref(),
    )?;
    match (&outcome.best, &best_row) {
        (Some(b), Some(_)) => {
            print_recommendation(&spec, &outcome, b, &base_row, best_floquet.as_ref())
        }
        _ => println!(
            "no candidate completed a true run; see {}",
            out.join("optimum.json").display()
        ),
    }
    if !args.quiet {
        eprintln!(
            "gearsweep optimize: {} rounds, {} true evaluations, {:.1} s; wrote {}, candidates.parquet, parity.png",
            outcome.round_count(),
            outcome.evaluations,
            wall,
            out.join("optimum.json").display()
        );
    }
    Ok(())
}

/// The true model the loop evaluates: the study's own runs, across the pool, every row kept.
struct TrueModel<'a> {
    study: &'a Study,
    spec: &'a OptimizeSpec,
    pool: &'a rayon::ThreadPool,
    next_index: AtomicU64,
    evaluated: Mutex<Vec<(GearboxParams, VariantRow)>>,
    quiet: bool,
}

impl TrueModel<'_> {
    /// Natural frequencies at scaled point `u` (None when the design is not physical).
    fn natural_frequencies(&self, u: &[f64]) -> Option<Vec<f64>> {
        let g = self.spec.params_at(&self.study.base, u).validate().ok()?;
        modal::analyse(&g).ok().map(|m| m.natural_frequencies_hz())
    }

    /// The metric of every design, from true runs in parallel.
    fn evaluate(&self, designs: &[GearboxParams]) -> Vec<Option<f64>> {
        let t = Instant::now();
        let rows: Vec<VariantRow> = self.pool.install(|| {
            designs
                .par_iter()
                .map(|p| {
                    let index = self.next_index.fetch_add(1, Ordering::Relaxed);
                    run_params(self.study, index, VariantId::of(p), p).row
                })
                .collect()
        });
        if !self.quiet {
            eprintln!(
                "  evaluated {} designs with the true model in {:.2} s",
                designs.len(),
                t.elapsed().as_secs_f64()
            );
        }
        let values = rows.iter().map(|r| metric_of(self.spec, r)).collect();
        self.evaluated
            .lock()
            .expect("not poisoned")
            .extend(designs.iter().cloned().zip(rows));
        values
    }

    /// The row of a design already evaluated.
    fn row_at(&self, design: &GearboxParams) -> Option<VariantRow> {
        let evaluated = self.evaluated.lock().expect("not poisoned");
        evaluated
            .iter()
            .find(|(p, _)| p == design)
            .map(|(_, r)| r.clone())
    }
}

/// `optimum` with the brute force's best beside the answer, printed too.
fn with_comparison(
    mut optimum: serde_json::Value,
    brute: Option<&BruteForce>,
    outcome: &Outcome,
    study_runs: usize,
) -> serde_json::Value {
    let Some(b) = brute else { return optimum };
    let answer = outcome.best.as_ref().and_then(|c| c.true_value);
    let gap = answer.map(|a| 100.0 * (a - b.best) / b.best);
    println!(
        "brute force {}: best feasible {:.4} among {} feasible of {} variants; this answer {} with {} true evaluations ({} study runs + {} by the loop; {})",
        b.dataset,
        b.best,
        b.feasible,
        b.variants,
        answer.map_or("-".into(), |a| format!("{a:.4}")),
        study_runs + outcome.evaluations,
        study_runs,
        outcome.evaluations,
        gap.map_or("no answer".into(), |g| format!("{g:+.2} % from the brute force")),
    );
    optimum["brute_force"] = json!({
        "comparison": b,
        "answer": answer,
        "gap_percent": gap,
        "answer_evaluations": study_runs + outcome.evaluations,
        "study_runs": study_runs,
        "loop_evaluations": outcome.evaluations,
    });
    optimum
}

/// One line per Kriging round: the fit's cross-validated quality, the expected improvement,
/// the proposals' truth.
fn print_kriging_rounds(spec: &OptimizeSpec, outcome: &Outcome) {
    for r in &outcome.kriging_rounds {
        let truths: Vec<String> = r
            .proposals
            .iter()
            .map(|c| c.true_value.map_or("failed".into(), |t| format!("{t:.4}")))
            .collect();
        let Some(fit) = &r.fit else {
            eprintln!(
                "start: {} study designs evaluated under the tolerances; quantiles {}",
                r.proposals.len(),
                if truths.is_empty() {
                    "-".into()
                } else {
                    truths.join(", ")
                },
            );
            continue;
        };
        eprintln!(
            "round {}: Kriging on {} points, {}-fold CV Q2 {:.3}; best so far {:.4}; max expected improvement {:.2e} of the spread over {} feasible candidates; proposals true {}",
            r.round,
            fit.points,
            fit.folds,
            fit.q2,
            r.best_before,
            r.max_expected_improvement,
            r.feasible_candidates,
            if truths.is_empty() { "-".into() } else { truths.join(", ") },
        );
    }
    let _ = spec;
}

/// One line per round: the fit's quality, the pieces searched, the best candidate.
fn print_rounds(spec: &OptimizeSpec, outcome: &Outcome) {
    if !outcome.kriging_rounds.is_empty() {
        return print_kriging_rounds(spec, outcome);
    }
    let fitted = match spec.transform {
        gearsweep::optimize::Transform::Log => format!("ln({})", spec.metric.column()),
        gearsweep::optimize::Transform::None => spec.metric.column(),
    };
    for r in &outcome.rounds {
        let best = r.candidates.first();
        eprintln!(
            "round {}: {} points, fit of {}: R^2 {:.4}, {}-fold CV RMSE {:.4} ({:.1} % of spread){}; {} of {} pieces feasible; best candidate predicted {} true {}",
            r.round,
            r.fit.points,
            fitted,
            r.fit.r_squared,
            r.fit.folds,
            r.fit.cv_rmse,
            100.0 * r.fit.cv_relative,
            if r.convexified { ", convexified" } else { "" },
            r.found,
            r.pieces,
            best.map_or("-".into(), |c| format!("{:.4}", c.predicted)),
            best.and_then(|c| c.true_value).map_or("-".into(), |t| format!("{t:.4}")),
        );
    }
}

/// The recommended design against the baseline.
fn print_recommendation(
    spec: &OptimizeSpec,
    outcome: &Outcome,
    b: &gearsweep::optimize::CandidateReport,
    base_row: &VariantRow,
    floquet: Option<&floquet::FloquetAnalysis>,
) {
    let verdict = match (outcome.stop, outcome.converged) {
        (Some(StopReason::NoExpectedImprovement), _) => {
            "converged: no feasible design is expected to improve by more than ei_tolerance"
        }
        (Some(StopReason::Budget), _) => {
            "stopped at max_evaluations: expected improvement remained; raise the budget to search on"
        }
        (Some(StopReason::NoFeasibleDesign), _) => "stopped: no feasible candidate left",
        (None, true) => "converged",
        (None, false) => {
            "NOT converged: prediction and truth still differ by more than the tolerance"
        }
    };
    let design: Vec<String> = spec
        .variables
        .iter()
        .zip(&b.values)
        .map(|(v, x)| format!("{} = {:.6e}", v.key.name(), x))
        .chain(
            spec.discrete
                .iter()
                .zip(&b.levels)
                .map(|(d, l)| format!("{} = {l}", d.name)),
        )
        .collect();
    println!("recommended ({verdict}): {}", design.join(", "));
    if let (Some(cost), Some(c)) = (spec.costs.first(), b.cost) {
        println!(
            "  the knee of a {}-point Pareto front: {} = {c:.6e}; all of it in front.parquet and front.png",
            outcome.front.len(),
            cost.name
        );
    }
    if let Some(e) = b.estimate {
        println!(
            "  the quantile is estimated from {} scattered copies ({} failed): {:.4}, {:.0} % interval {:.4}-{:.4}",
            e.samples,
            e.failed,
            e.value,
            100.0 * spec.tolerances.as_ref().map_or(0.95, |t| t.confidence),
            e.lower,
            e.upper
        );
    }
    if let Some(p) = b.violation {
        println!(
            "  P[margin < {}] = {:.3} ({:.3}-{:.3})",
            spec.resonance.margin, p.value, p.lower, p.upper
        );
    }
    println!(
        "  {}: predicted {:.4}, true {:.4} ({:+.2} %); baseline {:.4}",
        spec.metric.column(),
        b.predicted,
        b.true_value.unwrap_or(f64::NAN),
        100.0 * b.relative_error.unwrap_or(f64::NAN),
        spec.metric.of_row(base_row)
    );
    let stability = floquet.map_or("-".into(), |f| {
        let verdict = if f.stable { "stable" } else { "UNSTABLE" };
        format!("{:.4} ({verdict})", f.max_modulus)
    });
    println!(
        "  critical resonance margin {:.4} (mode {}, {}) against the baseline's {:.4}; Floquet max |mu| {stability}",
        b.margin.margin,
        b.margin.mode,
        b.margin.order,
        base_margin(spec, base_row),
    );
}

/// "1, 2, 4, 5" (1-based), or "none".
fn held_modes(critical: &[bool]) -> String {
    let held: Vec<String> = (1..=critical.len())
        .filter(|j| critical[j - 1])
        .map(|j| j.to_string())
        .collect();
    if held.is_empty() {
        "none".into()
    } else {
        held.join(", ")
    }
}
