//! `exo plot LOG [LOG2] --out FILE.png|FILE.svg|FILE.html [--from S] [--to S]`: the figures a
//! reader of the papers expects, stacked in one image with the run's metadata as its title:
//!
//! 1. joint angles;
//! 2. commanded and rectangular-assist torques (the phase-sequence assist of Kawamoto & Sankai
//!    2005);
//! 3. heel and toe FRF per leg with each leg's phase as coloured bands (the phase sequences of
//!    Kawamoto & Sankai 2005 and Suzuki et al. 2007 switch on these forces);
//! 4. the wearer's muscle torque per joint, the proxy of the activation level (Kawamoto &
//!    Sankai 2005, eq (1)); with LOG2, LOG (solid) against LOG2 (dashed), e.g. assisted vs
//!    unassisted;
//! 5. the knee-swing race's per-cycle frequency and amplitude of the left knee
//!    (Aguirre-Ollinger et al. 2010, §8), for each log.
//!
//! Logs are streamed and every series is reduced to at most [`BUCKETS`] min/max buckets, so a
//! one-hour log plots in flat memory. HTML is the SVG inside a page with the run metadata.

use anyhow::{Context, bail};
use exo_frames::{JOINTS, Joint, LEGS, Leg, Phase};
use exo_log::Message;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// Buckets per series at most (each keeps a min and a max): about two per pixel column.
const BUCKETS: usize = 4096;
/// Image size, px.
const SIZE: (u32, u32) = (1600, 2000);
/// Peak detector hysteresis on the knee angle, rad.
const HYSTERESIS: f32 = 0.02;

/// Arguments of `exo plot`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The log; with a second log, muscle torque and race figures compare the two (LOG solid,
    /// LOG2 dashed).
    #[arg(value_name = "LOG.mcap", num_args = 1..=2, required = true)]
    pub logs: Vec<PathBuf>,
    /// Output: .png, .svg or .html.
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
    /// Start of the window, s of log time.
    #[arg(long, value_name = "S")]
    pub from: Option<f64>,
    /// End of the window, s of log time.
    #[arg(long, value_name = "S")]
    pub to: Option<f64>,
}

/// A min/max-bucketed time series that keeps its bucket count bounded by doubling the bucket
/// width as it grows.
#[derive(Clone, Debug, Default)]
struct Series {
    /// Bucket width, ticks.
    width: u64,
    first: Option<u64>,
    /// (min, max) per bucket.
    buckets: Vec<(f32, f32)>,
}

impl Series {
    fn push(&mut self, tick: u64, v: f32) {
        if !v.is_finite() {
            return;
        }
        let first = *self.first.get_or_insert(tick);
        if self.width == 0 {
            self.width = 1;
        }
        let mut i = ((tick.saturating_sub(first)) / self.width) as usize;
        while i >= BUCKETS {
            let merged = self
                .buckets
                .chunks(2)
                .map(|c| {
                    c.iter()
                        .fold((f32::MAX, f32::MIN), |a, b| (a.0.min(b.0), a.1.max(b.1)))
                })
                .collect();
            self.buckets = merged;
            self.width *= 2;
            i = ((tick - first) / self.width) as usize;
        }
        while self.buckets.len() <= i {
            self.buckets.push((f32::MAX, f32::MIN));
        }
        let b = &mut self.buckets[i];
        *b = (b.0.min(v), b.1.max(v));
    }

    /// Points to draw: each bucket's min and max at its time, s.
    fn points(&self) -> Vec<(f64, f64)> {
        let Some(first) = self.first else {
            return Vec::new();
        };
        let mut out = Vec::with_capacity(self.buckets.len() * 2);
        for (i, &(lo, hi)) in self.buckets.iter().enumerate() {
            if lo > hi {
                continue;
            }
            let t = (first + i as u64 * self.width) as f64 / 1000.0;
            out.push((t, f64::from(lo)));
            if hi != lo {
                out.push((t + self.width as f64 / 2000.0, f64::from(hi)));
            }
        }
        out
    }

    fn range(&self) -> Option<(f64, f64)> {
        let v: Vec<&(f32, f32)> = self.buckets.iter().filter(|b| b.0 <= b.1).collect();
        let lo = v.iter().map(|b| b.0).fold(f32::MAX, f32::min);
        let hi = v.iter().map(|b| b.1).fold(f32::MIN, f32::max);
        (!v.is_empty()).then_some((f64::from(lo), f64::from(hi)))
    }
}

