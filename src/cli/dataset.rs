//! The Parquet dataset of a sweep: one row per variant in `variants/part-*.parquet`, spectra
//! in `spectra/part-*.parquet` (long format). Parts are written under a hidden temporary name
//! and renamed when complete, so a killed run leaves only whole files.

use std::fs;
use std::path::{Path, PathBuf};

use polars::prelude::*;

use gearsweep::row::{variant_columns, ColumnValues, VariantResult, VariantRow};

use super::CliError;

/// Folder of the one-row-per-variant table inside a dataset.
pub const VARIANTS: &str = "variants";
/// Folder of the spectra table.
pub const SPECTRA: &str = "spectra";

fn io(context: impl Into<String>) -> impl FnOnce(std::io::Error) -> CliError {
    let context = context.into();
    move |source| CliError::Io { context, source }
}

pub fn polars_err(context: impl Into<String>) -> impl FnOnce(PolarsError) -> CliError {
    let context = context.into();
    move |e| CliError::Internal(format!("{context}: {e}"))
}

/// The variants table of a chunk of results (in the order given), column by column as
/// [`variant_columns`] declares them.
pub fn variants_frame(
    results: &[VariantResult],
    amplitude_names: &[String],
) -> Result<DataFrame, CliError> {
    let rows: Vec<&VariantRow> = results.iter().map(|r| &r.row).collect();
    let cols = variant_columns(&rows, amplitude_names)
        .into_iter()
        .map(|c| {
            let name = c.name.into();
            match c.values {
                ColumnValues::F64(v) => Column::new(name, v),
                ColumnValues::U64(v) => Column::new(name, v),
                ColumnValues::U32(v) => Column::new(name, v),
                ColumnValues::Text(v) => Column::new(name, v),
                ColumnValues::Flag(v) => Column::new(name, v),
            }
        })
        .collect();
    DataFrame::new(rows.len(), cols).map_err(polars_err("building the variants table"))
}

/// The spectra table of a chunk (long format), or `None` when no variant kept one.
pub fn spectra_frame(results: &[VariantResult]) -> Result<Option<DataFrame>, CliError> {
    let (mut ids, mut freq, mut amp, mut label) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut any_labels = false;
    for r in results {
        if let Some(s) = &r.spectrum {
            let id = r.row.id.to_string();
            ids.extend(std::iter::repeat_n(id, s.freq_hz.len()));
            freq.extend_from_slice(&s.freq_hz);
            amp.extend_from_slice(&s.amplitude);
            any_labels |= !s.label.is_empty();
            if s.label.is_empty() {
                label.extend(std::iter::repeat_n(None, s.freq_hz.len()));
            } else {
                label.extend(s.label.iter().cloned());
            }
        }
    }
    if ids.is_empty() {
        return Ok(None);
    }
    let n = ids.len();
    let mut cols = vec![
        Column::new("variant_id".into(), ids),
        Column::new("freq_hz".into(), freq),
        Column::new("amplitude".into(), amp),
    ];
    if any_labels {
        cols.push(Column::new("label".into(), label));
    }
    DataFrame::new(n, cols)
        .map(Some)
        .map_err(polars_err("building the spectra table"))
}

/// `part-<first index, 12 digits>.parquet`.
pub fn part_name(first_index: u64) -> String {
    format!("part-{first_index:012}.parquet")
}

/// Writes `df` to `dir/name` atomically.
pub fn write_part(dir: &Path, name: &str, df: &mut DataFrame) -> Result<(), CliError> {
    fs::create_dir_all(dir).map_err(io(format!("cannot create {}", dir.display())))?;
    let path = dir.join(name);
    let tmp = dir.join(format!(".partial-{name}"));
    let mut file =
        fs::File::create(&tmp).map_err(io(format!("cannot create {}", tmp.display())))?;
    ParquetWriter::new(&mut file)
        .finish(df)
        .map_err(polars_err(format!("writing {}", tmp.display())))?;
    file.sync_all()
        .map_err(io(format!("cannot flush {}", tmp.display())))?;
    fs::rename(&tmp, &path).map_err(io(format!("cannot move {} into place", path.display())))
}

/// The complete part files of a table folder, sorted by name.
pub fn parts(dir: &Path) -> Result<Vec<PathBuf>, CliError> {
    if !dir.exists() {
        return Ok(Vec::new());
    }
    let mut out: Vec<PathBuf> = fs::read_dir(dir)
        .map_err(io(format!("cannot list {}", dir.display())))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            let name = p.file_name().unwrap_or_default().to_string_lossy();
            name.starts_with("part-") && name.ends_with(".parquet")
        })
        .collect();
    out.sort();
    Ok(out)
}

/// Removes temporary files left by a killed run.
pub fn remove_partials(dir: &Path) -> Result<usize, CliError> {
    if !dir.exists() {
        return Ok(0);
    }
    let mut n = 0;
    for e in fs::read_dir(dir)
        .map_err(io(format!("cannot list {}", dir.display())))?
        .flatten()
    {
        if e.file_name().to_string_lossy().starts_with(".partial-") {
            fs::remove_file(e.path())
                .map_err(io(format!("cannot remove {}", e.path().display())))?;
            n += 1;
        }
    }
    Ok(n)
}

pub fn read_parquet(path: &Path) -> Result<DataFrame, CliError> {
    let file = fs::File::open(path).map_err(io(format!("cannot open {}", path.display())))?;
    ParquetReader::new(file)
        .finish()
        .map_err(polars_err(format!("reading {}", path.display())))
}

/// Variant indices already present in a variants folder.
pub fn done_indices(dir: &Path) -> Result<Vec<u64>, CliError> {
    let mut done = Vec::new();
    for p in parts(dir)? {
        let df = read_parquet(&p)?;
        let col = df
            .column("variant_index")
            .and_then(|c| c.u64().cloned())
            .map_err(polars_err(format!("{} has no variant_index", p.display())))?;
        done.extend(col.into_no_null_iter());
    }
    Ok(done)
}

/// Reads and concatenates every part of a folder (all parts share a schema).
pub fn concat_parts(paths: &[PathBuf]) -> Result<Option<DataFrame>, CliError> {
    let mut out: Option<DataFrame> = None;
    for p in paths {
        let df = read_parquet(p)?;
        match &mut out {
            None => out = Some(df),
            Some(acc) => {
                acc.vstack_mut_owned(df)
                    .map_err(polars_err(format!("appending {}", p.display())))?;
            }
        }
    }
    Ok(out)
}
