//! The sensitivity indices of a study as every frontend asks for them: the output folder
//! (default `DATA/sensitivity`) claimed before anything is computed, the indices
//! ([`crate::design_loop::sensitivity`]), then sensitivity.json and the charts written in place
//! of the folder's earlier outputs.

use std::path::PathBuf;

use crate::dataset::{OutputFolder, OutputKind, StudyFile};
use crate::design_loop::sensitivity::SensitivityRequest;
use crate::design_loop::sensitivity::{data_dir, design_of, sensitivity, SensitivityAnswer};

use super::figures::sensitivity_charts;
use super::CommandError;

/// The written answer: the indices, their JSON text and the folder they are in.
pub struct Written {
    pub answer: SensitivityAnswer,
    pub json: String,
    pub out: PathBuf,
}

/// Computes `file`'s indices under `req` and writes them into `out` (default the dataset's
/// `sensitivity` folder).
pub fn run_and_write(
    file: &StudyFile,
    req: &SensitivityRequest,
    out: Option<PathBuf>,
) -> Result<Written, CommandError> {
    design_of(file)?;
    let out = out.unwrap_or_else(|| data_dir(file, req).join("sensitivity"));
    let folder = OutputFolder::claim(&out, OutputKind::Sensitivity, "--out")?;
    let answer = sensitivity(file, req)?;
    let json = serde_json::to_string_pretty(&answer).expect("serialisable");
    folder.replace_whole(|staged| {
        staged.write("sensitivity.json", json.as_bytes())?;
        sensitivity_charts(staged.dir(), &file.path, &answer, &req.metrics)
    })?;
    Ok(Written { answer, json, out })
}
