//! A dataset's variants table handed over through the Arrow C Stream Interface
//! (<https://arrow.apache.org/docs/format/CStreamInterface.html>), the way pyarrow, polars,
//! pandas and DuckDB take a table from another library: the columns' buffers are shared,
//! not copied, and every column keeps the Arrow type the dataset's Parquet files carry
//! (plain large UTF-8 strings, unsigned integers), so a table read here and one read from
//! the files by pyarrow have the same schema.

use polars::prelude::{CompatLevel, SchemaExt};
use polars_arrow::array::{Array, StructArray};
use polars_arrow::datatypes::{ArrowDataType, Field};
use polars_arrow::ffi::{export_iterator, ArrowArrayStream};

use super::Dataset;

/// The Arrow types the dataset's files are written with ([`super::parts::write_part`]).
const FILE_TYPES: CompatLevel = CompatLevel::oldest();

/// A dataset's variants as an Arrow C stream of record batches; dropped unconsumed, it
/// releases them.
pub struct ArrowStream(ArrowArrayStream);

impl ArrowStream {
    /// The C stream itself (`struct ArrowArrayStream`), for a consumer that takes it over:
    /// one that moves it out marks it released, as the interface asks.
    pub fn into_c_stream(self) -> ArrowArrayStream {
        self.0
    }
}

impl Dataset {
    /// The variants table as an Arrow C stream: one record batch (a struct array of every
    /// column) per chunk of the table, its buffers shared with this dataset's.
    pub fn arrow_stream(&self) -> ArrowStream {
        let table = self.variants();
        let fields: Vec<Field> = table
            .schema()
            .to_arrow(FILE_TYPES)
            .iter_values()
            .cloned()
            .collect();
        let dtype = ArrowDataType::Struct(fields);
        let batches: Vec<Box<dyn Array>> = table
            .iter_chunks(FILE_TYPES, false)
            .map(|batch| {
                let rows = batch.height();
                Box::new(StructArray::new(
                    dtype.clone(),
                    rows,
                    batch.into_arrays(),
                    None,
                )) as Box<dyn Array>
            })
            .collect();
        let field = Field::new("".into(), dtype, false);
        ArrowStream(export_iterator(
            Box::new(batches.into_iter().map(Ok)),
            field,
        ))
    }
}
