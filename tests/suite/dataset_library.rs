//! The dataset's guarantees where they now live, in the library (issue 25): one
//! `Dataset::open` that checks identity, completeness and the writer; one output-folder
//! policy; the runner into memory or a folder; merge that yields an ordinary dataset.

use std::os::unix::fs::PermissionsExt as _;
use std::path::{Path, PathBuf};

use gearsweep::dataset::{
    merge_shards, write_atomic, Completeness, Dataset, DatasetError, DatasetWriter, OutputFolder,
    OutputKind, ReadPolicy, Resume, Shard, ShardSource, StudyFile, Writer,
};
use gearsweep::runner::{run_study, MemorySink, Silent};

use crate::common;

fn scratch(name: &str) -> PathBuf {
    common::scratch("lib", name)
}

/// A 4-variant study of short runs, 2 per part; `kv` is the base's kv/km.
fn study(dir: &Path, kv: f64) -> StudyFile {
    let text = format!(
        r#"
[study]
name = "lib"
[base.set]
"mesh.kv_ratio" = {kv}
[[axis]]
key = "shaft1.stiffness"
values = [7000.0, 8200.0, 9000.0, 9900.0]
[simulation]
t_end = 0.2
nfft = 1024
[output]
spectra = "none"
chunk_size = 2
"#
    );
    let path = dir.join("lib.toml");
    std::fs::write(&path, &text).unwrap();
    StudyFile::load(&path).unwrap()
}

/// Runs `file`'s variants [lo, hi) into `out`.
fn run(file: &StudyFile, out: &Path, shard: Option<Shard>, resume: Resume) -> DatasetWriter {
    let mut w = DatasetWriter::open(file, out, shard, resume).unwrap();
    let range = w.range();
    run_study(&file.study, range, &mut w, &mut Silent).unwrap();
    w
}

#[test]
fn a_dataset_of_another_version_of_the_study_is_refused() {
    let dir = scratch("edited");
    let old = study(&dir, 0.2);
    drop(run(&old, &dir.join("out"), None, Resume::Refuse));
    let edited = study(&dir, 0.35);
    let e = Dataset::open(&dir.join("out"), &edited, ReadPolicy::Complete).unwrap_err();
    assert!(matches!(e, DatasetError::DifferentStudy { .. }), "{e}");
    assert!(e.is_bad_input());
    let d = Dataset::open(&dir.join("out"), &old, ReadPolicy::Complete).unwrap();
    assert_eq!(d.rows(), 4);
    assert_eq!(d.completeness(), &Completeness::Complete);
}

#[test]
fn an_incomplete_dataset_is_refused_or_read_and_said_so() {
    let dir = scratch("incomplete");
    let file = study(&dir, 0.2);
    let out = dir.join("out");
    let mut w = DatasetWriter::open(&file, &out, None, Resume::Refuse).unwrap();
    run_study(&file.study, (0, 2), &mut w, &mut Silent).unwrap();
    // The writer still holds the folder: a reader sees it at work.
    let e = Dataset::open(&out, &file, ReadPolicy::Complete).unwrap_err();
    match &e {
        DatasetError::Incomplete {
            done,
            expected,
            writer,
            ..
        } => {
            assert_eq!((*done, *expected), (2, 4));
            assert!(matches!(writer, Writer::Running { .. }), "{writer:?}");
        }
        e => panic!("{e}"),
    }
    let d = Dataset::open(&out, &file, ReadPolicy::AllowIncomplete).unwrap();
    assert!(
        d.describe().starts_with("INCOMPLETE: 2 of 4"),
        "{}",
        d.describe()
    );
    drop(w);
    let e = Dataset::open(&out, &file, ReadPolicy::Complete).unwrap_err();
    assert!(
        matches!(
            e,
            DatasetError::Incomplete {
                writer: Writer::Stopped,
                ..
            }
        ),
        "{e}"
    );
    // A resumed run completes it; its rows come back in index order.
    drop(run(&file, &out, None, Resume::Continue));
    let d = Dataset::open(&out, &file, ReadPolicy::Complete).unwrap();
    let index = d.numeric("variant_index").unwrap();
    assert_eq!(index, vec![Some(0.0), Some(1.0), Some(2.0), Some(3.0)]);
}

#[test]
fn the_runner_gives_the_same_rows_into_memory_and_into_a_folder() {
    let dir = scratch("memory");
    let file = study(&dir, 0.2);
    drop(run(&file, &dir.join("out"), None, Resume::Refuse));
    let mut memory = MemorySink::default();
    let summary = run_study(&file.study, (0, 4), &mut memory, &mut Silent).unwrap();
    assert_eq!(summary.ran, 4);
    let d = Dataset::open(&dir.join("out"), &file, ReadPolicy::Complete).unwrap();
    let df = d.numeric("dynamic_factor_max").unwrap();
    let mem: Vec<Option<f64>> = memory
        .results
        .iter()
        .map(|r| Some(r.row.dynamic_factor_max()))
        .collect();
    assert_eq!(df, mem);
    assert!(df.iter().all(|v| v.is_some_and(|x| x > 1.0)));
}

