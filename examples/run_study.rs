//! A study run with the library, into memory and into a dataset folder, and the folder read
//! back through `Dataset::open` (identity, completeness and the writer checked).
//!
//! `cargo run --release --example run_study`

use gearsweep::dataset::{Dataset, DatasetWriter, ReadPolicy, Resume, StudyFile};
use gearsweep::runner::{run_study, MemorySink, Silent};

const STUDY: &str = r#"
[study]
name = "example"
[[axis]]
key = "shaft1.stiffness"
values = [6000.0, 8200.0, 11000.0]
[[axis]]
key = "mesh.kv_ratio"
values = [0.1, 0.2]
[simulation]
t_end = 0.5
[output]
spectra = "none"
"#;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = tempfile::tempdir()?;
    // A study is read from a file, so that its identity covers the files it names.
    let path = dir.path().join("example.toml");
    std::fs::write(&path, STUDY)?;
    let file = StudyFile::load(&path)?;
    let study = &file.study;
    let n = study.variant_count();

    // Into memory: the rows, in index order.
    let mut memory = MemorySink::default();
    let summary = run_study(study, (0, n), &mut memory, &mut Silent)?;
    println!(
        "{} variants in {:.2} s: {:?}",
        summary.ran, summary.seconds, summary.statuses
    );
    for r in &memory.results {
        println!(
            "variant {}: DF {:.4}",
            r.row.index,
            r.row.dynamic_factor_max()
        );
    }

    // Into a folder, as `gearsweep run` writes it, and read back.
    let out = dir.path().join("data");
    let mut writer = DatasetWriter::open(&file, &out, None, Resume::Refuse)?;
    run_study(study, writer.range(), &mut writer, &mut Silent)?;
    drop(writer); // the folder's lock goes with it
    let dataset = Dataset::open(&out, &file, ReadPolicy::Complete)?;
    println!("{}: {}", out.display(), dataset.describe());
    let df = dataset.numeric("dynamic_factor_max")?;
    let from_memory: Vec<Option<f64>> = memory
        .results
        .iter()
        .map(|r| Some(r.row.dynamic_factor_max()))
        .collect();
    assert_eq!(df, from_memory, "the folder holds the rows run into memory");
    Ok(())
}
