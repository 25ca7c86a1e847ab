//! The Parquet parts of a dataset: one row per variant in `variants/part-*.parquet`, spectra
//! in `spectra/part-*.parquet` (long format). Parts are written under a hidden temporary name
//! and renamed when complete, so a killed run leaves only whole files; every part carries the
//! study's identity in its key-value metadata.

use std::fs;
use std::path::{Path, PathBuf};

use polars::io::parquet::write::KeyValueMetadata;
use polars::prelude::*;

use crate::model::ParamKey;
use crate::row::{variant_columns, ColumnValues, RowStatus, VariantResult, VariantRow};

use super::atomic::Staged;
use super::DatasetError;

fn io(context: impl Into<String>) -> impl FnOnce(std::io::Error) -> DatasetError {
    DatasetError::io(context)
}

/// A polars failure while building or writing a table: gearsweep's, not the input's.
pub(crate) fn polars_err(context: impl Into<String>) -> impl FnOnce(PolarsError) -> DatasetError {
    let context = context.into();
    move |e| DatasetError::Internal(format!("{context}: {e}"))
}

/// The variants table of a chunk of results (in the order given), column by column as
/// [`variant_columns`] declares them.
pub(crate) fn variants_frame(
    results: &[VariantResult],
    amplitude_names: &[String],
    aliases: &[ParamKey],
) -> Result<DataFrame, DatasetError> {
    let rows: Vec<&VariantRow> = results.iter().map(|r| &r.row).collect();
    let cols = variant_columns(&rows, amplitude_names, aliases)
        .into_iter()
        .map(|c| {
            let name = c.name.into();
            match c.values {
                ColumnValues::F64(v) => Column::new(name, v),
                ColumnValues::I64(v) => Column::new(name, v),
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
pub(crate) fn spectra_frame(results: &[VariantResult]) -> Result<Option<DataFrame>, DatasetError> {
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
pub(crate) fn part_name(first_index: u64) -> String {
    format!("part-{first_index:012}.parquet")
}

/// Key of the study identity in every part's Parquet key-value metadata.
pub const IDENTITY_KEY: &str = "gearsweep.study_hash";
/// Set in the environment, `run` stops dead after writing its first pending spectra part, as
/// a kill would (used by the tests of the commit order).
pub const FAULT_AFTER_SPECTRA: &str = "GEARSWEEP_FAULT_AFTER_SPECTRA";
/// Suffix of a spectra part written but not yet committed by its variants part.
const PENDING: &str = ".pending";

/// Writes `df` to `dir/name` atomically, tagged with the study identity. Strings are
/// declared as plain (large) UTF-8 in the Arrow schema the file carries, not as Arrow's
/// `string_view`, so pyarrow compute, pandas, DuckDB and Spark read them without a cast.
pub(crate) fn write_part(
    dir: &Path,
    name: &str,
    df: &mut DataFrame,
    identity: &str,
) -> Result<(), DatasetError> {
    fs::create_dir_all(dir).map_err(io(format!("cannot create {}", dir.display())))?;
    let mut staged = Staged::new(&dir.join(name))?;
    let tmp = staged.path().display().to_string();
    let arrow_schema = df.schema().to_arrow(CompatLevel::oldest());
    let schema_key = polars_parquet::write::schema_to_metadata_key(&arrow_schema);
    let metadata = KeyValueMetadata::from_static(vec![
        (
            schema_key.key,
            schema_key.value.expect("the Arrow schema key has a value"),
        ),
        (IDENTITY_KEY.to_string(), identity.to_string()),
    ]);
    // Buffered: the encoder writes a few bytes at a time (30,000 system calls for a
    // 400 kB part unbuffered, 5 % of a periodic study's time).
    let mut out = std::io::BufWriter::new(staged.file());
    ParquetWriter::new(&mut out)
        .with_key_value_metadata(Some(metadata))
        .finish(df)
        .map_err(polars_err(format!("writing {tmp}")))?;
    std::io::Write::flush(&mut out).map_err(io(format!("cannot write {tmp}")))?;
    drop(out);
    staged.commit()
}

/// The study identity a part was written with (`None` for parts from before parts carried
/// it).
pub(crate) fn part_identity(path: &Path) -> Result<Option<String>, DatasetError> {
    let file = fs::File::open(path).map_err(io(format!("cannot open {}", path.display())))?;
    let mut reader = ParquetReader::new(file);
    let metadata = reader.get_metadata().map_err(|e| DatasetError::BadPart {
        path: path.to_path_buf(),
        why: e.to_string(),
    })?;
    Ok(metadata.key_value_metadata().as_ref().and_then(|kv| {
        kv.iter()
            .find(|e| e.key == IDENTITY_KEY)
            .and_then(|e| e.value.clone())
    }))
}

/// Writes one chunk's spectra and variants. The variants part is the commit point: the
/// spectra part is written under a pending name that no reader globs (`*.parquet`), the
/// variants part is written, and only then is the spectra part renamed into place. A kill
/// in between leaves a pending file that the next resume completes or removes.
pub(crate) fn write_chunk(
    vdir: &Path,
    sdir: &Path,
    first_index: u64,
    results: &[VariantResult],
    amplitude_names: &[String],
    aliases: &[ParamKey],
    identity: &str,
) -> Result<(), DatasetError> {
    let name = part_name(first_index);
    let pending = format!("{name}{PENDING}");
    let spectra = spectra_frame(results)?;
    if let Some(mut s) = spectra {
        write_part(sdir, &pending, &mut s, identity)?;
        // A fault-injection point for the tests: a kill between the two writes.
        if std::env::var_os(FAULT_AFTER_SPECTRA).is_some() {
            std::process::exit(137);
        }
    }
    let mut variants = variants_frame(results, amplitude_names, aliases)?;
    write_part(vdir, &name, &mut variants, identity)?;
    let pending = sdir.join(pending);
    if pending.exists() {
        fs::rename(&pending, sdir.join(&name))
            .map_err(io(format!("cannot move {} into place", pending.display())))?;
    }
    Ok(())
}

/// Completes or removes what a killed run left in `sdir`: a pending spectra part whose
/// variants part exists is moved into place; one without it, or a spectra part without its
/// variants part, is removed (its chunk will be run again).
pub(crate) fn settle_spectra(vdir: &Path, sdir: &Path) -> Result<(), DatasetError> {
    if !sdir.exists() {
        return Ok(());
    }
    let entries = fs::read_dir(sdir).map_err(io(format!("cannot list {}", sdir.display())))?;
    for e in entries.flatten() {
        let file = e.file_name().to_string_lossy().to_string();
        let (part, pending) = match file.strip_suffix(PENDING) {
            Some(part) => (part.to_string(), true),
            None => (file.clone(), false),
        };
        if !part.starts_with("part-") || !part.ends_with(".parquet") {
            continue;
        }
        let committed = vdir.join(&part).exists();
        match (pending, committed) {
            (true, true) => fs::rename(e.path(), sdir.join(&part))
                .map_err(io(format!("cannot move {} into place", e.path().display())))?,
            (_, false) => fs::remove_file(e.path())
                .map_err(io(format!("cannot remove {}", e.path().display())))?,
            (false, true) => {}
        }
    }
    Ok(())
}

/// The complete part files of a table folder, sorted by name.
pub fn parts(dir: &Path) -> Result<Vec<PathBuf>, DatasetError> {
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

/// A whole part; one polars cannot read is a bad part (truncated, or not a table at all).
pub(crate) fn read_parquet(path: &Path) -> Result<DataFrame, DatasetError> {
    let file = fs::File::open(path).map_err(io(format!("cannot open {}", path.display())))?;
    ParquetReader::new(file)
        .finish()
        .map_err(|e| DatasetError::BadPart {
            path: path.to_path_buf(),
            why: e.to_string(),
        })
}

/// Variant indices already present in a variants folder.
pub(crate) fn done_indices(dir: &Path) -> Result<Vec<u64>, DatasetError> {
    let mut done = Vec::new();
    for p in parts(dir)? {
        let df = read_parquet(&p)?;
        let col = df
            .column("variant_index")
            .and_then(|c| c.u64().cloned())
            .map_err(|e| DatasetError::BadPart {
                path: p.clone(),
                why: format!("no variant_index column: {e}"),
            })?;
        done.extend(col.into_no_null_iter());
    }
    Ok(done)
}

/// Why a column cannot be read as numbers.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ColumnError {
    #[error("the dataset has no column '{name}'")]
    Missing { name: String },
    #[error("column '{name}' holds {dtype}, not numbers")]
    NotNumeric { name: String, dtype: String },
    #[error("column '{name}': {message}")]
    Cast { name: String, message: String },
}

/// A numeric column (integers and booleans cast) as f64 values, or why it cannot be.
pub(crate) fn f64_column(df: &DataFrame, name: &str) -> Result<Vec<Option<f64>>, ColumnError> {
    let named = || name.to_string();
    let column = df
        .column(name)
        .map_err(|_| ColumnError::Missing { name: named() })?;
    if !(column.dtype().is_primitive_numeric() || column.dtype().is_bool()) {
        return Err(ColumnError::NotNumeric {
            name: named(),
            dtype: column.dtype().to_string(),
        });
    }
    let values = column
        .cast(&DataType::Float64)
        .map_err(|e| ColumnError::Cast {
            name: named(),
            message: e.to_string(),
        })?;
    Ok(values.f64().expect("cast to f64").iter().collect())
}

/// Whether each row of a variants table counts as a result: status `ok` and not unstable by
/// its Floquet verdict. Also the number of rows that failed (any other status but
/// `unstable`) and that are unstable (by status or verdict).
pub(super) fn usable_rows(df: &DataFrame) -> Result<(Vec<bool>, usize, usize), DatasetError> {
    let status: Vec<Option<RowStatus>> = df
        .column("status")
        .and_then(|c| c.str().cloned())
        .map_err(polars_err("status column"))?
        .iter()
        .map(|s| s.and_then(|s| s.parse().ok()))
        .collect();
    let stable: Vec<Option<bool>> = df
        .column("stable")
        .and_then(|c| c.bool().cloned())
        .map_err(polars_err("stable column"))?
        .iter()
        .collect();
    let (mut failed, mut unstable) = (0, 0);
    let usable = status
        .iter()
        .zip(&stable)
        .map(|(s, st)| {
            let ok = *s == Some(RowStatus::OK);
            let is_unstable = *s == Some(RowStatus::UNSTABLE) || *st == Some(false);
            failed += usize::from(!ok && *s != Some(RowStatus::UNSTABLE));
            unstable += usize::from(is_unstable);
            ok && !is_unstable
        })
        .collect();
    Ok((usable, failed, unstable))
}

/// Reads and concatenates every part of a folder. A part whose columns differ from the
/// first's is a bad part (another version's, or another table's).
pub(crate) fn concat_parts(paths: &[PathBuf]) -> Result<Option<DataFrame>, DatasetError> {
    stack(paths.iter().map(|p| Ok((p.clone(), read_parquet(p)?))))
}

/// Tables of one schema stacked in order, each named by the path it came from; one of
/// another schema (a truncated or foreign part) is refused as a bad part. `None` for none.
pub fn stack(
    tables: impl IntoIterator<Item = Result<(PathBuf, DataFrame), DatasetError>>,
) -> Result<Option<DataFrame>, DatasetError> {
    let mut out: Option<(PathBuf, DataFrame)> = None;
    for table in tables {
        let (path, df) = table?;
        let Some((first, acc)) = &mut out else {
            out = Some((path, df));
            continue;
        };
        if acc.schema() != df.schema() {
            return Err(DatasetError::BadPart {
                why: format!(
                    "its {} columns differ from the {} of {}",
                    df.width(),
                    acc.width(),
                    first.display()
                ),
                path,
            });
        }
        acc.vstack_mut_owned(df)
            .map_err(|e| DatasetError::BadPart {
                path,
                why: e.to_string(),
            })?;
    }
    Ok(out.map(|(_, df)| df))
}
