//! `exo design calibrate`: per-subject phase-sequence thresholds from an unassisted trial,
//! written as a subject profile (through `exo-profile`, the one profile format).
//!
//! Kawamoto & Sankai 2005 §4.1: "Each threshold of the FRF for the Phase shift is determined based on the
//! exoskeleton performance without any power assist", and §3.3.2: V_max "is obtained from
//! previous data of motion without the power assistance"; §4.3: "the thresholds for
//! Phase-shift timing are determined based on the motion analysis data of individual users".
//! The paper gives the values it used but, except for the 80 % of V_max, not the rule that
//! produced them. The rules below are our reconstruction (docs/control/design-tools.md):
//! each threshold is a fixed fraction of a robust statistic of the subject's own trial (the
//! median over steps of the per-contact FRF peak, or a level of the unloaded signal), with the
//! fraction chosen so that a wearer of about 80 kg (FRF peaks ≈ 800 N toe, 720 N heel, standing
//! rear-FRF peak ≈ 440 N) gets the paper's numbers.
//!
//! | threshold | rule | paper's value |
//! |---|---|---|
//! | walk.front_threshold | 0.80 × median toe peak (smaller foot) | 640 N |
//! | walk.rear_threshold | 0.25 × median heel peak (smaller foot) | 180 N |
//! | walk_support α, β per sensor | max(0.07 × median peak, unloaded p95 + 10 N) | 50 N |
//! | stand_up.v_max | max right rear FRF | 437.5 N (350 N / 0.8) |
//! | stand_up.rear_threshold | sitting level + 0.14 × (V_max − sitting level) | 60 N |
//! | stand_up.hip_threshold | standing right-hip angle + 0.1 rad | 0.1 rad |
//! | stairs.{other,own}_front_threshold | 0.25 × median toe peak (smaller foot) | 160 N |
//! | stairs.hip_threshold | 0.9 × median per-step hip flexion peak (smaller leg) | 0.9 rad |

use crate::csv::{Table, uniform_step};
use crate::error::{DesignError, Result};
use exo_control::Config;
use exo_frames::{JOINTS, Joint, LEGS, Leg, SensorFrame};

/// Which motion the trial shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TrialTask {
    /// Level walking: calibrates HAL-3 walking and HAL-5 walking support.
    Walk,
    /// Standing up from a chair.
    StandUp,
    /// Going up stairs.
    Stairs,
}

/// The sensor signals of a trial, uniformly sampled.
#[derive(Clone, Debug, PartialEq)]
pub struct SensorSeries {
    /// Where it came from, for messages.
    pub origin: String,
    /// Sample step, s.
    pub dt: f64,
    /// Heel (rear) FRF per leg, N.
    pub frf_heel: [Vec<f64>; LEGS],
    /// Toe (front) FRF per leg, N.
    pub frf_toe: [Vec<f64>; LEGS],
    /// Joint angles, rad, in `Joint::ALL` order.
    pub angle: [Vec<f64>; JOINTS],
}

/// The CSV columns of a sensor trial: `t`, then these.
pub fn csv_columns() -> Vec<String> {
    let mut c = Vec::new();
    for leg in Leg::ALL {
        c.push(format!("frf_heel_{}", leg.name()));
        c.push(format!("frf_toe_{}", leg.name()));
    }
    for j in Joint::ALL {
        c.push(format!("angle_{}", j.name()));
    }
    c
}

/// Fewest samples accepted: 2 s at 1 kHz (a stand-up takes about that, a walk several steps).
pub const MIN_SAMPLES: usize = 2000;

