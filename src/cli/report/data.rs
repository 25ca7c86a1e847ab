//! The dataset as the report reads it: the study it was run from, its manifest, its
//! variants table and each variant's outcome.

use std::path::{Path, PathBuf};

use polars::prelude::*;

use gearsweep::study::{AxisDomain, Study};

use super::super::dataset::{self, VARIANTS};
use super::super::study_file::load;
use super::super::CliError;
use super::svg::Outcome;

pub struct Data {
    pub dir: PathBuf,
    pub study: Study,
    pub manifest: serde_json::Value,
    pub df: DataFrame,
    /// Each row's outcome, in table order.
    pub outcome: Vec<Outcome>,
}

impl Data {
    /// Reads the dataset in `dir` and its study: `study_file`, or the copy `dir/study.toml`.
    pub fn read(dir: &Path, study_file: Option<&Path>) -> Result<Data, CliError> {
        let copy = dir.join("study.toml");
        if !copy.exists() {
            return Err(CliError::Input(format!(
                "{} has no study.toml: is it a dataset folder written by `gearsweep run`? (a sharded run is merged first with `gearsweep merge`)",
                dir.display()
            )));
        }
        let manifest: serde_json::Value = std::fs::read_to_string(dir.join("manifest.json"))
            .ok()
            .and_then(|t| serde_json::from_str(&t).ok())
            .unwrap_or(serde_json::Value::Null);
        let (study, file) = match study_file {
            None => load(&copy).map_err(|e| {
                CliError::Input(format!(
                    "{e}; the copy's input files are looked for beside it: give the study file the dataset was run from with --study FILE"
                ))
            })?,
            Some(path) => load(path)?,
        };
        let written_by = manifest["study_hash"].as_str().unwrap_or_default();
        if let Some(path) = study_file.filter(|_| file.identity != written_by) {
            return Err(CliError::Input(format!(
                "{} is not the study {} was run from (its identity is {}, the dataset's {written_by}); give the study file of this dataset",
                path.display(),
                dir.display(),
                file.identity
            )));
        }
        let parts = dataset::parts(&dir.join(VARIANTS))?;
        let df = dataset::concat_parts(&parts)?.ok_or_else(|| {
            CliError::Input(format!(
                "{} holds no results yet; run the study (or merge its shards) first",
                dir.join(VARIANTS).display()
            ))
        })?;
        let (usable, _, _) = dataset::usable_rows(&df)?;
        let status = df
            .column("status")
            .and_then(|c| c.str().cloned())
            .map_err(dataset::polars_err("status column"))?;
        let outcome = usable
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
            study,
            manifest,
            df,
            outcome,
        })
    }

    pub fn rows(&self) -> usize {
        self.df.height()
    }

    /// A numeric column's values.
    pub fn numeric(&self, name: &str) -> Result<Vec<Option<f64>>, String> {
        dataset::f64_column(&self.df, name)
    }

    /// A text column's values (empty strings for nulls).
    pub fn text(&self, name: &str) -> Vec<String> {
        self.df
            .column(name)
            .and_then(|c| c.cast(&DataType::String))
            .ok()
            .and_then(|c| c.str().ok().cloned())
            .map(|c| c.iter().map(|s| s.unwrap_or("").to_string()).collect())
            .unwrap_or_else(|| vec![String::new(); self.rows()])
    }

    /// The study's axes that have one column to plot against: (axis name with its unit,
    /// column, numeric).
    pub fn axis_columns(&self) -> Vec<(String, String, bool)> {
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