/// Per-cycle frequency and amplitude of a swinging angle, from its maxima (hysteresis peak
/// detector): a cycle runs from one maximum to the next.
#[derive(Clone, Debug, Default)]
struct Cycles {
    rising: bool,
    extreme: Option<(u64, f32)>,
    last_max: Option<(u64, f32)>,
    min_since: f32,
    /// (time s, frequency Hz, amplitude rad)
    out: Vec<(f64, f64, f64)>,
}

impl Cycles {
    fn push(&mut self, tick: u64, a: f32) {
        if !a.is_finite() {
            return;
        }
        let Some((et, ev)) = self.extreme else {
            self.extreme = Some((tick, a));
            self.min_since = a;
            return;
        };
        self.min_since = self.min_since.min(a);
        if self.rising {
            if a > ev {
                self.extreme = Some((tick, a));
            } else if a < ev - HYSTERESIS {
                // A maximum at (et, ev).
                if let Some((pt, _)) = self.last_max
                    && self.out.len() < 1_000_000
                {
                    let period = (et - pt) as f64 / 1000.0;
                    let amp = f64::from(ev - self.min_since.min(ev)) / 2.0;
                    self.out.push((et as f64 / 1000.0, 1.0 / period, amp));
                }
                self.last_max = Some((et, ev));
                self.min_since = a;
                self.rising = false;
                self.extreme = Some((tick, a));
            }
        } else if a < ev {
            self.extreme = Some((tick, a));
        } else if a > ev + HYSTERESIS {
            self.rising = true;
            self.extreme = Some((tick, a));
        }
    }
}

/// Everything plotted from one log.
#[derive(Debug, Default)]
struct Figures {
    title: String,
    angle: [Series; JOINTS],
    commanded: [Series; JOINTS],
    assist: [Series; JOINTS],
    heel: [Series; LEGS],
    toe: [Series; LEGS],
    muscle: [Series; JOINTS],
    /// Per leg: (start tick, end tick, phase code) runs.
    phases: [Vec<(u64, u64, u8)>; LEGS],
    race: Cycles,
    span: Option<(u64, u64)>,
    truncated: Option<String>,
}

fn load(path: &Path, from: Option<u64>, to: Option<u64>) -> anyhow::Result<Figures> {
    let mut f = Figures::default();
    let inside = |k: u64| from.is_none_or(|a| k >= a) && to.is_none_or(|b| k <= b);
    let mut have_truth_angle = false;
    let summary = exo_log::stream(path, exo_log::Channels::ALL, &mut |m| match m {
        Message::Sensor(s) if inside(s.tick) => {
            f.span = Some(
                f.span
                    .map_or((s.tick, s.tick), |(a, b)| (a.min(s.tick), b.max(s.tick))),
            );
            for leg in 0..LEGS {
                f.heel[leg].push(s.tick, s.frf_heel[leg]);
                f.toe[leg].push(s.tick, s.frf_toe[leg]);
            }
            if !have_truth_angle {
                // Without truth (hardware logs): the sensed angles; their noise is far below
                // the peak detector's hysteresis.
                for j in 0..JOINTS {
                    f.angle[j].push(s.tick, s.angle[j]);
                }
                f.race.push(s.tick, s.angle[Joint::LeftKnee as usize]);
            }
        }
        Message::Torque(t) if inside(t.tick) => {
            for j in 0..JOINTS {
                f.commanded[j].push(t.tick, t.torque[j]);
            }
            for leg in 0..LEGS {
                let p = t.phase[leg];
                match f.phases[leg].last_mut() {
                    Some(run) if run.2 == p => run.1 = t.tick,
                    _ => f.phases[leg].push((t.tick, t.tick, p)),
                }
            }
        }
        Message::Diagnostics(d) if inside(d.tick) => {
            for j in 0..JOINTS {
                f.assist[j].push(d.tick, d.assist[j]);
            }
        }
        Message::Truth(x) if inside(x.tick) => {
            if !have_truth_angle {
                // True angles replace the noisy sensed ones from the first truth frame on.
                have_truth_angle = true;
                f.angle = Default::default();
                f.race = Cycles::default();
            }
            for j in 0..JOINTS {
                f.angle[j].push(x.tick, x.angle[j]);
                f.muscle[j].push(x.tick, x.muscle_torque[j]);
            }
            f.race.push(x.tick, x.angle[Joint::LeftKnee as usize]);
        }
        _ => {}
    })
    .with_context(|| format!("cannot plot {}", path.display()))?;
    let meta = summary.metadata.unwrap_or_default();
    let name = path
        .file_name()
        .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
    f.title = format!(
        "{name}: {} (assist {}, seed {}, profile {})",
        if meta.scenario.is_empty() {
            "?"
        } else {
            &meta.scenario
        },
        if meta.assist { "on" } else { "off" },
        meta.seed,
        summary.profile.as_deref().unwrap_or("?"),
    );
    f.truncated = summary.truncated;
    Ok(f)
}

