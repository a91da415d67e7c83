//! One simulated run: the lockstep loop with the controller process, the sensor model, the
//! stabiliser, the wearer, and the log.
//!
//! Per tick `k` (DESIGN.md "Data flow and timing"):
//! 1. the sensor model turns the physics state into `SensorFrame{seq: k}`, which is published;
//! 2. the controller process answers with `TorqueFrame{seq: k}` (and its diagnostics);
//! 3. the simulator waits for it with a deadline, applies it (if assist is on), adds the wearer's
//!    muscle torque and the stabiliser, and steps physics by 1 ms; everything goes to the log.
//!
//! As fast as possible (the default) the wait for frame `k` lasts up to the peer timeout, so
//! the run is deterministic: same seed, same log. With `realtime` the loop is paced at 1 kHz
//! wall clock and the wait ends at the tick's deadline: a frame that is not there in time is a
//! lockstep miss (zero actuator torque that tick), and a frame that arrives later is late.
//! Either way a dead or hung controller is detected within the peer timeout (a dead one at
//! once, from its exit status), the log is finalised, and the run ends with an error.

use crate::model::{DT, G, Model, State};
use crate::scenario::{Kind, KneeSwing, RaceMode, Scenario, Stabiliser, TrunkReference};
use crate::transport::{Command, SeqChecker, SimPorts, new_run_id, poll_until};
use crate::wearer::{RaceSwinger, passive_torque, tracking_torque};
use anyhow::{Context, Result, anyhow, bail};
use exo_control::Config;
use exo_frames::{DiagnosticsFrame, JOINTS, LEGS, SensorFrame, TorqueFrame, TruthFrame};
use exo_log::{Event, LogStats, LogWriter, RunMetadata, derive_events};
use std::path::{Path, PathBuf};
use std::process::{Child, Stdio};
use std::time::{Duration, Instant};

/// How the controller process is started.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ControllerCommand {
    /// Executable.
    pub program: PathBuf,
    /// Arguments before ours (e.g. `sim --controller-process` when `exo` is its own controller).
    pub args: Vec<String>,
}

/// Everything a run needs.
#[derive(Clone, Debug)]
pub struct Options {
    /// The scenario.
    pub scenario: Scenario,
    /// Apply the controller's torques (otherwise they are computed and logged only).
    pub assist: bool,
    /// Simulated duration, s.
    pub duration: f32,
    /// The MCAP log to write.
    pub out: PathBuf,
    /// The controller configuration (from the subject profile or the defaults), before the
    /// scenario's adjustments.
    pub config: Config,
    /// Seed of the sensor noise.
    pub seed: u64,
    /// Pace at 1 kHz wall clock.
    pub realtime: bool,
    /// The controller process.
    pub controller: ControllerCommand,
    /// A dead or silent controller is declared after this long.
    pub peer_timeout: Duration,
    /// Sensor noise on (off gives exact readings, for tests of the sensor model).
    pub noise: bool,
}

/// What a run did.
#[derive(Clone, Debug, Default)]
pub struct Summary {
    /// Ticks simulated.
    pub ticks: u64,
    /// Wall time, s.
    pub wall_s: f64,
    /// Simulated time over wall time.
    pub realtime_factor: f64,
    /// Torque frames that did not arrive in time.
    pub lockstep_misses: u64,
    /// Torque frames that arrived after their tick (realtime) or with a repeated/old seq.
    pub late_frames: u64,
    /// Realtime: ticks that started after their deadline.
    pub deadline_misses: u64,
    /// Realtime: tick start jitter, µs (median, 99th percentile, max).
    pub jitter_us: Option<[f64; 3]>,
    /// The log.
    pub log: Option<LogStats>,
}

/// A run that failed after the log was opened: the log has been finalised.
#[derive(Debug, thiserror::Error)]
#[error("{message} (log finalised: {})", log.display())]
pub struct RunFailed {
    /// What went wrong.
    pub message: String,
    /// The finalised log.
    pub log: PathBuf,
    /// What had been done until then.
    pub summary: Box<Summary>,
}