#[test]
fn a_merged_dataset_opens_like_any_other_with_its_own_study_copy() {
    let dir = scratch("merged");
    let file = study(&dir, 0.2);
    let out = dir.join("out");
    for index in 0..2 {
        let shard = Shard {
            index,
            count: 2,
            source: ShardSource::Flag,
        };
        drop(run(&file, &out, Some(shard), Resume::Refuse));
    }
    let e = Dataset::open(&out, &file, ReadPolicy::Complete).unwrap_err();
    assert!(matches!(e, DatasetError::Unmerged { shards: 2, .. }), "{e}");
    let m = merge_shards(&out).unwrap();
    assert_eq!((m.shards, m.variants, m.replaced), (2, 4, false));
    let (d, copy) = Dataset::open_own(&out, ReadPolicy::Complete).unwrap();
    assert_eq!(copy.identity, file.identity);
    assert_eq!(d.merged_from(), Some(2));
    assert_eq!(d.rows(), 4);
    assert!(merge_shards(&out).unwrap().replaced);
}

#[test]
fn a_duplicated_or_truncated_part_is_refused() {
    let dir = scratch("mixed");
    let file = study(&dir, 0.2);
    let out = dir.join("out");
    drop(run(&file, &out, None, Resume::Refuse));
    let parts = out.join("variants");
    let first = parts.join("part-000000000000.parquet");
    std::fs::copy(&first, parts.join("part-000000000099.parquet")).unwrap();
    let e = Dataset::open(&out, &file, ReadPolicy::AllowIncomplete).unwrap_err();
    assert!(matches!(e, DatasetError::Mixed { .. }), "{e}");
    assert!(e.to_string().contains("variant 0 is there twice"), "{e}");
    let bytes = std::fs::read(&first).unwrap();
    std::fs::write(
        parts.join("part-000000000099.parquet"),
        &bytes[..bytes.len() / 2],
    )
    .unwrap();
    let e = Dataset::open(&out, &file, ReadPolicy::AllowIncomplete).unwrap_err();
    assert!(matches!(e, DatasetError::BadPart { .. }), "{e}");
    assert!(e.is_bad_input());
}

#[test]
fn output_files_honour_the_umask() {
    let dir = scratch("umask");
    let reference = dir.join("plain");
    std::fs::File::create(&reference).unwrap();
    let expected = std::fs::metadata(&reference).unwrap().permissions().mode() & 0o777;
    let written = dir.join("written.json");
    write_atomic(&written, b"{}").unwrap();
    let mode = std::fs::metadata(&written).unwrap().permissions().mode() & 0o777;
    assert_eq!(
        mode, expected,
        "{mode:o} against an ordinary file's {expected:o}"
    );
    assert_ne!(
        expected, 0o600,
        "the test needs a umask that lets the group read"
    );
}

#[test]
fn an_output_folder_is_ours_real_locked_and_replaced_whole() {
    let dir = scratch("folder");
    // A planted link is never followed, the folder itself or an entry of it.
    let target = dir.join("elsewhere");
    std::fs::create_dir_all(&target).unwrap();
    std::fs::write(target.join("index.html"), "foreign").unwrap();
    std::os::unix::fs::symlink(&target, dir.join("report")).unwrap();
    let e = OutputFolder::claim(&dir.join("report"), OutputKind::Report, "--out").unwrap_err();
    assert!(matches!(e, DatasetError::Link { .. }), "{e}");
    assert_eq!(
        std::fs::read_to_string(target.join("index.html")).unwrap(),
        "foreign"
    );
    // A file the kind does not write is foreign.
    let opt = dir.join("opt");
    std::fs::create_dir_all(&opt).unwrap();
    std::fs::write(opt.join("notes.txt"), "mine").unwrap();
    let e = OutputFolder::claim(&opt, OutputKind::Optimize, "--out").unwrap_err();
    assert!(matches!(e, DatasetError::Foreign { .. }), "{e}");
    std::fs::remove_file(opt.join("notes.txt")).unwrap();
    // Earlier outputs go whole; a second writer is refused while the first holds it.
    let f = OutputFolder::claim(&opt, OutputKind::Optimize, "--out").unwrap();
    f.write("history.png", b"old").unwrap();
    f.write("state.json", b"{}").unwrap();
    std::fs::create_dir_all(opt.join("round-1")).unwrap();
    let e = OutputFolder::claim(&opt, OutputKind::Optimize, "--out").unwrap_err();
    assert!(matches!(e, DatasetError::Locked { .. }), "{e}");
    assert_eq!(f.replace_previous().unwrap(), 3);
    assert!(!f.has("history.png") && !f.has("state.json") && !f.has("round-1"));
    drop(f);
    // A killed writer's temporary is removed by the next claim.
    std::fs::write(opt.join(".partial-optimum.json-abc"), "").unwrap();
    let f = OutputFolder::claim(&opt, OutputKind::Optimize, "--out").unwrap();
    assert!(!f.has(".partial-optimum.json-abc"));
    // A read-only folder is the input's problem, found before anything is computed.
    let ro = dir.join("ro");
    std::fs::create_dir_all(&ro).unwrap();
    std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o555)).unwrap();
    if std::fs::write(ro.join("probe"), "").is_err() {
        let e = OutputFolder::claim(&ro.join("sub"), OutputKind::Modes, "--out").unwrap_err();
        assert!(matches!(e, DatasetError::Unwritable { .. }), "{e}");
        assert!(e.is_bad_input());
    }
}