const JOINT_COLORS: [RGBColor; JOINTS] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
];

fn phase_color(code: u8) -> RGBAColor {
    let palette = [
        RGBColor(220, 220, 220),
        RGBColor(141, 211, 199),
        RGBColor(255, 255, 179),
        RGBColor(190, 186, 218),
        RGBColor(251, 128, 114),
        RGBColor(128, 177, 211),
        RGBColor(253, 180, 98),
        RGBColor(179, 222, 105),
        RGBColor(252, 205, 229),
    ];
    let i = match code {
        0..=4 => code as usize,
        10..=13 => code as usize - 5,
        _ => 0,
    };
    palette[i].mix(0.45)
}

type Area<'a, DB> = DrawingArea<DB, Shift>;

/// One panel: a time axis and a list of (label, series, colour, dashed).
fn panel<DB: DrawingBackend>(
    area: &Area<'_, DB>,
    caption: &str,
    y_label: &str,
    t: (f64, f64),
    lines: &[(String, &Series, RGBColor, bool)],
    bands: &[Vec<(u64, u64, u8)>],
) -> anyhow::Result<()>
where
    DB::ErrorType: 'static,
{
    let (mut lo, mut hi) = lines
        .iter()
        .filter_map(|l| l.1.range())
        .fold((f64::MAX, f64::MIN), |a, r| (a.0.min(r.0), a.1.max(r.1)));
    if lo > hi {
        (lo, hi) = (-1.0, 1.0);
    }
    if hi - lo < 1e-6 {
        (lo, hi) = (lo - 1.0, hi + 1.0);
    }
    let pad = (hi - lo) * 0.05;
    let mut chart = ChartBuilder::on(area)
        .caption(caption, ("sans-serif", 22))
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(70)
        .build_cartesian_2d(t.0..t.1, (lo - pad)..(hi + pad))
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    chart
        .configure_mesh()
        .x_desc("time, s")
        .y_desc(y_label)
        .label_style(("sans-serif", 15))
        .draw()
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    // Phase bands: the lower half of the panel for the left leg, the upper for the right.
    for (leg, runs) in bands.iter().enumerate() {
        let mid = (lo - pad + hi + pad) / 2.0;
        let (y0, y1) = if leg == 0 {
            (lo - pad, mid)
        } else {
            (mid, hi + pad)
        };
        chart
            .draw_series(runs.iter().map(|&(a, b, p)| {
                Rectangle::new(
                    [(a as f64 / 1000.0, y0), ((b + 1) as f64 / 1000.0, y1)],
                    phase_color(p).filled(),
                )
            }))
            .map_err(|e| anyhow::anyhow!("{e}"))?;
    }
    for (label, s, color, dashed) in lines {
        let pts = s.points();
        if pts.is_empty() {
            continue;
        }
        let style = ShapeStyle::from(*color).stroke_width(if *dashed { 1 } else { 2 });
        let series = if *dashed {
            chart.draw_series(DashedLineSeries::new(pts, 6, 4, style))
        } else {
            chart.draw_series(LineSeries::new(pts, style))
        }
        .map_err(|e| anyhow::anyhow!("{e}"))?;
        let c = *color;
        series
            .label(label.as_str())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .draw()
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    Ok(())
}

/// One line per joint of a per-joint series set.
fn joints<'a>(
    series: &'a [Series; JOINTS],
    dashed: bool,
    tag: &str,
) -> Vec<(String, &'a Series, RGBColor, bool)> {
    Joint::ALL
        .iter()
        .map(|j| {
            (
                format!("{}{tag}", j.name()),
                &series[*j as usize],
                JOINT_COLORS[*j as usize],
                dashed,
            )
        })
        .collect()
}

