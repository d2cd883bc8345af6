//! Tables as artifacts: built column by column, written as CSV or Parquet (chosen by the file's
//! extension) through polars, always atomically (a temporary file renamed into place). Principal
//! types: a [`Table`] under construction and its file [`Format`]; typed rows go through
//! [`write_rows`] and [`read_rows`].

use std::path::Path;

use polars::prelude::*;

use crate::error::{Error, Result};
use crate::files::write_atomic_with;

mod rows;
pub use rows::{column_names, read_rows, to_table, write_rows};
pub(crate) use rows::{frame_rows, has_columns};

/// A table under construction: named columns of equal length.
#[derive(Debug, Default, Clone)]
pub struct Table {
    columns: Vec<polars::prelude::Column>,
}

impl Table {
    /// An empty table.
    pub fn new() -> Self {
        Self::default()
    }
    /// Adds a numeric column; None is an empty cell.
    pub fn f64(mut self, name: &str, values: Vec<Option<f64>>) -> Self {
        self.columns.push(polars::prelude::Column::new(name.into(), values));
        self
    }
    /// Adds a text column; None is an empty cell.
    pub fn str(mut self, name: &str, values: Vec<Option<String>>) -> Self {
        self.columns.push(polars::prelude::Column::new(name.into(), values));
        self
    }
    /// Adds a true/false column.
    pub fn bool(mut self, name: &str, values: Vec<Option<bool>>) -> Self {
        self.columns.push(polars::prelude::Column::new(name.into(), values));
        self
    }
    /// Adds an integer column.
    pub fn i64(mut self, name: &str, values: Vec<Option<i64>>) -> Self {
        self.columns.push(polars::prelude::Column::new(name.into(), values));
        self
    }

    pub(crate) fn into_frame(self) -> Result<DataFrame> {
        DataFrame::new_infer_height(self.columns).map_err(|e| Error::polars("inconsistent table", e))
    }

    /// Writes the table to `path`: Parquet for `.parquet`, CSV for `.csv`.
    pub fn write(self, path: &Path) -> Result<()> {
        let mut df = self.into_frame()?;
        write_frame(&mut df, path)
    }
}

/// The table formats glidelab writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// Comma-separated values.
    Csv,
    /// Apache Parquet.
    Parquet,
}

impl Format {
    /// The format of `path` by its extension; an error naming the file for another.
    pub fn of(path: &Path) -> Result<Format> {
        match path
            .extension()
            .and_then(|e| e.to_str())
            .map(|e| e.to_ascii_lowercase())
            .as_deref()
        {
            Some("csv") => Ok(Format::Csv),
            Some("parquet") | Some("pq") => Ok(Format::Parquet),
            _ => Err(Error::file(
                path,
                "unknown table format: use a .csv or .parquet extension",
            )),
        }
    }
}

/// Writes a polars frame atomically, in the format of the path's extension.
pub(crate) fn write_frame(df: &mut DataFrame, path: &Path) -> Result<()> {
    let format = Format::of(path)?;
    write_atomic_with(path, |f| match format {
        Format::Csv => CsvWriter::new(f)
            .include_header(true)
            .finish(df)
            .map_err(|e| Error::polars(format!("{}: cannot write", path.display()), e)),
        Format::Parquet => ParquetWriter::new(f)
            .finish(df)
            .map(|_| ())
            .map_err(|e| Error::polars(format!("{}: cannot write", path.display()), e)),
    })
}

/// Reads a CSV or Parquet table written by glidelab (or by any other tool).
pub fn read_frame(path: &Path) -> Result<DataFrame> {
    let format = Format::of(path)?;
    let res = match format {
        Format::Csv => CsvReadOptions::default()
            .with_has_header(true)
            .try_into_reader_with_file_path(Some(path.to_path_buf()))
            .and_then(|r| r.finish()),
        Format::Parquet => {
            // polars' Parquet reader panics on some damaged files (an index past the end of a
            // page, found by fuzzing): that is a damaged file, not a crash of glidelab.
            let read = std::panic::catch_unwind(|| {
                std::fs::File::open(path)
                    .map_err(PolarsError::from)
                    .and_then(|f| ParquetReader::new(f).finish())
            });
            match read {
                Ok(r) => r,
                Err(panic) => {
                    let why = panic
                        .downcast_ref::<String>()
                        .cloned()
                        .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
                        .unwrap_or_default();
                    return Err(Error::file(
                        path,
                        format!("damaged Parquet file: the reader failed ({why})"),
                    ));
                }
            }
        }
    };
    res.map_err(|e| Error::polars(format!("{}: cannot read the table", path.display()), e))
}

