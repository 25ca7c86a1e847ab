//! The kinds of output folder and the names each holds: its outputs, the lock, a
//! replacement's staging folder and commit journal, temporaries.

use super::atomic::PARTIAL_PREFIX;
use super::{MANIFEST, SPECTRA, STUDY_COPY, VARIANTS};

/// The folder a new set of outputs is written into before the swap ([`super::replace`]).
pub const STAGING: &str = ".gearsweep-staging";
/// The commit journal: present from the start of a swap to its end, naming the new set.
pub const COMMITTING: &str = ".gearsweep-committing";

/// The lock file inside every folder gearsweep writes.
pub const LOCK: &str = ".gearsweep.lock";

crate::named_enum! {
/// What a folder holds, and so which names in it are gearsweep's.
pub enum OutputKind ("output kind") {
    /// A study's dataset (`gearsweep run`, `merge`).
    Dataset = "dataset",
    /// One simulation's report, series, spectrum and plots (`simulate --out`).
    Simulation = "simulation",
    /// Modes, Campbell diagram (`modes --out`).
    Modes = "modes",
    /// Safe intervals and the margin map (`intervals --out`, a study's `intervals/`).
    Intervals = "intervals",
    /// The speed response (`response --out`).
    Response = "response",
    /// Sensitivity indices and their charts (`sensitivity`).
    Sensitivity = "sensitivity",
    /// An optimization's answer, state and rounds (`optimize`).
    Optimize = "optimize",
    /// The study report page (`report`).
    Report = "report",
    /// Slurm scripts and logs (`slurm`).
    Slurm = "slurm",
}
}

impl OutputKind {
    /// Whether `name` (an entry of the folder) is an output of this kind.
    pub(super) fn writes(self, name: &str) -> bool {
        let png = name.ends_with(".png");
        let round = |n: &str| {
            n.strip_prefix("round-")
                .map(|r| r.strip_suffix(".toml").unwrap_or(r))
                .is_some_and(|r| !r.is_empty() && r.bytes().all(|b| b.is_ascii_digit()))
        };
        match self {
            OutputKind::Dataset => {
                [MANIFEST, STUDY_COPY, VARIANTS, SPECTRA].contains(&name)
                    || ["slurm", "optimize", "sensitivity", "intervals", "report"].contains(&name)
                    || name.starts_with("shard=")
            }
            OutputKind::Simulation => {
                ["report.json", "timeseries.csv", "spectrum.csv"].contains(&name)
                    || (png && name.starts_with("spectrum_"))
            }
            OutputKind::Modes => ["modes.json", "campbell.png"].contains(&name),
            OutputKind::Intervals => ["intervals.json", "margin_map.png"].contains(&name),
            OutputKind::Response => ["response.json", "response.png"].contains(&name),
            OutputKind::Sensitivity => {
                name == "sensitivity.json"
                    || (png && (name.starts_with("sobol_") || name.starts_with("morris_")))
            }
            OutputKind::Optimize => {
                [
                    "optimum.json",
                    "candidates.parquet",
                    "parity.png",
                    "history.png",
                    STATE_FILE,
                    "front.parquet",
                    "front.png",
                ]
                .contains(&name)
                    || round(name)
            }
            OutputKind::Report => name == "index.html",
            OutputKind::Slurm => {
                ["array.sbatch", "merge.sbatch", "logs", "jobs.json"].contains(&name)
            }
        }
    }

    /// Writes `dir/name`, one of this kind's outputs, atomically.
    pub(super) fn write_into(
        self,
        dir: &std::path::Path,
        name: &str,
        bytes: &[u8],
    ) -> Result<(), super::DatasetError> {
        debug_assert!(
            self.owns(name),
            "{name} is no output of a {} folder",
            self.name()
        );
        super::atomic::write_atomic(&dir.join(name), bytes)
    }

    /// Whether `name` belongs in a folder of this kind (its outputs, the lock, temporaries).
    pub(crate) fn owns(self, name: &str) -> bool {
        [LOCK, STAGING, COMMITTING].contains(&name)
            || name.starts_with(PARTIAL_PREFIX)
            || self.writes(name)
    }
}

/// The optimizer's saved state inside an optimization folder.
pub const STATE_FILE: &str = "state.json";
