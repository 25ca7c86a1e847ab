//! A study run into its dataset folder, as every frontend runs one: the folder's one writer
//! opened (refusing another study's, resuming only when asked), the base design's
//! `[intervals]` answered beside it by the first shard (one answer per study), then the
//! variants of the folder's range that are not there yet.

use std::path::Path;
use std::sync::atomic::AtomicBool;

use crate::dataset::{DatasetWriter, Resume, Shard, StudyFile};
use crate::runner::{run_study_until, Observer, RunSummary};

use super::intervals::write_study_intervals;
use super::CommandError;

/// A study's dataset folder claimed for a run.
pub struct StudyRun<'a> {
    file: &'a StudyFile,
    writer: DatasetWriter,
}

impl<'a> StudyRun<'a> {
    /// Claims `root` (its `shard=I` folder for a shard) for `file`'s study and writes the
    /// study's intervals there when it has an `[intervals]` section and this is the first
    /// shard or no shard.
    pub fn open(
        file: &'a StudyFile,
        root: &Path,
        shard: Option<Shard>,
        resume: Resume,
    ) -> Result<StudyRun<'a>, CommandError> {
        let writer = DatasetWriter::open(file, root, shard, resume)?;
        write_study_intervals(&file.study, root, shard)?;
        Ok(StudyRun { file, writer })
    }

    /// Variant indices [lo, hi) of the folder.
    pub fn range(&self) -> (u64, u64) {
        self.writer.range()
    }

    /// Variants of the range already written.
    pub fn done(&self) -> u64 {
        self.writer.done_count()
    }

    /// Variants left to run.
    pub fn remaining(&self) -> u64 {
        let (lo, hi) = self.range();
        hi - lo - self.done()
    }

    /// The folder written.
    pub fn dir(&self) -> &Path {
        self.writer.dir()
    }

    /// Runs the variants not yet written on the current rayon pool, telling `observer`,
    /// until done or `stop` is set (every finished variant is kept either way).
    pub fn run(
        &mut self,
        observer: &mut dyn Observer,
        stop: &AtomicBool,
    ) -> Result<RunSummary, CommandError> {
        let range = self.range();
        Ok(run_study_until(
            &self.file.study,
            range,
            &mut self.writer,
            observer,
            stop,
        )?)
    }
}
