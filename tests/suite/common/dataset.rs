//! Reading a gearsweep dataset back with Polars, and comparing two of them.

use std::path::{Path, PathBuf};

use polars::prelude::*;

/// Every part of a dataset folder, stacked and sorted by variant index.
pub fn read(dir: &Path) -> DataFrame {
    let mut parts: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| {
            p.file_name()
                .unwrap()
                .to_string_lossy()
                .starts_with("part-")
        })
        .collect();
    parts.sort();
    let mut out: Option<DataFrame> = None;
    for p in parts {
        let df = ParquetReader::new(std::fs::File::open(&p).unwrap())
            .finish()
            .unwrap();
        match &mut out {
            None => out = Some(df),
            Some(acc) => {
                acc.vstack_mut_owned(df).unwrap();
            }
        }
    }
    out.expect("some parts")
        .sort(["variant_index"], SortMultipleOptions::default())
        .unwrap()
}

/// Every column but the wall time, floats compared bit for bit (NaN included).
pub fn assert_same_rows(a: &DataFrame, b: &DataFrame) {
    assert_eq!(a.shape(), b.shape());
    for col in a.columns() {
        let name = col.name().as_str();
        if name == "wall_s" {
            continue;
        }
        let other = b.column(name).unwrap();
        if let Ok(x) = col.f64() {
            let (x, y): (Vec<u64>, Vec<u64>) = (
                x.into_no_null_iter().map(f64::to_bits).collect(),
                other
                    .f64()
                    .unwrap()
                    .into_no_null_iter()
                    .map(f64::to_bits)
                    .collect(),
            );
            assert_eq!(x, y, "column {name}");
        } else {
            assert!(
                col.as_materialized_series()
                    .equals_missing(other.as_materialized_series()),
                "column {name}"
            );
        }
    }
}

/// A u64 column (such as `variant_index`) as a vector.
pub fn u64_column(df: &DataFrame, name: &str) -> Vec<u64> {
    df.column(name)
        .unwrap()
        .u64()
        .unwrap()
        .into_no_null_iter()
        .collect()
}