impl SensorSeries {
    /// From a CSV table with `t` and the [`csv_columns`].
    pub fn from_table(table: &Table) -> Result<Self> {
        let mut names = vec!["t".to_owned()];
        names.extend(csv_columns());
        let refs: Vec<&str> = names.iter().map(String::as_str).collect();
        table.require(&refs)?;
        if table.len() < MIN_SAMPLES {
            return Err(DesignError::Data {
                origin: table.origin.clone(),
                message: format!(
                    "too few rows: {} (need at least {MIN_SAMPLES})",
                    table.len()
                ),
            });
        }
        let dt = uniform_step(table.column("t")?, &table.lines, &table.origin)?;
        let col = |n: String| table.column(&n).map(<[f64]>::to_vec);
        Ok(Self {
            origin: table.origin.clone(),
            dt,
            frf_heel: [col("frf_heel_left".into())?, col("frf_heel_right".into())?],
            frf_toe: [col("frf_toe_left".into())?, col("frf_toe_right".into())?],
            angle: [
                col("angle_left_hip".into())?,
                col("angle_left_knee".into())?,
                col("angle_right_hip".into())?,
                col("angle_right_knee".into())?,
            ],
        })
    }

    /// From logged sensor frames (1 ms ticks). A missing tick is an error: a calibration must
    /// not silently interpolate over lost data.
    pub fn from_frames(frames: &[SensorFrame], origin: &str) -> Result<Self> {
        let err = |message: String| DesignError::Data {
            origin: origin.to_owned(),
            message,
        };
        if frames.len() < MIN_SAMPLES {
            return Err(err(format!(
                "too few sensor frames: {} (need at least {MIN_SAMPLES})",
                frames.len()
            )));
        }
        for (i, w) in frames.windows(2).enumerate() {
            if w[1].tick != w[0].tick + 1 {
                return Err(err(format!(
                    "sensor frame {} has tick {} after tick {} (missing or repeated frames)",
                    i + 1,
                    w[1].tick,
                    w[0].tick
                )));
            }
        }
        let mut s = Self {
            origin: origin.to_owned(),
            dt: f64::from(exo_control::DT),
            frf_heel: Default::default(),
            frf_toe: Default::default(),
            angle: Default::default(),
        };
        for (i, f) in frames.iter().enumerate() {
            let values = f.frf_heel.iter().chain(&f.frf_toe).chain(&f.angle).copied();
            if let Some(v) = values.clone().find(|v| !v.is_finite()) {
                return Err(err(format!("sensor frame {i} (tick {}) holds {v}", f.tick)));
            }
            for l in 0..LEGS {
                s.frf_heel[l].push(f64::from(f.frf_heel[l]));
                s.frf_toe[l].push(f64::from(f.frf_toe[l]));
            }
            for j in 0..JOINTS {
                s.angle[j].push(f64::from(f.angle[j]));
            }
        }
        Ok(s)
    }

    fn len(&self) -> usize {
        self.angle[0].len()
    }
}

/// One calibrated value, for the report.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Finding {
    /// Profile key, e.g. `walk.front_threshold`.
    pub key: String,
    /// The calibrated value.
    pub value: f64,
    /// The paper's value for comparison.
    pub seed: f64,
    /// The statistic it came from, in words.
    pub basis: String,
}

/// The calibrated profile and what was found.
#[derive(Clone, Debug, PartialEq)]
pub struct Calibration {
    /// The base configuration with the calibrated thresholds replaced.
    pub config: Config,
    /// Each value set.
    pub findings: Vec<Finding>,
}

/// Contact episodes: maximal runs above 10 % of the signal's 99.5th percentile lasting at least
/// 50 ms; returns each episode's peak. Why a percentile: one spike must not set the scale.
fn episode_peaks(x: &[f64], dt: f64) -> Vec<f64> {
    let level = 0.1 * percentile(x, 99.5);
    if level.is_nan() || level <= 0.0 {
        return Vec::new();
    }
    let min_len = (0.05 / dt).ceil() as usize;
    let mut peaks = Vec::new();
    let (mut start, mut peak) = (None, f64::NEG_INFINITY);
    for (i, &v) in x
        .iter()
        .chain(std::iter::once(&f64::NEG_INFINITY))
        .enumerate()
    {
        if v > level {
            if start.is_none() {
                start = Some(i);
                peak = v;
            }
            peak = peak.max(v);
        } else if let Some(s) = start.take()
            && i - s >= min_len
        {
            peaks.push(peak);
        }
    }
    peaks
}

