//! The dataset as the report reads it: the study it was run from, its manifest, its
//! variants table and each variant's outcome.

use std::path::{Path, PathBuf};

use polars::prelude::*;

use crate::study::{AxisDomain, Study};

use crate::dataset::{
    parts::f64_column, parts::ColumnError, Dataset, DatasetError, ReadPolicy, StudyFile,
};

use super::error::ReportError;
use super::svg::Outcome;

pub struct Data {
    pub dir: PathBuf,
    pub study: Study,
    pub dataset: Dataset,
    /// Each row's outcome, in table order.
    pub outcome: Vec<Outcome>,
}

impl Data {
    /// Reads the dataset in `dir` and its study: `study_file`, or the copy `dir/study.toml`.
    /// A dataset still being written, or stopped, is read as it is and said to be so.
    pub fn read(dir: &Path, study_file: Option<&Path>) -> Result<Data, ReportError> {
        let (dataset, file) = match study_file {
            None => Dataset::open_own(dir, ReadPolicy::AllowIncomplete).map_err(|e| match e {
                DatasetError::StudyFile { .. } => ReportError::NeedsStudy(Box::new(e)),
                e => e.into(),
            })?,
            Some(path) => {
                let file = StudyFile::load(path)?;
                let dataset = Dataset::open(dir, &file, ReadPolicy::AllowIncomplete).map_err(
                    |e| match e {
                        DatasetError::DifferentStudy { .. } => ReportError::WrongStudy {
                            study: path.to_path_buf(),
                            dir: dir.to_path_buf(),
                            source: Box::new(e),
                        },
                        e => e.into(),
                    },
                )?;
                (dataset, file)
            }
        };
        let usable = dataset.usable()?;
        let status = dataset
            .variants()
            .column("status")
            .and_then(|c| c.str().cloned())
            .map_err(|e| ReportError::Column {
                dir: dir.to_path_buf(),
                why: format!("no status column ({e})"),
            })?;
        let outcome = usable
            .rows
            .iter()
            .zip(status.iter())
            .map(|(u, s)| match (u, s) {
                (true, _) => Outcome::Ok,
                (false, Some("ok" | "unstable")) => Outcome::Unstable,
                _ => Outcome::Failed,
            })
            .collect();
        Ok(Data {
            dir: dir.to_path_buf(),
            study: file.study,
            dataset,
            outcome,
        })
    }

    /// What the folder holds, said on the page: complete, incomplete (and why), merged.
    pub fn completeness(&self) -> String {
        self.dataset.describe()
    }

    /// The variants table, in variant-index order.
    pub fn df(&self) -> &DataFrame {
        self.dataset.variants()
    }

    pub fn rows(&self) -> usize {
        self.df().height()
    }

    /// A numeric column's values.
    pub fn numeric(&self, name: &str) -> Result<Vec<Option<f64>>, ColumnError> {
        f64_column(self.df(), name)
    }

    /// A text column's values (empty strings for nulls).
    pub fn text(&self, name: &str) -> Vec<String> {
        self.df()
            .column(name)
            .and_then(|c| c.cast(&DataType::String))
            .ok()
            .and_then(|c| c.str().ok().cloned())
            .map(|c| c.iter().map(|s| s.unwrap_or("").to_string()).collect())
            .unwrap_or_else(|| vec![String::new(); self.rows()])
    }

    /// The study's axes that have one column to plot against: (axis name with its unit,
    /// column, numeric).
    pub(crate) fn axis_columns(&self) -> Vec<(String, String, bool)> {
        self.study
            .axes
            .iter()
            .filter_map(|a| match &a.domain {
                AxisDomain::Models(c) => {
                    Some((a.name(), c[0].policy().column().to_string(), false))
                }
                AxisDomain::Profiles { side, .. } => {
                    Some((a.name(), format!("{}_torque_profile", side.name()), false))
                }
                _ => a
                    .keys
                    .first()
                    .map(|k| (format!("{}, {}", a.name(), k.unit()), k.name(), true)),
            })
            .collect()
    }
}
