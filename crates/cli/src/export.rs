//! `exo export LOG --format csv|parquet --out DIR`: one table per channel (`sensor`, `torque`,
//! `diagnostics`, `truth`, `events`), each with a `time_s` column (the tick in seconds) first,
//! then one column per field element, named as in Foxglove plots: `angle.left_hip`,
//! `frf_heel.left`, `phase.right`. Columns follow the schema tables of `exo_log::schema`, so a
//! field added there is exported with no change here.
//!
//! The log is streamed: rows are written in batches of [`BATCH`], so memory stays flat with the
//! log's length. Floats are written exactly: Parquet `FLOAT` holds their bits, CSV uses the
//! shortest decimal that reads back to the same `f32`.

use anyhow::{Context, bail};
use arrow_array::{ArrayRef, Float32Array, Float64Array, RecordBatch, StringArray, UInt64Array};
use arrow_schema::{DataType, Field, Schema};
use exo_frames::{Joint, Leg};
use exo_log::schema::{DiagnosticsCodec, EventCodec, SensorCodec, TorqueCodec, TruthCodec};
use exo_log::{Cell, Message};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Rows per written batch (Parquet row group, CSV flush).
const BATCH: usize = 65_536;

/// Table formats.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// Comma-separated values with a header row.
    Csv,
    /// Apache Parquet (zstd-compressed), through the arrow crates.
    Parquet,
}

/// Arguments of `exo export`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The MCAP log.
    #[arg(value_name = "LOG.mcap")]
    pub log: PathBuf,
    /// Table format.
    #[arg(long, value_enum, default_value_t = Format::Csv)]
    pub format: Format,
    /// Directory for the tables (created if missing): sensor.csv, torque.csv, …
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
}

/// The name of element `i` of a field of `n` elements: joints for 4, legs for 2 (forward/up
/// for the sagittal vectors of the truth frame), the index otherwise.
fn element(field: &str, i: usize, n: usize) -> String {
    match n {
        4 => Joint::ALL[i].name().to_string(),
        2 if matches!(field, "stabiliser_force" | "pelvis_position") => {
            ["forward", "up"][i].to_string()
        }
        2 => Leg::ALL[i].name().to_string(),
        _ => i.to_string(),
    }
}

#[derive(Debug)]
enum Column {
    U64(Vec<u64>),
    F32(Vec<f32>),
    Str(Vec<String>),
}

/// One channel's table being filled.
struct Table {
    name: &'static str,
    columns: Vec<(String, Column)>,
    time: Vec<f64>,
    rows: usize,
    sink: Option<Sink>,
    dir: PathBuf,
    format: Format,
}

enum Sink {
    Csv(BufWriter<File>),
    Parquet(Box<parquet::arrow::ArrowWriter<File>>),
}

impl Table {
    fn new(name: &'static str, dir: &Path, format: Format) -> Table {
        Table {
            name,
            columns: Vec::new(),
            time: Vec::new(),
            rows: 0,
            sink: None,
            dir: dir.to_path_buf(),
            format,
        }
    }