/// Applies the scenario to the controller configuration: the experimental condition of the
/// seated swings is part of the scenario (seed 000 impedance compensation for the free swing,
/// seed 002 admittance with or without inertia compensation for the race).
pub fn scenario_config(kind: Kind, assist: bool, base: &Config) -> Config {
    let mut c = *base;
    if let Kind::KneeSwing(v) = kind {
        for knee in [
            &mut c.compensation.left_knee,
            &mut c.compensation.right_knee,
        ] {
            match v {
                KneeSwing::Free => knee.impedance.enabled = assist,
                KneeSwing::Identify => {
                    knee.impedance.enabled = false;
                    knee.admittance.enabled = false;
                    knee.inertia.enabled = false;
                }
                KneeSwing::Race(mode) => {
                    knee.admittance.enabled = mode != RaceMode::Uncoupled;
                    knee.inertia.enabled = mode == RaceMode::Assist;
                    // The race of Aguirre-Ollinger et al. 2010, §8: their I_c, with the wearer's
                    // damping stated as the simulated leg's (b_h = 2.0 N m s/rad, §7.3), which
                    // the bound on I_c for the sensor location needs (docs/safety/hazards.md).
                    knee.inertia.gain = -0.125;
                    knee.inertia.min_wearer_damping = 2.0;
                }
            }
        }
    }
    c
}

/// Deterministic Gaussian noise (SplitMix64 + Box–Muller), so a seed fixes the whole run.
#[derive(Clone, Debug)]
struct Noise {
    state: u64,
    on: bool,
}

impl Noise {
    fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    fn gauss(&mut self, sigma: f32) -> f32 {
        if !self.on {
            return 0.0;
        }
        let u1 = ((self.next_u64() >> 11) as f64 + 1.0) / (1u64 << 53) as f64;
        let u2 = (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
        (sigma as f64 * (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()) as f32
    }
}

/// Sensor noise levels: encoder 0.0005 rad, tachometer 0.005 rad/s, torque sensor 0.05 N m,
/// FRF 2 N (σ).
const NOISE: [f32; 4] = [0.0005, 0.005, 0.05, 2.0];

/// Range of the FRF load cells, N: they saturate there (impacts exceed it briefly).
const FRF_RANGE: f32 = 1800.0;
/// Range of the joint torque sensors, N m.
const TORQUE_SENSOR_RANGE: f32 = 150.0;
/// Low-pass coefficient of the torque sensor model, 50 Hz at 1 kHz.
const SENSOR_ALPHA: f32 = 0.2391;

/// The stabiliser's force (forward, up) and pitch torque on the trunk (public for the benches).
pub fn stabiliser(
    s: &Stabiliser,
    r: &TrunkReference,
    st: &State,
    weight: f32,
    seated_z: f32,
) -> ([f32; 2], f32) {
    let fx = s.kx * (r.x - st.pelvis[0]) + s.dx * (r.vx - st.pelvis_velocity[0]);
    let mut fz = s.weight_support * weight;
    if s.hold_height {
        fz += s.kz * (seated_z - st.pelvis[1]) - s.dz * st.pelvis_velocity[1];
    } else if st.pelvis[1] < s.catch_height {
        fz += s.kz * (s.catch_height - st.pelvis[1]) - s.dz * st.pelvis_velocity[1].min(0.0);
    }
    let ty = s.kp * (r.pitch - st.pitch) - s.dp * st.pitch_rate;
    ([fx, fz], ty)
}

/// Runs one scenario to the end (or to the first fatal fault).
pub fn run(opts: &Options, on_tick: impl FnMut(u64, u64)) -> Result<Summary> {
    run_with(opts, exo_log::LogOptions::default(), on_tick)
}

/// [`run`] with the log's profile and tap (the live view) chosen by the caller.
pub fn run_with(
    opts: &Options,
    log_options: exo_log::LogOptions,
    mut on_tick: impl FnMut(u64, u64),
) -> Result<Summary> {
    let scenario = &opts.scenario;
    let config = scenario_config(scenario.kind, opts.assist, &opts.config);
    config
        .validate()
        .map_err(|e| anyhow!("the controller configuration is invalid: {e}"))?;
    let profile_toml = exo_profile::to_toml_string(&config);
    let ticks = (opts.duration.max(0.0) / DT).round() as u64;

    let mut model = Model::new(crate::model::URDF, &scenario.world)?;
    let weight = model.total_mass() * G;

    // The profile the controller process reads: the one loader, exo_profile::load.
    let run_id = new_run_id();
    let profile_file = crate::scratch::ScratchFile::create(
        std::env::temp_dir().join(format!("{}.toml", run_id.replace('/', "-"))),
        &profile_toml,
    )?;
    let profile_path = profile_file.path();

    let ports = SimPorts::create(&run_id)?;
    let meta = RunMetadata {
        scenario: scenario_name(scenario.kind),
        assist: opts.assist,
        seed: opts.seed,
        profile_toml,
        extra: vec![
            ("duration_s".into(), format!("{}", opts.duration)),
            ("realtime".into(), opts.realtime.to_string()),
            (
                "controller".into(),
                crate::pil::controller_label(&opts.controller),
            ),
            ("task".into(), scenario.kind.task().name().into()),
            (
                "weight_support".into(),
                format!("{}", scenario.stabiliser.weight_support),
            ),
            ("total_mass_kg".into(), format!("{:.2}", model.total_mass())),
        ],
    };
    if let Some(dir) = opts.out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("creating the log's directory {}", dir.display()))?;
    }
    let log = LogWriter::create_with(&opts.out, &meta, log_options)
        .with_context(|| format!("creating the log {}", opts.out.display()))?;

