//! The results table of a sweep, `DIR/results.csv` and `DIR/results.parquet`: one row per
//! trial that has a row, in grid order, with the columns `id`, each swept parameter (named by
//! its path), `seed`, `status`, `error`, `wall_s`, then every metric any row has (sorted by
//! name). A metric a row lacks is empty (null); a fault count an ok row lacks is 0 (the review
//! lists only the faults that were set). Written by `exo export`'s CSV and Parquet writers.

use super::row::Row;
use anyhow::Context;
use arrow_array::{ArrayRef, Float64Array, RecordBatch, StringArray, UInt64Array};
use arrow_schema::{DataType, Field, Schema};
use std::collections::BTreeSet;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The table as one record batch.
pub fn batch(params: &[String], rows: &[Row]) -> anyhow::Result<RecordBatch> {
    let metrics: BTreeSet<&String> = rows.iter().flat_map(|r| r.metrics.keys()).collect();
    let mut fields = vec![Field::new("id", DataType::Utf8, false)];
    let mut cols: Vec<ArrayRef> = vec![Arc::new(StringArray::from_iter_values(
        rows.iter().map(|r| r.id.as_str()),
    ))];
    for p in params {
        fields.push(Field::new(p, DataType::Float64, true));
        cols.push(Arc::new(Float64Array::from(
            rows.iter()
                .map(|r| r.params.get(p).copied())
                .collect::<Vec<_>>(),
        )));
    }
    fields.push(Field::new("seed", DataType::UInt64, false));
    cols.push(Arc::new(UInt64Array::from_iter_values(
        rows.iter().map(|r| r.seed),
    )));
    fields.push(Field::new("status", DataType::Utf8, false));
    cols.push(Arc::new(StringArray::from_iter_values(
        rows.iter().map(|r| r.status.as_str()),
    )));
    fields.push(Field::new("error", DataType::Utf8, true));
    cols.push(Arc::new(StringArray::from(
        rows.iter().map(|r| r.error.as_deref()).collect::<Vec<_>>(),
    )));
    fields.push(Field::new("wall_s", DataType::Float64, false));
    cols.push(Arc::new(Float64Array::from_iter_values(
        rows.iter().map(|r| r.wall_s),
    )));
    for m in metrics {
        fields.push(Field::new(m, DataType::Float64, true));
        let fault = m.starts_with("faults.");
        cols.push(Arc::new(Float64Array::from(
            rows.iter()
                .map(|r| {
                    r.metrics
                        .get(m)
                        .copied()
                        .or_else(|| (fault && r.ok()).then_some(0.0))
                })
                .collect::<Vec<_>>(),
        )));
    }
    Ok(RecordBatch::try_new(Arc::new(Schema::new(fields)), cols)?)
}

/// Writes both tables (each through a temporary file and a rename); returns their paths.
pub fn write(dir: &Path, params: &[String], rows: &[Row]) -> anyhow::Result<(PathBuf, PathBuf)> {
    let b = batch(params, rows)?;
    let csv = dir.join("results.csv");
    let parquet = dir.join("results.parquet");
    replace(&csv, |file| {
        let mut w = std::io::BufWriter::new(file);
        crate::export::write_csv_header(&mut w, &b)?;
        crate::export::write_csv(&mut w, &b)?;
        w.flush()?;
        Ok(())
    })?;
    replace(&parquet, |file| {
        let mut w = crate::export::parquet_writer(file, &b)?;
        w.write(&b)?;
        w.close()?;
        Ok(())
    })?;
    Ok((csv, parquet))
}

fn replace(
    path: &Path,
    fill: impl FnOnce(std::fs::File) -> anyhow::Result<()>,
) -> anyhow::Result<()> {
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("table");
    let tmp = path.with_file_name(format!(".{name}.tmp-{}", std::process::id()));
    let file =
        std::fs::File::create(&tmp).with_context(|| format!("creating {}", tmp.display()))?;
    fill(file).with_context(|| format!("writing {}", tmp.display()))?;
    std::fs::rename(&tmp, path).with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}