    /// Adds one row: `time_s` and the frame's cells.
    fn push(
        &mut self,
        tick: u64,
        cells: impl FnOnce(&mut dyn FnMut(&'static str, Option<usize>, Cell<'_>)),
    ) -> anyhow::Result<()> {
        self.time.push(tick as f64 / 1000.0);
        let first = self.rows == 0 && self.columns.is_empty();
        let mut names: Vec<(&'static str, Option<usize>)> = Vec::new();
        let mut k = 0;
        let cols = &mut self.columns;
        cells(&mut |field, i, v| {
            if field == "reserved" {
                return; // zero by contract
            }
            if first {
                names.push((field, i));
                cols.push((
                    String::new(),
                    match v {
                        Cell::U64(_) => Column::U64(Vec::new()),
                        Cell::F32(_) => Column::F32(Vec::new()),
                        Cell::Str(_) => Column::Str(Vec::new()),
                    },
                ));
            }
            if let Some((_, c)) = cols.get_mut(k) {
                match (c, v) {
                    (Column::U64(c), Cell::U64(x)) => c.push(x),
                    (Column::F32(c), Cell::F32(x)) => c.push(x),
                    (Column::Str(c), Cell::Str(x)) => c.push(x.to_string()),
                    _ => {}
                }
            }
            k += 1;
        });
        if first {
            // Name the columns now that every field's length is known.
            for (j, (field, i)) in names.iter().enumerate() {
                let n = names.iter().filter(|(f, _)| f == field).count();
                self.columns[j].0 = match i {
                    Some(i) => format!("{field}.{}", element(field, *i, n)),
                    None => field.to_string(),
                };
            }
        }
        self.rows += 1;
        if self.time.len() >= BATCH {
            self.flush()?;
        }
        Ok(())
    }

    fn batch(&mut self) -> anyhow::Result<RecordBatch> {
        let mut fields = vec![Field::new("time_s", DataType::Float64, false)];
        let mut arrays: Vec<ArrayRef> =
            vec![Arc::new(Float64Array::from(std::mem::take(&mut self.time)))];
        for (name, c) in &mut self.columns {
            let (ty, a): (DataType, ArrayRef) = match c {
                Column::U64(v) => (
                    DataType::UInt64,
                    Arc::new(UInt64Array::from(std::mem::take(v))),
                ),
                Column::F32(v) => (
                    DataType::Float32,
                    Arc::new(Float32Array::from(std::mem::take(v))),
                ),
                Column::Str(v) => (
                    DataType::Utf8,
                    Arc::new(StringArray::from(std::mem::take(v))),
                ),
            };
            fields.push(Field::new(name.as_str(), ty, false));
            arrays.push(a);
        }
        Ok(RecordBatch::try_new(Arc::new(Schema::new(fields)), arrays)?)
    }

    fn flush(&mut self) -> anyhow::Result<()> {
        if self.time.is_empty() {
            return Ok(());
        }
        let batch = self.batch()?;
        if self.sink.is_none() {
            self.sink = Some(self.open(&batch)?);
        }
        match self.sink.as_mut() {
            Some(Sink::Csv(w)) => write_csv(w, &batch)?,
            Some(Sink::Parquet(w)) => w.write(&batch)?,
            None => {}
        }
        Ok(())
    }

    fn path(&self) -> PathBuf {
        let ext = match self.format {
            Format::Csv => "csv",
            Format::Parquet => "parquet",
        };
        self.dir.join(format!("{}.{ext}", self.name))
    }

    fn open(&self, batch: &RecordBatch) -> anyhow::Result<Sink> {
        let path = self.path();
        let file = File::create(&path).with_context(|| format!("creating {}", path.display()))?;
        Ok(match self.format {
            Format::Csv => {
                let mut w = BufWriter::new(file);
                write_csv_header(&mut w, batch)?;
                Sink::Csv(w)
            }
            Format::Parquet => Sink::Parquet(Box::new(parquet_writer(file, batch)?)),
        })
    }

    /// Writes what is left and closes the file; returns its path and row count (none written
    /// for a channel the log does not have).
    fn finish(mut self) -> anyhow::Result<Option<(PathBuf, usize)>> {
        self.flush()?;
        let path = self.path();
        match self.sink.take() {
            Some(Sink::Csv(mut w)) => w.flush()?,
            Some(Sink::Parquet(w)) => {
                w.close()?;
            }
            None => return Ok(None),
        }
        Ok(Some((path, self.rows)))
    }
}

/// Writes the CSV header row: the batch's column names.
pub fn write_csv_header(w: &mut impl Write, batch: &RecordBatch) -> anyhow::Result<()> {
    let names: Vec<&str> = batch
        .schema_ref()
        .fields()
        .iter()
        .map(|f| f.name().as_str())
        .collect();
    writeln!(w, "{}", names.join(","))?;
    Ok(())
}

/// A Parquet writer (zstd) for batches of this one's schema.
pub fn parquet_writer(
    file: File,
    batch: &RecordBatch,
) -> anyhow::Result<parquet::arrow::ArrowWriter<File>> {
    let props = parquet::file::properties::WriterProperties::builder()
        .set_compression(parquet::basic::Compression::ZSTD(Default::default()))
        .build();
    Ok(parquet::arrow::ArrowWriter::try_new(
        file,
        batch.schema(),
        Some(props),
    )?)
}

/// Writes a batch's rows as CSV (no header): floats in their shortest exact decimal, a null as
/// an empty cell, text quoted when it holds a comma, a quote or a line break. `exo sweep`'s
/// results table is written by it too.
pub fn write_csv(w: &mut impl Write, batch: &RecordBatch) -> anyhow::Result<()> {
    let cols = batch.columns();
    for row in 0..batch.num_rows() {
        for (j, c) in cols.iter().enumerate() {
            if j > 0 {
                w.write_all(b",")?;
            }
            if c.is_null(row) {
                continue;
            }
            let any = c.as_any();
            if let Some(a) = any.downcast_ref::<Float64Array>() {
                write!(w, "{}", a.value(row))?;
            } else if let Some(a) = any.downcast_ref::<Float32Array>() {
                // `{}` of an f32 is the shortest decimal that parses back to the same bits.
                write!(w, "{}", a.value(row))?;
            } else if let Some(a) = any.downcast_ref::<UInt64Array>() {
                write!(w, "{}", a.value(row))?;
            } else if let Some(a) = any.downcast_ref::<StringArray>() {
                let s = a.value(row);
                if s.contains([',', '"', '\n', '\r']) {
                    write!(w, "\"{}\"", s.replace('"', "\"\""))?;
                } else {
                    w.write_all(s.as_bytes())?;
                }
            }
        }
        w.write_all(b"\n")?;
    }
    Ok(())
}

/// Runs `exo export`.
pub fn run(args: Args) -> anyhow::Result<std::process::ExitCode> {
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let mut tables = [
        Table::new("sensor", &args.out, args.format),
        Table::new("torque", &args.out, args.format),
        Table::new("diagnostics", &args.out, args.format),
        Table::new("truth", &args.out, args.format),
        Table::new("events", &args.out, args.format),
    ];
    let mut failed: Option<anyhow::Error> = None;
    let summary = exo_log::stream(&args.log, exo_log::Channels::ALL, &mut |m| {
        if failed.is_some() {
            return;
        }
        let r = match &m {
            Message::Sensor(f) => tables[0].push(f.tick, |o| SensorCodec::cells(f, o)),
            Message::Torque(f) => tables[1].push(f.tick, |o| TorqueCodec::cells(f, o)),
            Message::Diagnostics(f) => tables[2].push(f.tick, |o| DiagnosticsCodec::cells(f, o)),
            Message::Truth(f) => tables[3].push(f.tick, |o| TruthCodec::cells(f, o)),
            Message::Event(e) => {
                let r = e.to_record();
                tables[4].push(r.tick, |o| EventCodec::cells(&r, o))
            }
            // The controller's inputs are replay's (`exo replay`); the tables are the frames.
            Message::RobotDescription(_) | Message::Input(_) => Ok(()),
        };
        if let Err(e) = r {
            failed = Some(e);
        }
    })
    .with_context(|| format!("cannot export {}", args.log.display()))?;
    if let Some(e) = failed {
        return Err(e);
    }
    if let Some(why) = &summary.truncated {
        eprintln!(
            "exo export: warning: {} is incomplete; exporting what was readable: {why}",
            args.log.display()
        );
    }
    let mut any = false;
    for t in tables {
        if let Some((path, rows)) = t.finish()? {
            crate::out::outln!("{} ({rows} rows)", path.display());
            any = true;
        }
    }
    if !any {
        bail!("{} has no frames or events to export", args.log.display());
    }
    Ok(std::process::ExitCode::SUCCESS)
}