fn draw<DB: DrawingBackend>(root: &Area<'_, DB>, figs: &[Figures]) -> anyhow::Result<()>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(|e| anyhow::anyhow!("{e}"))?;
    let title = figs
        .iter()
        .map(|f| f.title.as_str())
        .collect::<Vec<_>>()
        .join("  vs  ");
    let root = root
        .titled(&title, ("sans-serif", 26))
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    let panels = root.split_evenly((5, 1));
    let a = &figs[0];
    let (t0, t1) = figs
        .iter()
        .filter_map(|f| f.span)
        .fold((u64::MAX, 0), |s, (x, y)| (s.0.min(x), s.1.max(y)));
    let t = if t0 > t1 {
        (0.0, 1.0)
    } else {
        (t0 as f64 / 1000.0, (t1 + 1) as f64 / 1000.0)
    };
    panel(
        &panels[0],
        "Joint angles",
        "rad",
        t,
        &joints(&a.angle, false, ""),
        &[],
    )?;
    let mut torques = joints(&a.commanded, false, " commanded");
    torques.extend(joints(&a.assist, true, " assist"));
    panel(
        &panels[1],
        "Commanded and assist torque",
        "N m",
        t,
        &torques,
        &[],
    )?;
    let mut frf = Vec::new();
    for leg in Leg::ALL {
        let l = leg as usize;
        frf.push((
            format!("{} heel", leg.name()),
            &a.heel[l],
            JOINT_COLORS[2 * l],
            false,
        ));
        frf.push((
            format!("{} toe", leg.name()),
            &a.toe[l],
            JOINT_COLORS[2 * l + 1],
            false,
        ));
    }
    panel(
        &panels[2],
        "Floor reaction forces; phase bands: left leg below, right leg above",
        "N",
        t,
        &frf,
        &a.phases,
    )?;
    let mut muscle = joints(&a.muscle, false, "");
    if let Some(b) = figs.get(1) {
        muscle.extend(joints(&b.muscle, true, " (LOG2)"));
    }
    panel(
        &panels[3],
        "Wearer muscle torque (activation proxy)",
        "N m",
        t,
        &muscle,
        &[],
    )?;
    race_panel(&panels[4], figs, t)?;
    Ok(())
}

