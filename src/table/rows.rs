//! Typed rows for tables: a `#[derive(Serialize)]` struct per row becomes a polars frame
//! ([`to_table`]), and a CSV or Parquet file becomes `Vec<T>` of a `#[derive(Deserialize)]` struct
//! ([`read_rows`]). A stage's writer and its readers share the row type, so a column exists once,
//! as a field: renamed, it renames in the file and breaks every reader that names it at compile
//! time.
//!
//! Cells are numbers (f64 or whole), text (strings and unit enum variants, as serde names them),
//! true/false, or empty (`None`). A column's type is its first non-empty cell's; a column with
//! no value at all is written as an empty numeric column.

use std::path::Path;

use polars::prelude::{AnyValue, DataFrame};
use serde::de::DeserializeOwned;
use serde::ser::{self, Impossible, Serialize};

use super::{read_frame, Format, Table};
use crate::error::{Error, Result};

/// One cell of a row.
#[derive(Debug, Clone, PartialEq)]
enum Cell {
    Empty,
    F64(f64),
    I64(i64),
    Bool(bool),
    Str(String),
    /// A whole row: the fields of a struct.
    Row(Vec<(&'static str, Cell)>),
}

/// Why a value does not fit in a cell.
#[derive(Debug)]
struct NotACell(String);

impl std::fmt::Display for NotACell {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}
impl std::error::Error for NotACell {}
impl ser::Error for NotACell {
    fn custom<T: std::fmt::Display>(msg: T) -> Self {
        NotACell(msg.to_string())
    }
}

/// A struct's fields as cells, in declaration order (what a row becomes).
struct StructCells(Vec<(&'static str, Cell)>);

impl ser::SerializeStruct for StructCells {
    type Ok = Cell;
    type Error = NotACell;
    fn serialize_field<T: ?Sized + Serialize>(
        &mut self,
        key: &'static str,
        value: &T,
    ) -> std::result::Result<(), NotACell> {
        match value
            .serialize(CellSerializer)
            .map_err(|e| NotACell(format!("field {key}: {e}")))?
        {
            Cell::Row(_) => Err(NotACell(format!("field {key}: a nested struct does not fit a cell"))),
            cell => {
                self.0.push((key, cell));
                Ok(())
            }
        }
    }
    fn end(self) -> std::result::Result<Cell, NotACell> {
        Ok(Cell::Row(self.0))
    }
}

/// One field's value as a cell.
struct CellSerializer;

macro_rules! whole {
    ($($f:ident: $t:ty),*) => {$(
        fn $f(self, v: $t) -> std::result::Result<Cell, NotACell> {
            i64::try_from(v).map(Cell::I64).map_err(|_| NotACell(format!("{v} does not fit a whole-number column")))
        }
    )*};
}

impl ser::Serializer for CellSerializer {
    type Ok = Cell;
    type Error = NotACell;
    type SerializeSeq = Impossible<Cell, NotACell>;
    type SerializeTuple = Impossible<Cell, NotACell>;
    type SerializeTupleStruct = Impossible<Cell, NotACell>;
    type SerializeTupleVariant = Impossible<Cell, NotACell>;
    type SerializeMap = Impossible<Cell, NotACell>;
    type SerializeStruct = StructCells;
    type SerializeStructVariant = Impossible<Cell, NotACell>;

    whole!(serialize_i8: i8, serialize_i16: i16, serialize_i32: i32, serialize_i64: i64,
        serialize_u8: u8, serialize_u16: u16, serialize_u32: u32, serialize_u64: u64);
    fn serialize_bool(self, v: bool) -> std::result::Result<Cell, NotACell> {
        Ok(Cell::Bool(v))
    }
    fn serialize_f32(self, v: f32) -> std::result::Result<Cell, NotACell> {
        Ok(Cell::F64(v as f64))
    }
    fn serialize_f64(self, v: f64) -> std::result::Result<Cell, NotACell> {
        Ok(Cell::F64(v))
    }
    fn serialize_char(self, v: char) -> std::result::Result<Cell, NotACell> {
        Ok(Cell::Str(v.to_string()))
    }
    fn serialize_str(self, v: &str) -> std::result::Result<Cell, NotACell> {
        Ok(Cell::Str(v.to_string()))
    }
    fn serialize_none(self) -> std::result::Result<Cell, NotACell> {
        Ok(Cell::Empty)
    }
    fn serialize_some<T: ?Sized + Serialize>(self, v: &T) -> std::result::Result<Cell, NotACell> {
        v.serialize(self)
    }
    fn serialize_unit(self) -> std::result::Result<Cell, NotACell> {
        Ok(Cell::Empty)
    }
    fn serialize_unit_struct(self, _: &'static str) -> std::result::Result<Cell, NotACell> {
        Ok(Cell::Empty)
    }
    fn serialize_unit_variant(
        self,
        _: &'static str,
        _: u32,
        variant: &'static str,
    ) -> std::result::Result<Cell, NotACell> {
        Ok(Cell::Str(variant.to_string()))
    }
    fn serialize_newtype_struct<T: ?Sized + Serialize>(
        self,
        _: &'static str,
        v: &T,
    ) -> std::result::Result<Cell, NotACell> {
        v.serialize(self)
    }
    fn serialize_bytes(self, _: &[u8]) -> std::result::Result<Cell, NotACell> {
        Err(NotACell("bytes do not fit a cell".into()))
    }
    fn serialize_newtype_variant<T: ?Sized + Serialize>(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        _: &T,
    ) -> std::result::Result<Cell, NotACell> {
        Err(NotACell("an enum with data does not fit a cell".into()))
    }
    fn serialize_seq(self, _: Option<usize>) -> std::result::Result<Self::SerializeSeq, NotACell> {
        Err(NotACell("a list does not fit a cell".into()))
    }
    fn serialize_tuple(self, _: usize) -> std::result::Result<Self::SerializeTuple, NotACell> {
        Err(NotACell("a tuple does not fit a cell".into()))
    }
    fn serialize_tuple_struct(
        self,
        _: &'static str,
        _: usize,
    ) -> std::result::Result<Self::SerializeTupleStruct, NotACell> {
        Err(NotACell("a tuple does not fit a cell".into()))
    }
    fn serialize_tuple_variant(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        _: usize,
    ) -> std::result::Result<Self::SerializeTupleVariant, NotACell> {
        Err(NotACell("an enum with data does not fit a cell".into()))
    }
    fn serialize_map(self, _: Option<usize>) -> std::result::Result<Self::SerializeMap, NotACell> {
        Err(NotACell("a map does not fit a cell".into()))
    }
    fn serialize_struct(self, _: &'static str, len: usize) -> std::result::Result<StructCells, NotACell> {
        Ok(StructCells(Vec::with_capacity(len)))
    }
    fn serialize_struct_variant(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        _: usize,
    ) -> std::result::Result<Self::SerializeStructVariant, NotACell> {
        Err(NotACell("an enum with data does not fit a cell".into()))
    }
}

/// One column being filled, typed by its first non-empty cell: 16 bytes a cell or less (an
/// `Option` of the value), where a [`Cell`] takes 32.
#[derive(Debug, Clone)]
enum Builder {
    /// No value yet: this many empty cells.
    Empty(usize),
    F64(Vec<Option<f64>>),
    I64(Vec<Option<i64>>),
    Bool(Vec<Option<bool>>),
    Str(Vec<Option<String>>),
}

impl Builder {
    /// A column of no cells typed as `self` (the type a chunk's columns take from a whole scan).
    fn emptied(&self, capacity: usize) -> Builder {
        match self {
            Builder::Empty(_) => Builder::Empty(0),
            Builder::F64(_) => Builder::F64(Vec::with_capacity(capacity)),
            Builder::I64(_) => Builder::I64(Vec::with_capacity(capacity)),
            Builder::Bool(_) => Builder::Bool(Vec::with_capacity(capacity)),
            Builder::Str(_) => Builder::Str(Vec::with_capacity(capacity)),
        }
    }

    /// The column typed by `cell`, holding `n` empty cells (a column whose first values were empty).
    fn typed(cell: &Cell, n: usize) -> Builder {
        match cell {
            Cell::I64(_) => Builder::I64(vec![None; n]),
            Cell::Bool(_) => Builder::Bool(vec![None; n]),
            Cell::Str(_) => Builder::Str(vec![None; n]),
            _ => Builder::F64(vec![None; n]),
        }
    }

    /// Appends a cell; `false` where its kind is not the column's (a whole number in a numeric
    /// column is widened).
    fn push(&mut self, cell: Cell) -> bool {
        if let Builder::Empty(n) = *self {
            if cell == Cell::Empty {
                *self = Builder::Empty(n + 1);
                return true;
            }
            *self = Builder::typed(&cell, n);
        }
        match (self, cell) {
            (Builder::F64(v), Cell::F64(x)) => v.push(Some(x)),
            (Builder::F64(v), Cell::I64(x)) => v.push(Some(x as f64)),
            (Builder::F64(v), Cell::Empty) => v.push(None),
            (Builder::I64(v), Cell::I64(x)) => v.push(Some(x)),
            (Builder::I64(v), Cell::Empty) => v.push(None),
            (Builder::Bool(v), Cell::Bool(x)) => v.push(Some(x)),
            (Builder::Bool(v), Cell::Empty) => v.push(None),
            (Builder::Str(v), Cell::Str(x)) => v.push(Some(x)),
            (Builder::Str(v), Cell::Empty) => v.push(None),
            _ => return false,
        }
        true
    }

    /// The column into the table; a column with no value at all is numeric.
    fn into_table(self, t: Table, name: &str) -> Table {
        match self {
            Builder::Empty(n) => t.f64(name, vec![None; n]),
            Builder::F64(v) => t.f64(name, v),
            Builder::I64(v) => t.i64(name, v),
            Builder::Bool(v) => t.bool(name, v),
            Builder::Str(v) => t.str(name, v),
        }
    }
}

/// Rows going into typed columns, one [`Builder`] per field.
struct Columns {
    names: Vec<&'static str>,
    builders: Vec<Builder>,
}

impl Columns {
    /// Columns for row type `T`, typed as their first non-empty cell says.
    fn of<T: Serialize + Default>() -> Columns {
        let names = column_names::<T>();
        let builders = vec![Builder::Empty(0); names.len()];
        Columns { names, builders }
    }

    /// Drops the cells, keeping the types.
    fn clear(&mut self) {
        for b in &mut self.builders {
            *b = b.emptied(0);
        }
    }

    /// The same columns, typed the same, with no cells (for the next chunk of rows).
    fn emptied(&self, capacity: usize) -> Columns {
        Columns {
            names: self.names.clone(),
            builders: self.builders.iter().map(|b| b.emptied(capacity)).collect(),
        }
    }

    /// Appends row `row`, the table's row number `i` (from 0, for the errors).
    fn push<T: Serialize>(&mut self, i: usize, row: &T) -> Result<()> {
        let cells = row_cells(row).map_err(|e| Error::input(format!("table row {}: {e}", i + 1)))?;
        if cells.len() != self.names.len() {
            return Err(Error::input(format!(
                "table row {}: {} fields where the row type has {}",
                i + 1,
                cells.len(),
                self.names.len()
            )));
        }
        for ((name, cell), b) in cells.into_iter().zip(&mut self.builders) {
            if !b.push(cell) {
                return Err(Error::input(format!(
                    "table column {name}: cells of more than one kind"
                )));
            }
        }
        Ok(())
    }

    fn into_table(self) -> Table {
        let mut t = Table::new();
        for (name, b) in self.names.into_iter().zip(self.builders) {
            t = b.into_table(t, name);
        }
        t
    }
}

/// Rows as a table: one column per field, in the struct's order, named as serde names the field.
/// With no rows, the columns are still there (from `T::default()`), empty.
pub fn to_table<T: Serialize + Default>(rows: &[T]) -> Result<Table> {
    let mut columns = Columns::of::<T>();
    for (i, row) in rows.iter().enumerate() {
        columns.push(i, row)?;
    }
    Ok(columns.into_table())
}

/// How many rows go into one of a Parquet file's row groups: the rows are turned into columns a
/// group at a time, so that writing a long track holds some 4 MB of columns (its 14 fields of 16
/// bytes or less), not a copy of the whole track.
const PARQUET_GROUP_ROWS: usize = 16_384;

/// Writes rows as Parquet into `f`, a row group of [`PARQUET_GROUP_ROWS`] at a time. The columns'
/// types come from a first scan over every row (a column empty in the first group may hold text
/// later), so that every group has the file's schema.
fn write_parquet<T: Serialize + Default>(rows: &[T], f: &mut std::fs::File, path: &Path) -> Result<()> {
    let cannot = |e| Error::polars(format!("{}: cannot write", path.display()), e);
    let mut types = Columns::of::<T>();
    for (i, row) in rows.iter().enumerate() {
        types.push(i, row)?;
        types.clear();
    }
    let schema = types.emptied(0).into_table().into_frame()?.schema().clone();
    let mut writer = polars::prelude::ParquetWriter::new(f)
        .batched(&schema)
        .map_err(cannot)?;
    for (k, chunk) in rows.chunks(PARQUET_GROUP_ROWS).enumerate() {
        let mut columns = types.emptied(chunk.len());
        for (j, row) in chunk.iter().enumerate() {
            columns.push(k * PARQUET_GROUP_ROWS + j, row)?;
        }
        writer
            .write_batch(&columns.into_table().into_frame()?)
            .map_err(cannot)?;
    }
    writer.finish().map(|_| ()).map_err(cannot)
}

/// A row's fields as cells.
fn row_cells<T: Serialize>(row: &T) -> std::result::Result<Vec<(&'static str, Cell)>, NotACell> {
    match row.serialize(CellSerializer)? {
        Cell::Row(cells) => Ok(cells),
        _ => Err(NotACell("a table row must be a struct".into())),
    }
}

/// The column names of row type `T`, in order.
pub fn column_names<T: Serialize + Default>() -> Vec<&'static str> {
    row_cells(&T::default())
        .map(|c| c.into_iter().map(|c| c.0).collect())
        .unwrap_or_default()
}

/// Whether the table at `path` has every column of row type `T` (its header is read, not the rows).
pub(crate) fn has_columns<T: Serialize + Default>(path: &Path) -> Result<bool> {
    let header: Vec<String> = match Format::of(path)? {
        Format::Csv => {
            let mut rdr = csv::ReaderBuilder::new()
                .trim(csv::Trim::All)
                .from_path(path)
                .map_err(|e| Error::csv(path, e))?;
            rdr.headers()
                .map_err(|e| Error::csv(path, e))?
                .iter()
                .map(str::to_string)
                .collect()
        }
        Format::Parquet => read_frame(path)?
            .get_column_names()
            .iter()
            .map(|s| s.to_string())
            .collect(),
    };
    Ok(column_names::<T>().iter().all(|c| header.iter().any(|h| h == c)))
}

/// Writes rows as CSV or Parquet (by the extension), atomically.
///
/// CSV goes straight from the rows to the file through the csv crate (the same crate that reads it
/// back); only Parquet goes through a polars frame, which CSV does not need and which cost more
/// than solving a 90,000-row scan.
pub fn write_rows<T: Serialize + Default>(rows: &[T], path: &Path) -> Result<()> {
    match Format::of(path)? {
        Format::Csv => crate::files::write_atomic_with(path, |f| {
            let mut w = csv::WriterBuilder::new().buffer_capacity(1 << 16).from_writer(f);
            if rows.is_empty() {
                w.write_record(column_names::<T>()).map_err(|e| Error::csv(path, e))?;
            }
            for (i, row) in rows.iter().enumerate() {
                w.serialize(row)
                    .map_err(|e| Error::input(format!("{}: table row {}: {e}", path.display(), i + 1)))?;
            }
            w.flush().map_err(|e| Error::io(path, "cannot write", e))
        }),
        Format::Parquet => crate::files::write_atomic_with(path, |f| write_parquet(rows, f, path)),
    }
}

/// Reads a CSV or Parquet table into rows of `T`. Columns are matched by name (their order and
/// any extra columns do not matter); an empty cell is `None`. Errors name the file and the line.
pub fn read_rows<T: DeserializeOwned>(path: &Path) -> Result<Vec<T>> {
    match Format::of(path)? {
        Format::Csv => {
            let mut rdr = csv::ReaderBuilder::new()
                .trim(csv::Trim::All)
                .from_path(path)
                .map_err(|e| Error::csv(path, e))?;
            let mut rows = Vec::new();
            for (i, rec) in rdr.deserialize().enumerate() {
                rows.push(rec.map_err(|e: csv::Error| Error::line(path, i + 2, csv_message(&e)))?);
            }
            Ok(rows)
        }
        Format::Parquet => frame_rows(&read_frame(path)?).map_err(|(i, e)| Error::line(path, i + 1, e)),
    }
}

/// What csv says of a row, without the position it also gives (the line is named separately).
fn csv_message(e: &csv::Error) -> String {
    match e.kind() {
        csv::ErrorKind::Deserialize { err, .. } => match err.field() {
            Some(f) => format!("field {}: {}", f + 1, err.kind()),
            None => err.kind().to_string(),
        },
        _ => e.to_string(),
    }
}

/// The rows of a frame (each cell goes through JSON's data model, so the frame's types carry over);
/// an error gives the row's index.
pub(crate) fn frame_rows<T: DeserializeOwned>(df: &DataFrame) -> std::result::Result<Vec<T>, (usize, String)> {
    let cols = df.columns();
    (0..df.height())
        .map(|i| {
            let mut m = serde_json::Map::new();
            for c in cols {
                let v = c.get(i).map_err(|e| (i, e.to_string()))?;
                let j = match v {
                    AnyValue::Null => serde_json::Value::Null,
                    AnyValue::Boolean(b) => b.into(),
                    AnyValue::String(s) => s.into(),
                    AnyValue::StringOwned(s) => s.as_str().into(),
                    AnyValue::Float64(x) => x.into(),
                    AnyValue::Float32(x) => (x as f64).into(),
                    AnyValue::Int64(x) => x.into(),
                    AnyValue::Int32(x) => x.into(),
                    AnyValue::UInt64(x) => x.into(),
                    AnyValue::UInt32(x) => x.into(),
                    other => return Err((i, format!("column {}: unsupported cell {other:?}", c.name()))),
                };
                m.insert(c.name().to_string(), j);
            }
            serde_json::from_value(serde_json::Value::Object(m)).map_err(|e| (i, e.to_string()))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::{Deserialize, Serialize};

    #[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
    #[serde(rename_all = "snake_case")]
    enum Kind {
        #[default]
        Descent,
        OutOfView,
    }

    #[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
    struct Row {
        id: String,
        frame: usize,
        x_m: Option<f64>,
        kind: Kind,
        steady: bool,
        reason: Option<String>,
    }

    fn rows() -> Vec<Row> {
        vec![
            Row {
                id: "t1".into(),
                frame: 0,
                x_m: Some(0.00008310038495190529),
                kind: Kind::Descent,
                steady: true,
                reason: None,
            },
            Row {
                id: "007".into(),
                frame: 1,
                x_m: None,
                kind: Kind::OutOfView,
                steady: false,
                reason: Some("no glide, really".into()),
            },
        ]
    }

    #[test]
    fn rows_round_trip_through_csv_and_parquet() {
        let dir = tempfile::tempdir().unwrap();
        for name in ["r.csv", "r.parquet"] {
            let p = dir.path().join(name);
            write_rows(&rows(), &p).unwrap();
            let back: Vec<Row> = read_rows(&p).unwrap();
            assert_eq!(back, rows(), "{name}");
        }
        let text = std::fs::read_to_string(dir.path().join("r.csv")).unwrap();
        write_rows::<Row>(&[], &dir.path().join("empty.csv")).unwrap();
        write_rows::<Row>(&[], &dir.path().join("empty.parquet")).unwrap();
        let empty = read_frame(&dir.path().join("empty.parquet")).unwrap();
        assert_eq!((empty.height(), empty.width()), (0, 6));
        assert_eq!(
            std::fs::read_to_string(dir.path().join("empty.csv")).unwrap(),
            "id,frame,x_m,kind,steady,reason\n"
        );
        assert_eq!(text.lines().next(), Some("id,frame,x_m,kind,steady,reason"));
        assert!(text.contains("t1,0,0.00008310038495190529,descent,true,\n"), "{text}");
        assert!(text.contains("007,1,,out_of_view,false,\"no glide, really\""), "{text}");
    }

    #[test]
    fn parquet_row_groups_share_the_types_of_the_whole_file() {
        // Three row groups; `reason` and `x_m` are empty all through the first and hold text and
        // numbers only in the last, so the types come from the whole scan, not the first group.
        let n = 2 * PARQUET_GROUP_ROWS + 10;
        let rows: Vec<Row> = (0..n)
            .map(|i| Row {
                id: format!("t{i}"),
                frame: i,
                x_m: (i > 2 * PARQUET_GROUP_ROWS).then_some(i as f64 * 0.5),
                kind: if i % 2 == 0 { Kind::Descent } else { Kind::OutOfView },
                steady: i % 3 == 0,
                reason: (i + 1 == n).then(|| "last".to_string()),
            })
            .collect();
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("long.parquet");
        write_rows(&rows, &p).unwrap();
        let back: Vec<Row> = read_rows(&p).unwrap();
        assert_eq!(back.len(), n);
        assert!(back == rows, "the rows read back differ from those written");
    }

    #[test]
    fn a_column_of_two_kinds_is_an_error() {
        #[derive(Default, Serialize)]
        struct Mixed {
            v: Option<MixedCell>,
        }
        #[derive(Serialize)]
        #[serde(untagged)]
        enum MixedCell {
            Number(f64),
            Text(String),
        }
        let rows = [
            Mixed {
                v: Some(MixedCell::Number(1.0)),
            },
            Mixed {
                v: Some(MixedCell::Text("a".into())),
            },
        ];
        let dir = tempfile::tempdir().unwrap();
        let e = write_rows(&rows, &dir.path().join("m.parquet"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("column v") && e.contains("more than one kind"), "{e}");
        assert!(!dir.path().join("m.parquet").exists());
    }

    #[test]
    fn a_bad_cell_names_the_file_and_line() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("bad.csv");
        std::fs::write(
            &p,
            "id,frame,x_m,kind,steady,reason\nt1,0,1.5,descent,true,\nt2,1,abc,descent,true,\n",
        )
        .unwrap();
        let e = read_rows::<Row>(&p).unwrap_err().to_string();
        assert!(
            e.contains("bad.csv") && e.contains("line 3") && e.contains("field 3"),
            "{e}"
        );
        std::fs::write(&p, "id,frame,x_m,kind,steady\nt1,0,1.5,sideways,true\n").unwrap();
        let e = read_rows::<Row>(&p).unwrap_err().to_string();
        assert!(e.contains("line 2") && e.contains("sideways"), "{e}");
    }
}
