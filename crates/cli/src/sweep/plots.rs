//! The plots of a sweep, `DIR/plots/*.png`: each metric against each swept parameter, the line
//! the mean over seeds and the band the range over seeds (min to max: with the few seeds of a
//! sweep a standard deviation says little), for the four families the issue asks for: effort
//! J_τm (`effort.png`), activation A (`activation.png`), swing frequency
//! (`swing_frequency.png`) and faults with lockstep misses (`faults.png`). With several
//! parameters each file is per parameter (`effort-by-PATH.png`) and each line holds the other
//! parameters at one of their values. Only ok rows are plotted. Drawn with plotters and the
//! bundled font, as `exo plot`.

use super::grid::Param;
use super::row::Row;
use anyhow::Context;
use plotters::prelude::*;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Image size, px.
const SIZE: (u32, u32) = (1200, 700);
/// Lines per plot at most (the rest are left out, and the caption says so).
const MAX_LINES: usize = 16;

/// A family of metrics: file name, caption, axis label, and which metrics belong to it.
struct Family {
    file: &'static str,
    caption: &'static str,
    unit: &'static str,
    member: fn(&str) -> bool,
    /// Whether a metric that is 0 in every trial is still drawn.
    keep_zero: bool,
}

const FAMILIES: &[Family] = &[
    Family {
        file: "effort",
        caption: "wearer effort J_τm (Lee & Sankai 2005 eq (12))",
        unit: "J_τm, N m",
        member: |m| m.starts_with("effort_nm."),
        keep_zero: false,
    },
    Family {
        file: "activation",
        caption: "activation level A per leg, phase, joint (Kawamoto & Sankai 2005 eq (1))",
        unit: "A, N m",
        member: |m| m.starts_with("activation_nm."),
        keep_zero: false,
    },
    Family {
        file: "swing_frequency",
        caption: "steady-state swing frequency (Aguirre-Ollinger et al. 2010 §8)",
        unit: "f, Hz",
        member: |m| m.starts_with("swing_frequency_hz."),
        keep_zero: false,
    },
    Family {
        file: "faults",
        caption: "fault onsets and lockstep misses",
        unit: "count",
        member: |m| m == "lockstep_misses" || (m.starts_with("faults.") && m.ends_with(".onsets")),
        keep_zero: true,
    },
];

/// One line: x → the values over seeds.
type Line = BTreeMap<u64, (f64, Vec<f64>)>;

/// A line's points: (x, mean, min, max) over seeds.
type Points = Vec<(f64, f64, f64, f64)>;

/// Writes every plot; returns their paths.
pub fn write(dir: &Path, params: &[Param], rows: &[Row]) -> anyhow::Result<Vec<PathBuf>> {
    let plots = dir.join("plots");
    std::fs::create_dir_all(&plots).with_context(|| format!("creating {}", plots.display()))?;
    crate::plot::register_font()?;
    let ok: Vec<&Row> = rows.iter().filter(|r| r.ok()).collect();
    let mut out = Vec::new();
    for fam in FAMILIES {
        let mut metrics: Vec<&String> = ok
            .iter()
            .flat_map(|r| r.metrics.keys())
            .filter(|m| (fam.member)(m))
            .collect();
        metrics.sort();
        metrics.dedup();
        metrics.retain(|m| {
            fam.keep_zero
                || ok
                    .iter()
                    .any(|r| r.metrics.get(*m).is_some_and(|v| *v != 0.0))
        });
        for (k, p) in params.iter().enumerate() {
            let name = if params.len() == 1 {
                format!("{}.png", fam.file)
            } else {
                format!(
                    "{}-by-{}.png",
                    fam.file,
                    p.path.replace(['[', ']', '/'], "_")
                )
            };
            // (metric, the other parameters' values) → line.
            let mut lines: BTreeMap<(String, String), Line> = BTreeMap::new();
            for r in &ok {
                let Some(x) = r.params.get(&p.path) else {
                    continue;
                };
                let others: Vec<String> = params
                    .iter()
                    .enumerate()
                    .filter(|(i, _)| *i != k)
                    .map(|(_, q)| {
                        format!("{}={}", q.path, r.params.get(&q.path).unwrap_or(&f64::NAN))
                    })
                    .collect();
                for m in &metrics {
                    let v = r.metrics.get(*m).copied().or(fam.keep_zero.then_some(0.0));
                    if let Some(v) = v.filter(|v| v.is_finite()) {
                        lines
                            .entry(((*m).clone(), others.join(" ")))
                            .or_default()
                            .entry(x.to_bits() ^ (1 << 63))
                            .or_insert((*x, Vec::new()))
                            .1
                            .push(v);
                    }
                }
            }
            let path = plots.join(name);
            draw(&path, fam, p, &lines)?;
            out.push(path);
        }
    }
    Ok(out)
}