/// Frequency (left axis) and amplitude (right axis) of each left-knee cycle.
fn race_panel<DB: DrawingBackend>(
    area: &Area<'_, DB>,
    figs: &[Figures],
    t: (f64, f64),
) -> anyhow::Result<()>
where
    DB::ErrorType: 'static,
{
    let fmax = figs
        .iter()
        .flat_map(|f| f.race.out.iter().map(|c| c.1))
        .fold(0.5f64, f64::max)
        .min(10.0);
    let amax = figs
        .iter()
        .flat_map(|f| f.race.out.iter().map(|c| c.2))
        .fold(0.1f64, f64::max);
    let mut chart = ChartBuilder::on(area)
        .caption(
            "Left knee swing per cycle: frequency (dots) and amplitude (crosses)",
            ("sans-serif", 22),
        )
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(70)
        .right_y_label_area_size(70)
        .build_cartesian_2d(t.0..t.1, 0.0..fmax * 1.1)
        .map_err(|e| anyhow::anyhow!("{e}"))?
        .set_secondary_coord(t.0..t.1, 0.0..amax * 1.1);
    chart
        .configure_mesh()
        .x_desc("time, s")
        .y_desc("frequency, Hz")
        .label_style(("sans-serif", 15))
        .draw()
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    chart
        .configure_secondary_axes()
        .y_desc("amplitude, rad")
        .label_style(("sans-serif", 15))
        .draw()
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    for (i, f) in figs.iter().enumerate() {
        let c = JOINT_COLORS[i * 2 + 1];
        let tag = if i == 0 { "LOG" } else { "LOG2" };
        chart
            .draw_series(
                f.race
                    .out
                    .iter()
                    .map(|p| Circle::new((p.0, p.1), 3, c.filled())),
            )
            .map_err(|e| anyhow::anyhow!("{e}"))?
            .label(format!("{tag} frequency"))
            .legend(move |(x, y)| Circle::new((x + 10, y), 3, c.filled()));
        let c2 = JOINT_COLORS[i * 2];
        chart
            .draw_secondary_series(f.race.out.iter().map(|p| Cross::new((p.0, p.2), 4, c2)))
            .map_err(|e| anyhow::anyhow!("{e}"))?
            .label(format!("{tag} amplitude"))
            .legend(move |(x, y)| Cross::new((x + 10, y), 4, c2));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .draw()
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    Ok(())
}

/// The bundled font (DejaVu Sans, `crates/cli/assets/`), so text renders the same on every
/// machine without system fonts.
pub fn register_font() -> anyhow::Result<()> {
    static FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");
    plotters::style::register_font("sans-serif", FontStyle::Normal, FONT)
        .map_err(|_| anyhow::anyhow!("the bundled font cannot be read"))
}

fn seconds_to_tick(s: Option<f64>, what: &str) -> anyhow::Result<Option<u64>> {
    match s {
        None => Ok(None),
        Some(v) if v.is_finite() && v >= 0.0 => Ok(Some((v * 1000.0).round() as u64)),
        Some(v) => bail!("--{what} {v}: give a time ≥ 0 s"),
    }
}

/// Runs `exo plot`.
pub fn run(args: Args) -> anyhow::Result<std::process::ExitCode> {
    let from = seconds_to_tick(args.from, "from")?;
    let to = seconds_to_tick(args.to, "to")?;
    if let (Some(a), Some(b)) = (from, to)
        && a >= b
    {
        bail!("--from must be before --to");
    }
    let ext = args
        .out
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .unwrap_or_default();
    if !matches!(ext.as_str(), "png" | "svg" | "html") {
        bail!(
            "--out {}: the file must end in .png, .svg or .html",
            args.out.display()
        );
    }
    let figs = args
        .logs
        .iter()
        .map(|p| load(p, from, to))
        .collect::<anyhow::Result<Vec<_>>>()?;
    for (f, p) in figs.iter().zip(&args.logs) {
        if let Some(why) = &f.truncated {
            eprintln!(
                "exo plot: warning: {} is incomplete; plotting what was readable: {why}",
                p.display()
            );
        }
        if f.span.is_none() {
            bail!("{}: no sensor frames in the selected window", p.display());
        }
    }
    register_font()?;
    match ext.as_str() {
        "png" => {
            let root = BitMapBackend::new(&args.out, SIZE).into_drawing_area();
            draw(&root, &figs)?;
            root.present()
                .with_context(|| format!("writing {}", args.out.display()))?;
        }
        _ => {
            let mut svg = String::new();
            {
                let root = SVGBackend::with_string(&mut svg, SIZE).into_drawing_area();
                draw(&root, &figs)?;
                root.present().map_err(|e| anyhow::anyhow!("{e}"))?;
            }
            let text = if ext == "svg" {
                svg
            } else {
                html(&figs, &args.logs, &svg)
            };
            std::fs::write(&args.out, text)
                .with_context(|| format!("writing {}", args.out.display()))?;
        }
    }
    crate::out::outln!("{}", args.out.display());
    Ok(std::process::ExitCode::SUCCESS)
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// A self-contained page: the title, one line per log, the figure.
fn html(figs: &[Figures], logs: &[PathBuf], svg: &str) -> String {
    let mut rows = String::new();
    for (f, p) in figs.iter().zip(logs) {
        let span = f.span.map_or_else(String::new, |(a, b)| {
            format!(
                "{:.3} – {:.3} s",
                a as f64 / 1000.0,
                (b + 1) as f64 / 1000.0
            )
        });
        rows.push_str(&format!(
            "<tr><td>{}</td><td>{}</td><td>{span}</td></tr>\n",
            escape(&p.display().to_string()),
            escape(&f.title)
        ));
    }
    let phases = Phase::ALL
        .iter()
        .map(|p| {
            let c = phase_color(p.code());
            format!(
                "<span style=\"background:rgba({},{},{},0.45);padding:0 6px\">{}</span>",
                c.0,
                c.1,
                c.2,
                p.name()
            )
        })
        .collect::<Vec<_>>()
        .join(" ");
    format!(
        "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>exo plot</title></head>\n\
         <body style=\"font-family:sans-serif\">\n<h1>exo plot</h1>\n\
         <table border=\"1\" cellpadding=\"4\"><tr><th>log</th><th>run</th><th>window</th></tr>\n{rows}</table>\n\
         <p>Phase bands: {phases}</p>\n{svg}\n</body></html>\n"
    )
}