fn column<'a>(df: &'a DataFrame, name: &str) -> Result<&'a polars::prelude::Column> {
    df.column(name).map_err(|_| {
        let names: Vec<String> = df.get_column_names().iter().map(|s| s.to_string()).collect();
        Error::input(format!("no column '{name}' (the table has: {})", names.join(", ")))
    })
}

/// Column `name` cast to `dtype`, with an error naming the column and what it should hold.
fn cast(df: &DataFrame, name: &str, dtype: DataType, what: &str) -> Result<polars::prelude::Column> {
    column(df, name)?
        .cast(&dtype)
        .map_err(|e| Error::polars(format!("column '{name}' is not {what}"), e))
}

fn chunked<T>(name: &str, ca: PolarsResult<T>) -> Result<T> {
    ca.map_err(|e| Error::polars(format!("column '{name}'"), e))
}

/// A column as numbers (integers are widened); empty cells are None.
pub fn column_f64(df: &DataFrame, name: &str) -> Result<Vec<Option<f64>>> {
    let c = cast(df, name, DataType::Float64, "numeric")?;
    let ca = chunked(name, c.f64())?;
    Ok((0..ca.len()).map(|i| ca.get(i)).collect())
}

/// A column as whole numbers; empty cells are None.
pub fn column_i64(df: &DataFrame, name: &str) -> Result<Vec<Option<i64>>> {
    let c = cast(df, name, DataType::Int64, "integer")?;
    let ca = chunked(name, c.i64())?;
    Ok((0..ca.len()).map(|i| ca.get(i)).collect())
}

/// A column as text (numbers are formatted); empty cells are None.
pub fn column_str(df: &DataFrame, name: &str) -> Result<Vec<Option<String>>> {
    let c = cast(df, name, DataType::String, "text")?;
    let ca = chunked(name, c.str())?;
    Ok((0..ca.len()).map(|i| ca.get(i).map(str::to_string)).collect())
}

/// A column as true/false; empty cells are None.
pub fn column_bool(df: &DataFrame, name: &str) -> Result<Vec<Option<bool>>> {
    let c = cast(df, name, DataType::Boolean, "true/false")?;
    let ca = chunked(name, c.bool())?;
    Ok((0..ca.len()).map(|i| ca.get(i)).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_and_parquet_round_trip() {
        let dir = tempfile::tempdir().unwrap();
        for name in ["t.csv", "t.parquet"] {
            let p = dir.path().join(name);
            Table::new()
                .f64("x_m", vec![Some(1.5), None])
                .str("reason", vec![None, Some("no glide".into())])
                .write(&p)
                .unwrap();
            let df = read_frame(&p).unwrap();
            assert_eq!(df.height(), 2, "{name}");
            let x = df.column("x_m").unwrap().f64().unwrap();
            assert_eq!(x.get(0), Some(1.5));
            assert_eq!(x.get(1), None);
            let r = df.column("reason").unwrap().str().unwrap();
            assert_eq!(r.get(1), Some("no glide"));
        }
        // No temporary files are left behind.
        let left: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(left.len(), 2, "{left:?}");
    }

    #[test]
    fn failed_write_leaves_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("out.csv");
        let r = write_atomic_with(&p, |_| Err(Error::input("simulated failure")));
        assert!(r.unwrap_err().to_string().contains("simulated failure"));
        assert!(!p.exists());
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
        assert!(Format::of(Path::new("x.xlsx")).is_err());
    }
}