fn percentile(x: &[f64], p: f64) -> f64 {
    if x.is_empty() {
        return f64::NAN;
    }
    let mut v = x.to_vec();
    v.sort_by(f64::total_cmp);
    let idx = ((p / 100.0) * (v.len() - 1) as f64).round() as usize;
    v[idx.min(v.len() - 1)]
}

fn median(x: &[f64]) -> f64 {
    percentile(x, 50.0)
}

/// Fewest contacts per foot sensor for a walking or stairs calibration.
pub const MIN_STEPS: usize = 3;

/// Median per-contact peak of one sensor, with an error if the trial has too few contacts.
fn median_peak(x: &[f64], dt: f64, what: &str, origin: &str) -> Result<f64> {
    let peaks = episode_peaks(x, dt);
    if peaks.len() < MIN_STEPS {
        return Err(DesignError::Data {
            origin: origin.to_owned(),
            message: format!(
                "{what}: {} contact(s) found, need at least {MIN_STEPS} steps of unassisted motion",
                peaks.len()
            ),
        });
    }
    Ok(median(&peaks))
}

/// Calibrates the thresholds of `task` from an unassisted trial, on top of `base`.
pub fn calibrate(series: &SensorSeries, task: TrialTask, base: &Config) -> Result<Calibration> {
    let n = series.len();
    let o = series.origin.as_str();
    let dt = series.dt;
    if n < MIN_SAMPLES {
        return Err(DesignError::Data {
            origin: o.to_owned(),
            message: format!("too few samples: {n} (need at least {MIN_SAMPLES})"),
        });
    }
    let mut c = *base;
    let mut findings = Vec::new();
    let mut note = |key: &str, value: f64, seed: f64, basis: String| {
        findings.push(Finding {
            key: key.to_owned(),
            value,
            seed,
            basis,
        });
        value as f32
    };
    match task {
        TrialTask::Walk => {
            let mut toe = [0.0; LEGS];
            let mut heel = [0.0; LEGS];
            for leg in Leg::ALL {
                let l = leg as usize;
                toe[l] = median_peak(
                    &series.frf_toe[l],
                    dt,
                    &format!("{} toe FRF", leg.name()),
                    o,
                )?;
                heel[l] = median_peak(
                    &series.frf_heel[l],
                    dt,
                    &format!("{} heel FRF", leg.name()),
                    o,
                )?;
            }
            let toe_min = toe[0].min(toe[1]);
            let heel_min = heel[0].min(heel[1]);
            c.walk.front_threshold = note(
                "walk.front_threshold",
                0.8 * toe_min,
                640.0,
                format!("0.80 × median toe peak {toe_min:.1} N (smaller foot)"),
            );
            c.walk.rear_threshold = note(
                "walk.rear_threshold",
                0.25 * heel_min,
                180.0,
                format!("0.25 × median heel peak {heel_min:.1} N (smaller foot)"),
            );
            for leg in Leg::ALL {
                let l = leg as usize;
                for (name, x, peak) in [
                    ("heel", &series.frf_heel[l], heel[l]),
                    ("toe", &series.frf_toe[l], toe[l]),
                ] {
                    let unloaded: Vec<f64> =
                        x.iter().copied().filter(|v| *v < 0.1 * peak).collect();
                    let floor = percentile(&unloaded, 95.0);
                    let v = (0.07 * peak).max(floor + 10.0);
                    let basis = format!(
                        "max(0.07 × median peak {peak:.1} N, unloaded p95 {floor:.1} N + 10 N)"
                    );
                    let (a, b) = if name == "heel" {
                        (
                            &mut c.walk_support.alpha_heel[l],
                            &mut c.walk_support.beta_heel[l],
                        )
                    } else {
                        (
                            &mut c.walk_support.alpha_toe[l],
                            &mut c.walk_support.beta_toe[l],
                        )
                    };
                    *a = note(
                        &format!("walk_support.alpha_{name}[{}]", leg.name()),
                        v,
                        50.0,
                        basis.clone(),
                    );
                    *b = note(
                        &format!("walk_support.beta_{name}[{}]", leg.name()),
                        v,
                        50.0,
                        basis,
                    );
                }
            }
        }
        TrialTask::StandUp => {
            let rear = &series.frf_heel[Leg::Right as usize];
            let hip = &series.angle[Joint::RightHip as usize];
            let edge = (n / 10).max((0.2 / dt) as usize).min(n);
            let sitting = median(&rear[..edge]);
            let v_max = rear.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let standing_hip = median(&hip[n - edge..]);
            let sitting_hip = median(&hip[..edge]);
            let rises = v_max > sitting + 50.0 && sitting_hip - standing_hip > 0.3;
            if !rises {
                return Err(DesignError::Data {
                    origin: o.to_owned(),
                    message: format!(
                        "does not look like a stand-up: right rear FRF rises from {sitting:.1} to \
                         {v_max:.1} N and the right hip goes from {sitting_hip:.2} to \
                         {standing_hip:.2} rad (need a rise of > 50 N and a hip extension of > 0.3 rad)"
                    ),
                });
            }
            c.stand_up.v_max = note(
                "stand_up.v_max",
                v_max,
                437.5,
                "maximum right rear FRF (Kawamoto & Sankai 2005 §3.3.2)".to_owned(),
            );
            findings_push_ratio(&mut findings, &c);
            c.stand_up.rear_threshold = {
                let v = sitting + 0.14 * (v_max - sitting);
                findings.push(Finding {
                    key: "stand_up.rear_threshold".to_owned(),
                    value: v,
                    seed: 60.0,
                    basis: format!("sitting level {sitting:.1} N + 0.14 × (V_max − sitting)"),
                });
                v as f32
            };
            c.stand_up.hip_threshold = {
                let v = standing_hip + 0.1;
                findings.push(Finding {
                    key: "stand_up.hip_threshold".to_owned(),
                    value: v,
                    seed: 0.1,
                    basis: format!("standing right-hip angle {standing_hip:.3} rad + 0.1 rad"),
                });
                v as f32
            };
        }
        TrialTask::Stairs => {
            let mut toe = [0.0; LEGS];
            let mut hip_peak = [0.0; LEGS];
            for leg in Leg::ALL {
                let l = leg as usize;
                toe[l] = median_peak(
                    &series.frf_toe[l],
                    dt,
                    &format!("{} toe FRF", leg.name()),
                    o,
                )?;
                hip_peak[l] = median_peak(
                    &series.angle[leg.hip() as usize],
                    dt,
                    &format!("{} hip flexion", leg.name()),
                    o,
                )?;
            }
            let toe_min = toe[0].min(toe[1]);
            let hip_min = hip_peak[0].min(hip_peak[1]);
            let v = 0.25 * toe_min;
            c.stairs.other_front_threshold = note(
                "stairs.other_front_threshold",
                v,
                160.0,
                format!("0.25 × median toe peak {toe_min:.1} N (smaller foot)"),
            );
            c.stairs.own_front_threshold = note(
                "stairs.own_front_threshold",
                v,
                160.0,
                format!("0.25 × median toe peak {toe_min:.1} N (smaller foot)"),
            );
            c.stairs.hip_threshold = note(
                "stairs.hip_threshold",
                0.9 * hip_min,
                0.9,
                format!("0.9 × median per-step hip flexion peak {hip_min:.3} rad (smaller leg)"),
            );
        }
    }
    c.validate().map_err(|e| DesignError::Data {
        origin: o.to_owned(),
        message: format!("the calibrated thresholds break a configuration rule: {e}"),
    })?;
    Ok(Calibration {
        config: c,
        findings,
    })
}

fn findings_push_ratio(findings: &mut Vec<Finding>, c: &Config) {
    findings.push(Finding {
        key: "stand_up.peak_threshold (0.8 × V_max)".to_owned(),
        value: f64::from(c.stand_up.peak_threshold()),
        seed: 350.0,
        basis: format!("v_max_ratio {} × V_max", c.stand_up.v_max_ratio),
    });
}