/// The names in `dir`, sorted, with the lock left out.
fn names(dir: &Path) -> Vec<String> {
    let mut n: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().to_string())
        .filter(|n| n != ".gearsweep.lock")
        .collect();
    n.sort();
    n
}

#[test]
fn a_replacement_cut_short_before_its_commit_leaves_the_earlier_set_whole() {
    // Before, the earlier outputs were removed first: a rewrite killed or failed between its
    // files left the new report beside none of the old spectrum and plots.
    let dir = scratch("replace-cut");
    let f = OutputFolder::claim(&dir, OutputKind::Simulation, "--out").unwrap();
    f.replace_whole(|out| -> Result<(), DatasetError> {
        out.write("report.json", b"old report")?;
        out.write("spectrum.csv", b"old spectrum")?;
        out.write("spectrum_fft.png", b"old plot")
    })
    .unwrap();
    let failed = f.replace_whole(|out| -> Result<(), DatasetError> {
        out.write("report.json", b"new report")?;
        Err(DatasetError::io("the plot failed")(std::io::Error::other(
            "x",
        )))
    });
    assert!(failed.is_err());
    assert_eq!(
        names(&dir),
        ["report.json", "spectrum.csv", "spectrum_fft.png"]
    );
    assert_eq!(
        std::fs::read(dir.join("report.json")).unwrap(),
        b"old report"
    );
    // A killed writer's staging folder (no journal) is dropped by the next claim.
    drop(f);
    std::fs::create_dir(dir.join(".gearsweep-staging")).unwrap();
    std::fs::write(dir.join(".gearsweep-staging/report.json"), "half").unwrap();
    let f = OutputFolder::claim(&dir, OutputKind::Simulation, "--out").unwrap();
    assert_eq!(
        names(&dir),
        ["report.json", "spectrum.csv", "spectrum_fft.png"]
    );
    // A full replacement leaves exactly the new set.
    f.replace_whole(|out| -> Result<(), DatasetError> {
        out.write("report.json", b"new report")?;
        out.write("timeseries.csv", b"new series")
    })
    .unwrap();
    assert_eq!(names(&dir), ["report.json", "timeseries.csv"]);
    assert_eq!(
        std::fs::read(dir.join("report.json")).unwrap(),
        b"new report"
    );
}

#[test]
fn a_replacement_killed_inside_its_swap_is_marked_and_finished_by_the_next_claim() {
    let dir = scratch("replace-swap");
    std::fs::create_dir_all(dir.join(".gearsweep-staging")).unwrap();
    // The state a kill leaves mid-swap: the journal names the new set, the old spectrum is
    // still there, the new report already moved in, the new series still staged.
    std::fs::write(dir.join("spectrum.csv"), "old").unwrap();
    std::fs::write(dir.join("report.json"), "new").unwrap();
    std::fs::write(dir.join(".gearsweep-staging/timeseries.csv"), "new").unwrap();
    std::fs::write(
        dir.join(".gearsweep-committing"),
        "report.json\ntimeseries.csv\n",
    )
    .unwrap();
    // The journal marks the folder; a claim finishes the swap.
    let f = OutputFolder::claim(&dir, OutputKind::Simulation, "--out").unwrap();
    assert_eq!(names(&dir), ["report.json", "timeseries.csv"]);
    assert_eq!(
        std::fs::read_to_string(dir.join("timeseries.csv")).unwrap(),
        "new"
    );
    drop(f);
    // A staging folder planted as a link is refused, not followed.
    let elsewhere = scratch("replace-elsewhere");
    std::fs::create_dir_all(&elsewhere).unwrap();
    std::fs::write(elsewhere.join("keep"), "foreign").unwrap();
    std::os::unix::fs::symlink(&elsewhere, dir.join(".gearsweep-staging")).unwrap();
    let e = OutputFolder::claim(&dir, OutputKind::Simulation, "--out").unwrap_err();
    assert!(matches!(e, DatasetError::Link { .. }), "{e}");
    assert!(elsewhere.join("keep").exists());
}
