//! The true model an optimization evaluates: the study's own runs of each design, across the
//! current rayon pool, every row kept for the answer.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;

use rayon::prelude::*;

use crate::modal;
use crate::model::GearboxParams;
use crate::optimize::OptimizeSpec;
use crate::row::{RowStatus, VariantRow};
use crate::study::{Study, VariantId};
use crate::variant_run::run_params;

/// Variant indices of the loop's own evaluations start here, far above any study's.
pub const LOOP_INDEX_BASE: u64 = 1 << 48;

/// A true evaluation's metric: None unless it completed and is not unstable.
pub(crate) fn metric_of(spec: &OptimizeSpec, row: &VariantRow) -> Option<f64> {
    let v = spec.metric.of_row(row);
    (row.status == RowStatus::OK && row.stable != Some(false) && v.is_finite()).then_some(v)
}

/// The study's runs of the designs an optimization proposes.
pub struct StudyEvaluator<'a> {
    study: &'a Study,
    spec: &'a OptimizeSpec,
    next_index: AtomicU64,
    evaluated: Mutex<Vec<(GearboxParams, VariantRow)>>,
}

impl<'a> StudyEvaluator<'a> {
    pub fn new(study: &'a Study, spec: &'a OptimizeSpec) -> StudyEvaluator<'a> {
        StudyEvaluator {
            study,
            spec,
            next_index: AtomicU64::new(LOOP_INDEX_BASE),
            evaluated: Mutex::new(Vec::new()),
        }
    }

    /// Natural frequencies at scaled point `u` (None when the design is not physical).
    pub(crate) fn natural_frequencies(&self, u: &[f64]) -> Option<Vec<f64>> {
        let g = self.spec.params_at(&self.study.base, u).validate().ok()?;
        modal::analyse(&g).ok().map(|m| m.natural_frequencies_hz())
    }

    /// The metric of every design, from true runs in parallel.
    pub fn evaluate(&self, designs: &[GearboxParams]) -> Vec<Option<f64>> {
        let rows: Vec<VariantRow> = designs
            .par_iter()
            .map(|p| {
                let index = self.next_index.fetch_add(1, Ordering::Relaxed);
                run_params(self.study, index, VariantId::of(p), p).row
            })
            .collect();
        let values = rows.iter().map(|r| metric_of(self.spec, r)).collect();
        self.evaluated
            .lock()
            .expect("not poisoned")
            .extend(designs.iter().cloned().zip(rows));
        values
    }

    /// The row of `design`: the one evaluated, or a new run at `index`.
    pub(crate) fn row_at(&self, design: &GearboxParams, index: u64) -> VariantRow {
        let evaluated = self.evaluated.lock().expect("not poisoned");
        evaluated
            .iter()
            .find(|(p, _)| p == design)
            .map(|(_, r)| r.clone())
            .unwrap_or_else(|| run_params(self.study, index, VariantId::of(design), design).row)
    }
}