    let mut child = spawn_controller(opts, &run_id, profile_path)?;
    let mut summary = Summary {
        ticks: 0,
        ..Summary::default()
    };
    let result = lockstep(
        opts,
        &ports,
        &mut child,
        &mut model,
        weight,
        ticks,
        &log,
        &mut summary,
        &mut on_tick,
    );
    // Stop the controller whatever happened, then finalise the log.
    let _ = ports.send_command(Command::Stop);
    let stopped = wait_child(&mut child, Duration::from_millis(500));
    if !stopped {
        let _ = child.kill();
        let _ = child.wait();
    }
    drop(profile_file);
    if let Err(e) = &result {
        log.event(&Event::Message {
            tick: summary.ticks,
            text: format!("run aborted: {e:#}"),
        });
    }
    let stats = log.finish().context("finalising the log")?;
    summary.log = Some(stats);
    match result {
        Ok(()) => Ok(summary),
        Err(e) => Err(RunFailed {
            message: format!("{e:#}"),
            log: opts.out.clone(),
            summary: Box::new(summary),
        }
        .into()),
    }
}

/// The scenario's name as written in the log.
pub fn scenario_name(kind: Kind) -> String {
    match kind {
        Kind::KneeSwing(KneeSwing::Free) => "knee-swing".into(),
        Kind::KneeSwing(KneeSwing::Identify) => "knee-swing-identify".into(),
        Kind::KneeSwing(KneeSwing::Race(m)) => format!(
            "knee-swing-race-{}",
            match m {
                RaceMode::Uncoupled => "uncoupled",
                RaceMode::Baseline => "baseline",
                RaceMode::Assist => "assist",
            }
        ),
        Kind::Walk => "walk".into(),
        Kind::SitToStand => "sit-to-stand".into(),
        Kind::Stairs => "stairs".into(),
        Kind::WalkSupport => "walk-support".into(),
    }
}

fn spawn_controller(opts: &Options, run_id: &str, profile: &Path) -> Result<Child> {
    let mut cmd = std::process::Command::new(&opts.controller.program);
    cmd.args(&opts.controller.args)
        .arg("--run-id")
        .arg(run_id)
        .arg("--profile")
        .arg(profile)
        .arg("--peer-timeout-ms")
        .arg(
            (opts.peer_timeout.as_millis() as u64 * 4)
                .max(1000)
                .to_string(),
        )
        .stdin(Stdio::null());
    crate::signals::supervise(&mut cmd);
    if opts.realtime {
        // A tick period without a frame is a stale tick for the controller (exo_runtime).
        cmd.arg("--tick-timeout-us").arg("1000");
    }
    cmd.spawn().with_context(|| {
        format!(
            "starting the controller process {}",
            opts.controller.program.display()
        )
    })
}

