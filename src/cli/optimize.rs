//! `gearsweep optimize STUDY`: the study's optimization by the library's driver
//! ([`gearsweep::design_loop`]), its progress, answer and charts printed and drawn here.

use gearsweep::dataset::StudyFile;
use gearsweep::design_loop::{Answer, BruteForce, Drive, Event, Finished, Optimization, Request};
use gearsweep::floquet;
use gearsweep::optimize::{OptimizeSpec, Outcome, StopReason, SurrogateKind};
use gearsweep::row::VariantRow;
use gearsweep::util::named::Named;

use gearsweep::design_loop::answer::{base_margin, metric_meaning};

use super::{CliError, OptimizeArgs};
use gearsweep::command::optimize::run_and_write;
use gearsweep::runner::thread_pool;

/// The drive the flags ask for.
fn drive_of(args: &OptimizeArgs) -> Result<Drive, CliError> {
    match (args.ask, &args.tell, args.resume) {
        (Some(_), Some(_), _) => Err(CliError::Input(
            "--ask and --tell are two steps: --ask N --out DIR first, then run the proposals, then --tell DIR".into(),
        )),
        (_, Some(_), true) | (Some(_), _, true) => Err(CliError::Input(
            "--resume continues the loop run here; --ask and --tell keep their state in DIR already".into(),
        )),
        (Some(n), None, false) => Ok(Drive::Ask(n)),
        (None, Some(_), false) => Ok(Drive::Tell),
        (None, None, resume) => Ok(Drive::Local { resume }),
    }
}

pub fn run(args: &OptimizeArgs) -> Result<(), CliError> {
    let file = StudyFile::load(&args.study)?;
    let surrogate = args
        .surrogate
        .as_deref()
        .map(SurrogateKind::parse_name)
        .transpose()
        .map_err(|e| CliError::Input(format!("--surrogate: {e}")))?;
    let drive = drive_of(args)?;
    let request = Request {
        surrogate,
        drive,
        data: args.data.clone(),
        out: args.tell.clone().or_else(|| args.out.clone()),
        compare: args.compare.clone(),
    };
    let pool = thread_pool(args.threads)?;
    let opt = Optimization::prepare(&file, &request)?;
    let spec = &opt.spec;
    if !args.quiet {
        // A round told reads no dataset of the study: its samples are in the saved state.
        let rows = match drive {
            Drive::Tell => "the loop's saved samples".to_string(),
            _ => format!(
                "{} of {} variants usable",
                opt.samples.len(),
                opt.study_rows
            ),
        };
        eprintln!(
            "gearsweep optimize: study '{}', metric {} ({}), {rows}, {} design variables, {}",
            file.study.name,
            spec.metric.column(),
            metric_meaning(&file.study, spec),
            spec.dimension(),
            resonance_line(spec),
        );
    }
    let quiet = args.quiet;
    let mut on = |e: Event| match e {
        Event::Evaluated { designs, seconds } if !quiet => {
            eprintln!("  evaluated {designs} designs with the true model in {seconds:.2} s")
        }
        _ => {}
    };
    let answer = match pool.install(|| run_and_write(&opt, &mut on))? {
        Finished::Asked {
            round,
            proposals,
            file: round_file,
        } => {
            println!(
                "round {round}: {proposals} proposals written to {}; run them with `gearsweep run {}` (or `gearsweep slurm`), then `gearsweep optimize STUDY --tell {}`",
                round_file.display(),
                round_file.display(),
                opt.out().display()
            );
            return Ok(());
        }
        Finished::Answered(answer) => answer,
    };
    let outcome = &answer.outcome;
    if !quiet {
        if let Some(stop) = outcome.stop {
            eprintln!("  stopped: {}", stop.describe());
        }
        print_rounds(spec, outcome);
    }
    if let Some(b) = &opt.brute {
        print_comparison(b, outcome, opt.study_rows);
    }
    print_answer(&opt, &answer);
    if !quiet {
        eprintln!(
            "gearsweep optimize: {} rounds, {} true evaluations, {:.1} s; wrote {}, candidates.parquet, parity.png",
            outcome.round_count(),
            outcome.evaluations,
            answer.wall_s,
            opt.out().join("optimum.json").display()
        );
    }
    Ok(opt.verdict(&answer)?)
}

/// "margin M over A-B rpm from ORDERS; modes held to it (...): 1, 2"
fn resonance_line(spec: &OptimizeSpec) -> String {
    let r = &spec.resonance;
    format!(
        "margin {} over {:.1}-{:.1} rpm from {}; modes held to it (at least {:.0} % mesh strain energy somewhere in the box): {}",
        r.margin,
        r.range.min_rpm,
        r.range.max_rpm,
        r.orders.describe(),
        100.0 * r.critical_energy,
        held_modes(&r.critical_modes),
    )
}

fn print_answer(opt: &Optimization, answer: &Answer) {
    match (&answer.outcome.best, &answer.best_row) {
        (Some(b), Some(_)) => print_recommendation(
            &opt.spec,
            &answer.outcome,
            b,
            &answer.base_row,
            answer.best_floquet.as_ref(),
        ),
        _ => println!(
            "no candidate completed a true run; see {}",
            opt.out().join("optimum.json").display()
        ),
    }
}

/// The brute force's best beside the answer.
fn print_comparison(b: &BruteForce, outcome: &Outcome, study_runs: usize) {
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