fn draw(
    path: &Path,
    fam: &Family,
    p: &Param,
    lines: &BTreeMap<(String, String), Line>,
) -> anyhow::Result<()> {
    let root = BitMapBackend::new(path, SIZE).into_drawing_area();
    root.fill(&WHITE).map_err(|e| anyhow::anyhow!("{e}"))?;
    let summary: Vec<(String, Points)> = lines
        .iter()
        .take(MAX_LINES)
        .map(|((m, others), line)| {
            let mut pts: Points = line
                .values()
                .map(|(x, vs)| {
                    let mean = vs.iter().sum::<f64>() / vs.len() as f64;
                    let lo = vs.iter().copied().fold(f64::INFINITY, f64::min);
                    let hi = vs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                    (*x, mean, lo, hi)
                })
                .collect();
            pts.sort_by(|a, b| a.0.total_cmp(&b.0));
            let label = if others.is_empty() {
                m.clone()
            } else {
                format!("{m} ({others})")
            };
            (label, pts)
        })
        .collect();
    let (mut x0, mut x1) = (p.start.min(p.stop), p.start.max(p.stop));
    if x1 - x0 < 1e-12 {
        (x0, x1) = (x0 - 1.0, x1 + 1.0);
    }
    let (mut y0, mut y1) = summary
        .iter()
        .flat_map(|(_, pts)| pts.iter())
        .fold((f64::MAX, f64::MIN), |a, q| (a.0.min(q.2), a.1.max(q.3)));
    if y0 > y1 {
        (y0, y1) = (0.0, 1.0);
    }
    if y1 - y0 < 1e-9 {
        (y0, y1) = (y0 - 1.0, y1 + 1.0);
    }
    let pad = (y1 - y0) * 0.08;
    let xpad = (x1 - x0) * 0.03;
    let mut caption = format!("{}: mean over seeds, band min–max", fam.caption);
    if lines.is_empty() {
        caption.push_str(" — no such metric in any ok trial");
    } else if lines.len() > MAX_LINES {
        caption.push_str(&format!(" ({MAX_LINES} of {} lines)", lines.len()));
    }
    let mut chart = ChartBuilder::on(&root)
        .caption(caption, ("sans-serif", 20))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(75)
        .build_cartesian_2d((x0 - xpad)..(x1 + xpad), (y0 - pad)..(y1 + pad))
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    chart
        .configure_mesh()
        .x_desc(p.path.as_str())
        .y_desc(fam.unit)
        .label_style(("sans-serif", 15))
        .draw()
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    for (i, (label, pts)) in summary.iter().enumerate() {
        let color = Palette99::pick(i).to_rgba();
        if pts.len() > 1 {
            let band: Vec<(f64, f64)> = pts
                .iter()
                .map(|q| (q.0, q.3))
                .chain(pts.iter().rev().map(|q| (q.0, q.2)))
                .collect();
            chart
                .draw_series(std::iter::once(Polygon::new(
                    band,
                    color.mix(0.18).filled(),
                )))
                .map_err(|e| anyhow::anyhow!("{e}"))?;
        }
        let mean: Vec<(f64, f64)> = pts.iter().map(|q| (q.0, q.1)).collect();
        chart
            .draw_series(LineSeries::new(mean.clone(), color.stroke_width(2)))
            .map_err(|e| anyhow::anyhow!("{e}"))?
            .label(label.as_str())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
            });
        chart
            .draw_series(mean.iter().map(|q| Circle::new(*q, 4, color.filled())))
            .map_err(|e| anyhow::anyhow!("{e}"))?;
        // Error bars: the range over seeds at each value.
        chart
            .draw_series(
                pts.iter()
                    .map(|q| PathElement::new(vec![(q.0, q.2), (q.0, q.3)], color.stroke_width(1))),
            )
            .map_err(|e| anyhow::anyhow!("{e}"))?;
    }
    if !summary.is_empty() {
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font(("sans-serif", 14))
            .draw()
            .map_err(|e| anyhow::anyhow!("{e}"))?;
    }
    root.present()
        .with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}