fn wait_child(child: &mut Child, timeout: Duration) -> bool {
    let deadline = Instant::now() + timeout;
    loop {
        match child.try_wait() {
            Ok(Some(_)) => return true,
            Ok(None) if Instant::now() < deadline => std::thread::sleep(Duration::from_millis(1)),
            _ => return false,
        }
    }
}

fn child_exited(child: &mut Child) -> Option<String> {
    match child.try_wait() {
        Ok(Some(status)) => Some(format!("the controller process exited ({status})")),
        Ok(None) => None,
        Err(e) => Some(format!("cannot query the controller process: {e}")),
    }
}

#[allow(clippy::too_many_arguments)]
fn lockstep(
    opts: &Options,
    ports: &SimPorts,
    child: &mut Child,
    model: &mut Model,
    weight: f32,
    ticks: u64,
    log: &LogWriter,
    summary: &mut Summary,
    on_tick: &mut dyn FnMut(u64, u64),
) -> Result<()> {
    let scenario = &opts.scenario;
    let task = scenario.kind.task().code();

    // Wait for the controller's ports (its startup includes loading the profile).
    let startup = Instant::now() + Duration::from_secs(10);
    while !ports.peer_connected() {
        crate::signals::check()?;
        if let Some(why) = child_exited(child) {
            bail!("{why} before connecting");
        }
        if Instant::now() >= startup {
            bail!("the controller process did not connect within 10 s");
        }
        std::thread::sleep(Duration::from_millis(1));
    }

    let mut noise = Noise {
        state: opts.seed ^ 0x5eed_0e70,
        on: opts.noise,
    };
    let mut seq_check = SeqChecker::default();
    let mut prev_torque: Option<TorqueFrame> = None;
    let mut prev_velocity = [0.0f32; JOINTS];
    let mut last_applied = [0.0f32; JOINTS];
    let mut race = match scenario.kind {
        Kind::KneeSwing(KneeSwing::Race(_)) => Some(RaceSwinger::new(RACE_TARGET)),
        _ => None,
    };
    let seated_z = scenario.world.pelvis[1];
    let wall_start = Instant::now();
    let mut jitter: Vec<f64> = if opts.realtime {
        Vec::with_capacity(ticks as usize)
    } else {
        Vec::new()
    };
    let dof_i = exo_inertia(scenario.world.exo_attached);
    let tf = crate::foxglove::TfPublisher::new(crate::model::URDF, log)?;
    let mut acc = [0.0f32; JOINTS];
    let mut sensed = [0.0f32; JOINTS];

    for k in 0..ticks {
        let t = k as f32 * DT;
        // Realtime pacing: tick k starts at wall_start + k ms.
        let tick_deadline = wall_start + Duration::from_micros(1000 * k);
        if opts.realtime {
            let now = Instant::now();
            if now < tick_deadline {
                let _ = poll_until(tick_deadline, || Ok(None::<()>));
            }
            let late = Instant::now().saturating_duration_since(tick_deadline);
            jitter.push(late.as_secs_f64() * 1e6);
            if late > Duration::from_micros(1000) {
                summary.deadline_misses += 1;
            }
        }
        if let Err(e) = crate::signals::check() {
            bail!("{e} at tick {k}");
        }

        let st = model.state();
        // Joint acceleration by backward difference of the physics velocity.
        for j in 0..JOINTS {
            acc[j] = (st.velocity[j] - prev_velocity[j]) / DT;
        }
        prev_velocity = st.velocity;

        // The sensor model. Interaction torque: what the wearer applies to the exoskeleton
        // joint, from the exoskeleton's own dynamics (seed 000 eq (1)): I θ̈ + D θ̇ + C sgn θ̇
        // + gravity moment − actuator torque.
        let damping = model.joint_damping();
        let coulomb = model.joint_coulomb();
        let mut sensor = SensorFrame {
            seq: k,
            tick: k,
            task,
            velocity_measured: 0x0f,
            ..SensorFrame::default()
        };
        for j in 0..JOINTS {
            let exo_damping = (damping[j] - scenario.wearer.passive_damping[j]).max(0.0);
            let interaction = dof_i[j] * acc[j]
                + exo_damping * st.velocity[j]
                + coulomb[j] * smooth_sign(st.velocity[j])
                - st.exo_gravity[j]
                - last_applied[j];
            sensor.angle[j] = st.angle[j] + noise.gauss(NOISE[0]);
            sensor.velocity[j] = st.velocity[j] + noise.gauss(NOISE[1]);
            // The sensor's bandwidth: a first-order low-pass at 50 Hz on the whole torque it
            // transmits (contact impacts would otherwise show as kN m spikes no real sensor
            // passes), so the actuator's share is delayed exactly as the inertial one is.
            sensed[j] += (interaction - sensed[j]) * SENSOR_ALPHA;
            sensor.interaction_torque[j] = (sensed[j] + noise.gauss(NOISE[2]))
                .clamp(-TORQUE_SENSOR_RANGE, TORQUE_SENSOR_RANGE);
        }
        for leg in 0..LEGS {
            sensor.frf_heel[leg] = (st.heel[leg] + noise.gauss(NOISE[3])).clamp(0.0, FRF_RANGE);
            sensor.frf_toe[leg] = (st.toe[leg] + noise.gauss(NOISE[3])).clamp(0.0, FRF_RANGE);
        }
        ports.send_sensor(&sensor)?;

        // Wait for torque frame k.
        let deadline = if opts.realtime {
            tick_deadline + Duration::from_micros(900)
        } else {
            Instant::now() + opts.peer_timeout
        };
        let hard_deadline = Instant::now() + opts.peer_timeout;
        let mut torque: Option<TorqueFrame> = None;
        let mut last_child_check = Instant::now();
        let mut dead: Option<String> = None;
        let got = poll_until(deadline, || {
            while let Some(f) = ports.try_torque()? {
                match f.seq.cmp(&k) {
                    std::cmp::Ordering::Equal => {
                        let _ = seq_check.check(f.seq);
                        return Ok(Some(f));
                    }
                    std::cmp::Ordering::Less => {
                        summary.late_frames += 1;
                    }
                    std::cmp::Ordering::Greater => {
                        summary.late_frames += 1;
                        log.event(&Event::LockstepMiss {
                            tick: k,
                            expected_seq: k,
                            got_seq: Some(f.seq),
                            reason: "torque frame from the future (out of order)".into(),
                        });
                    }
                }
            }
            if last_child_check.elapsed() > Duration::from_millis(2) {
                last_child_check = Instant::now();
                if let Some(why) = child_exited(child) {
                    dead = Some(why);
                    return Ok(Some(TorqueFrame::default()));
                }
            }
            Ok(None)
        })?;
        if let Some(why) = dead {
            log.event(&Event::LockstepMiss {
                tick: k,
                expected_seq: k,
                got_seq: None,
                reason: why.clone(),
            });
            bail!("{why} at tick {k} (t = {t:.3} s)");
        }
        match got {
            Some(f) => torque = Some(f),
            None => {
                summary.lockstep_misses += 1;
                log.event(&Event::LockstepMiss {
                    tick: k,
                    expected_seq: k,
                    got_seq: None,
                    reason: if opts.realtime {
                        "no torque frame by the tick's deadline".into()
                    } else {
                        "no torque frame within the peer timeout".into()
                    },
                });
                if !opts.realtime || Instant::now() >= hard_deadline {
                    bail!(
                        "the controller process is hung: no torque frame for seq {k} within {:?}",
                        opts.peer_timeout
                    );
                }
            }
        }
        let mut diagnostics: Option<DiagnosticsFrame> = None;
        while let Some(d) = ports.try_diagnostics()? {
            if d.seq == k {
                diagnostics = Some(d);
            }
        }

        // Apply: actuator (if assist and answered), wearer, passive stiffness, stabiliser.
        let mut applied = [0.0f32; JOINTS];
        if let (true, Some(f)) = (opts.assist, &torque) {
            for j in 0..JOINTS {
                applied[j] = if f.torque[j].is_finite() {
                    f.torque[j]
                } else {
                    0.0
                };
            }
        }
        let reference = scenario.reference_from(t, Some((st.pelvis, st.pitch)));
        let mut muscle = tracking_torque(&scenario.wearer, &reference, &st.angle, &st.velocity);
        if let Some(r) = race.as_mut() {
            let knee = exo_frames::Joint::LeftKnee as usize;
            muscle[knee] = r.torque(DT, st.velocity[knee]);
        }
        let passive = passive_torque(&scenario.wearer, &st.angle);
        let mut total = [0.0f32; JOINTS];
        for j in 0..JOINTS {
            total[j] = muscle[j] + applied[j] + passive[j];
        }
        let trunk = scenario.trunk(t);
        let (force, pitch_torque) = stabiliser(&scenario.stabiliser, &trunk, &st, weight, seated_z);
        tf.tick(k, model, log);
        model.step(&total, force, pitch_torque);
        last_applied = applied;

        // Log this tick.
        let mut truth = TruthFrame {
            seq: k,
            tick: k,
            angle: st.angle,
            velocity: st.velocity,
            muscle_torque: muscle,
            applied_torque: applied,
            contact_heel: st.heel,
            contact_toe: st.toe,
            stabiliser_force: force,
            pelvis_position: st.pelvis,
            trunk_pitch: st.pitch,
            stabiliser_torque: pitch_torque,
            ..TruthFrame::default()
        };
        for j in 0..JOINTS {
            let exo_damping = (damping[j] - scenario.wearer.passive_damping[j]).max(0.0);
            truth.exo_passive_torque[j] = -exo_damping * st.velocity[j]
                - coulomb[j] * smooth_sign(st.velocity[j])
                + st.exo_gravity[j];
        }
        log.sensor(&sensor);
        if let Some(f) = &torque {
            log.torque(f);
            for e in derive_events(prev_torque.as_ref(), f) {
                log.event(&e);
            }
            prev_torque = Some(*f);
        }
        if let Some(d) = &diagnostics {
            log.diagnostics(d);
        }
        log.truth(&truth);
        summary.ticks = k + 1;
        on_tick(k + 1, ticks);
    }
    let wall = wall_start.elapsed().as_secs_f64();
    summary.wall_s = wall;
    summary.realtime_factor = if wall > 0.0 {
        summary.ticks as f64 * DT as f64 / wall
    } else {
        0.0
    };
    summary.late_frames += seq_check.duplicates + seq_check.out_of_order;
    if !jitter.is_empty() {
        jitter.sort_by(|a, b| a.total_cmp(b));
        let pick = |q: f64| jitter[((jitter.len() - 1) as f64 * q) as usize];
        summary.jitter_us = Some([pick(0.5), pick(0.99), pick(1.0)]);
    }
    Ok(())
}

/// Target RMS angular velocity of the race, rad/s: 20 % above a preferred swing of ±0.5 rad at
/// 1 Hz (Ω = A 2π f / √2 ≈ 2.2 rad/s), as seed 002 §8 sets it.
pub const RACE_TARGET: f32 = 2.67;

/// Sign with a ±0.01 rad/s linear zone (the Coulomb term of the sensor model).
fn smooth_sign(v: f32) -> f32 {
    (v / 0.01).clamp(-1.0, 1.0)
}

/// Inertia of the exoskeleton about each joint as the torque-sensor model sees it: the
/// armature plus the exoskeleton links, seed 000 Table 1's I = 0.17 kg m² (exact for the knee
/// with the thigh still; the hip's coupling to the moving knee is left out).
fn exo_inertia(attached: bool) -> [f32; JOINTS] {
    if attached {
        [0.17; JOINTS]
    } else {
        [0.0; JOINTS]
    }
}
