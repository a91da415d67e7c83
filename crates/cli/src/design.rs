//! `exo design …`: the off-line design tools of exo-design on the command line. Each prints a
//! readable table, or JSON with `--json`; bad input is an error (non-zero exit) that names the
//! file and what is wrong.

use crate::exit::{Status, StatusExt};
use crate::out::{out, outln};
use crate::output::Output;
use exo_design::butterworth::{lowpass, sos_response};
use exo_design::calibrate::{SensorSeries, TrialTask};
use exo_design::csv::Table;
use exo_design::identify::identify_csv;
use exo_design::kalman::design_kalman;
use exo_design::log_input;
use exo_design::lq::design_lq;
use exo_design::matrix::{Mat, to_rows};
use exo_design::model_file::ModelFile;
use exo_design::stability::detailed::{Drive, Encoder};
use exo_design::stability::simplified::{
    admittance_gain_db, numeric_ic_lower_bound, numeric_min_virtual_inertia,
};
use exo_design::stability::{
    DetailedModel, SensorPort, SimplifiedModel, StabilityParameters, alpha_threshold,
    controller_bound,
};
use serde_json::json;
use std::path::PathBuf;
use std::process::ExitCode;

/// The design subcommands.
#[derive(Debug, clap::Subcommand)]
pub enum Command {
    /// Least-squares identification of I, D, Mgl, C (Lee & Sankai 2005 eq (1)–(8)) from a CSV with
    /// columns t (s), angle (rad), torque (N m).
    Identify {
        /// CSV file with a header and columns t, angle, torque, uniformly sampled; or an exo
        /// MCAP log (sensor angles and commanded torques of `--joint`).
        data: PathBuf,
        /// Joint to identify from an MCAP log.
        #[arg(long, default_value = "left_knee")]
        joint: String,
        /// Write a compensation profile with the identified values in the joint's impedance
        /// compensation (Lee & Sankai 2005 eq (10)), for `exo sim knee-swing --profile`.
        #[arg(long)]
        profile_out: Option<PathBuf>,
        /// Profile to start the compensation profile from (default: the defaults).
        #[arg(long)]
        base: Option<PathBuf>,
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// Discrete LQ gain (u = −k x) from the DARE for a model with a, b, q, r (and optional dt).
    Lq {
        /// Model TOML file.
        model: PathBuf,
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// Steady-state Kalman gain for a model with a, c, q, r (and optional dt).
    Kalman {
        /// Model TOML file.
        model: PathBuf,
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// Butterworth low-pass as second-order sections [b0, b1, b2, a0, a1, a2].
    Filter {
        /// Filter order.
        #[arg(long)]
        order: usize,
        /// Cutoff (−3 dB) frequency, Hz.
        #[arg(long)]
        cutoff: f64,
        /// Sample rate, Hz.
        #[arg(long)]
        rate: f64,
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// Aguirre-Ollinger et al. 2010 stability analyses: eq (9)/(10), eq (13), Fig. 9 and the α_i threshold.
    Stability(StabilityArgs),
    /// Per-subject thresholds from an unassisted trial (Kawamoto & Sankai 2005 §3.3, §4.1), as a profile.
    Calibrate {
        /// An exo MCAP log, or a CSV with columns t, frf_heel_left, frf_toe_left,
        /// frf_heel_right, frf_toe_right, angle_left_hip, angle_left_knee, angle_right_hip,
        /// angle_right_knee.
        log: PathBuf,
        /// The motion of the trial (default for a log: the task its sensor frames name).
        #[arg(long, value_enum)]
        task: Option<TaskArg>,
        /// Profile to start from (default: the papers' defaults).
        #[arg(long)]
        base: Option<PathBuf>,
        /// Where to write the calibrated profile TOML (default: print it). An existing file is
        /// kept unless --force; never the trial log or the --base profile.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Replace an existing --out file.
        #[arg(long)]
        force: bool,
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
    },
}

#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum TaskArg {
    /// Level walking (HAL-3 walking and HAL-5 walking support thresholds).
    Walk,
    /// Standing up from a chair.
    StandUp,
    /// Going up stairs.
    Stairs,
}

/// Parameters of `exo design stability` (defaults: Aguirre-Ollinger et al. 2010 §7.3).
#[derive(Debug, clap::Args)]
pub struct StabilityArgs {
    /// Motor inertia reflected on the output, kg m².
    #[arg(long, default_value_t = 0.0059)]
    i_m: f64,
    /// Output drive inertia, kg m².
    #[arg(long, default_value_t = 0.0091)]
    i_s: f64,
    /// Exoskeleton arm inertia, kg m².
    #[arg(long, default_value_t = 0.185)]
    i_arm: f64,
    /// Drive natural frequency ω_n,e, rad/s.
    #[arg(long, default_value_t = 1131.0)]
    omega_ne: f64,
    /// Cable damping b_c, N m s/rad (the paper neglects it: 0).
    #[arg(long, default_value_t = 0.0)]
    b_c: f64,
    /// Inertia compensator cutoff ω_lo, rad/s.
    #[arg(long, default_value_t = 25.1)]
    omega_lo: f64,
    /// Human limb inertia, kg m².
    #[arg(long, default_value_t = 0.26)]
    i_h: f64,
    /// Human limb damping, N m s/rad.
    #[arg(long, default_value_t = 2.0)]
    b_h: f64,
    /// Human limb stiffness, N m/rad.
    #[arg(long, default_value_t = 11.0)]
    k_h: f64,
    /// Velocity-tracking gain k_p of the simplified model (eq (5)), N m s/rad.
    #[arg(long, default_value_t = 1.0)]
    k_p: f64,
    /// Frequency of the Fig. 9 gain, Hz.
    #[arg(long, default_value_t = 1.0)]
    freq: f64,
    /// Compensator gain of the Fig. 9 gain as a multiple of −(I_arm + I_h).
    #[arg(long, default_value_t = 0.8)]
    ic_fraction: f64,
    /// Detailed model: virtual inertia of the admittance model (default: exo-control's).
    #[arg(long)]
    virtual_inertia: Option<f64>,
    /// Detailed model: encoder on the motor (the paper's) or on the output shaft.
    #[arg(long, value_enum, default_value = "motor")]
    encoder: EncoderArg,
    /// Where the torque sensor sits: between drive and arm (port S, Aguirre-Ollinger et al.
    /// 2010's) or at the cuff (port P); the default is the controller's default,
    /// `device.torque_sensor`.
    #[arg(long, value_enum, default_value = "cuff")]
    torque_sensor: SensorArg,
    /// The least damping of the wearer's joint for the controller's bound on I_c, N m s/rad
    /// (the controller's `inertia.min_wearer_damping`; default its default).
    #[arg(long)]
    min_wearer_damping: Option<f64>,
    /// Detailed model: the paper's compliant cable drive, or a rigid one.
    #[arg(long, value_enum, default_value = "compliant")]
    drive: DriveArg,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
}

#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum EncoderArg {
    Motor,
    Output,
}

#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum SensorArg {
    DriveSide,
    Cuff,
}

impl SensorArg {
    fn location(self) -> exo_control::config::TorqueSensorLocation {
        match self {
            SensorArg::DriveSide => exo_control::config::TorqueSensorLocation::DriveSide,
            SensorArg::Cuff => exo_control::config::TorqueSensorLocation::Cuff,
        }
    }
}

#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum DriveArg {
    Compliant,
    Rigid,
}

/// Runs `exo design …`.
pub fn run(cmd: Command) -> anyhow::Result<ExitCode> {
    match cmd {
        Command::Identify {
            data,
            joint,
            profile_out,
            base,
            json,
        } => identify(&data, &joint, profile_out.as_deref(), base.as_deref(), json),
        Command::Lq { model, json } => lq(&model, json),
        Command::Kalman { model, json } => kalman(&model, json),
        Command::Filter {
            order,
            cutoff,
            rate,
            json,
        } => filter(order, cutoff, rate, json),
        Command::Stability(args) => stability(&args),
        Command::Calibrate {
            log,
            task,
            base,
            out,
            force,
            json,
        } => calibrate(&log, task, base.as_deref(), out.as_deref(), force, json),
    }
}

fn print_json(v: &serde_json::Value) -> anyhow::Result<ExitCode> {
    outln!("{}", serde_json::to_string_pretty(v)?);
    Ok(Status::Success.into())
}

fn fmt_matrix(name: &str, m: &Mat) -> String {
    let mut s = format!("{name} =\n");
    for i in 0..m.nrows() {
        s.push_str("  [");
        for j in 0..m.ncols() {
            s.push_str(&format!(" {:>14.7e}", m[(i, j)]));
        }
        s.push_str(" ]\n");
    }
    s
}

fn identify(
    path: &std::path::Path,
    joint: &str,
    profile_out: Option<&std::path::Path>,
    base: Option<&std::path::Path>,
    json: bool,
) -> anyhow::Result<ExitCode> {
    let joint_name = joint;
    let x = if log_input::is_mcap(path) {
        let joint = log_input::parse_joint(joint)?;
        let (traj, truncated) = log_input::trajectory_from_log(path, joint)?;
        if let Some(t) = truncated {
            eprintln!(
                "exo: warning: {}: {t}; identifying from the readable part",
                path.display()
            );
        }
        exo_design::identify::identify(&traj)?
    } else {
        identify_csv(path)?
    };
    if let Some(out) = profile_out {
        let joint = log_input::parse_joint(joint_name)?;
        let base_config = match base {
            Some(b) => exo_profile::load(b)?,
            None => exo_control::Config::default(),
        };
        let profile = exo_design::compensation_profile::with_identified(&base_config, joint, &x)?;
        // Never over the log, the base, or an existing file (the one output rule).
        let inputs: Vec<&std::path::Path> = std::iter::once(path).chain(base).collect();
        let output = Output::prepare(out, false, &inputs)?;
        std::fs::write(output.temp(), exo_profile::to_toml_string(&profile))
            .map_err(|e| {
                anyhow::Error::new(e).context(format!("writing {}", output.temp().display()))
            })
            .status(Status::Output)?;
        output.publish()?;
        eprintln!(
            "exo: wrote the compensation profile {} ({}'s impedance compensation from the identification)",
            out.display(),
            joint.name()
        );
    }
    if json {
        return print_json(&json!({
            "inertia": x.inertia,
            "viscous": x.viscous,
            "gravity": x.gravity,
            "coulomb": x.coulomb,
            "residual_rms": x.residual_rms,
            "samples": x.samples,
            "rate_hz": x.rate_hz,
        }));
    }
    outln!(
        "identification of Lee & Sankai 2005 eq (1) from {}",
        path.display()
    );
    outln!("  {} samples used at {:.1} Hz", x.samples, x.rate_hz);
    outln!("  {:<28} {:>12}", "parameter", "value");
    outln!("  {:<28} {:>12.5} kg m²", "inertia I", x.inertia);
    outln!("  {:<28} {:>12.5} N m s/rad", "viscous D", x.viscous);
    outln!("  {:<28} {:>12.5} N m", "gravity moment Mgl", x.gravity);
    outln!("  {:<28} {:>12.5} N m", "Coulomb friction C", x.coulomb);
    outln!("  {:<28} {:>12.5} N m", "residual RMS", x.residual_rms);
    Ok(Status::Success.into())
}

fn load_model(path: &std::path::Path) -> anyhow::Result<ModelFile> {
    Ok(ModelFile::load(path)?)
}

fn lq(path: &std::path::Path, json: bool) -> anyhow::Result<ExitCode> {
    let model = load_model(path)?;
    let d = design_lq(&model)?;
    if json {
        return print_json(&json!({
            "k": to_rows(&d.dare.k),
            "p": to_rows(&d.dare.p),
            "residual": d.dare.residual,
            "closed_loop_radius": d.dare.closed_loop_radius,
        }));
    }
    outln!("discrete LQ design for {} (u = −k x)", path.display());
    if model.dt.is_some() {
        outln!(
            "  continuous model discretised by zero-order hold, dt = {:?} s",
            model.dt
        );
    }
    out!("{}", fmt_matrix("k", &d.dare.k));
    out!("{}", fmt_matrix("p", &d.dare.p));
    outln!("DARE residual (max abs)      {:.3e}", d.dare.residual);
    outln!(
        "closed-loop spectral radius  {:.9}",
        d.dare.closed_loop_radius
    );
    Ok(Status::Success.into())
}

fn kalman(path: &std::path::Path, json: bool) -> anyhow::Result<ExitCode> {
    let model = load_model(path)?;
    let d = design_kalman(&model)?;
    if json {
        return print_json(&json!({
            "l": to_rows(&d.l),
            "p": to_rows(&d.p),
            "residual": d.residual,
            "error_radius": d.error_radius,
        }));
    }
    outln!("steady-state Kalman filter for {}", path.display());
    outln!("  x̂ = x⁻ + l (y − c x⁻);  p = a-priori error covariance");
    out!("{}", fmt_matrix("l", &d.l));
    out!("{}", fmt_matrix("p", &d.p));
    outln!("filter DARE residual (max abs)      {:.3e}", d.residual);
    outln!("error dynamics spectral radius      {:.9}", d.error_radius);
    Ok(Status::Success.into())
}

fn filter(order: usize, cutoff: f64, rate: f64, json: bool) -> anyhow::Result<ExitCode> {
    let f = lowpass(order, cutoff, rate)?;
    if json {
        return print_json(&json!({ "sos": f.sos }));
    }
    outln!("Butterworth low-pass, order {order}, cutoff {cutoff} Hz, rate {rate} Hz");
    outln!(
        "  {:>3} {:>15} {:>15} {:>15} {:>4} {:>15} {:>15}",
        "sec",
        "b0",
        "b1",
        "b2",
        "a0",
        "a1",
        "a2"
    );
    for (i, s) in f.sos.iter().enumerate() {
        outln!(
            "  {:>3} {:>15.8e} {:>15.8e} {:>15.8e} {:>4} {:>15.8e} {:>15.8e}",
            i,
            s[0],
            s[1],
            s[2],
            s[3],
            s[4],
            s[5]
        );
    }
    let dc = sos_response(&f.sos, 0.0, rate).norm();
    let at_cut = sos_response(&f.sos, cutoff, rate).norm();
    outln!(
        "  gain: DC {:.6}, at cutoff {:.4} dB",
        dc,
        20.0 * at_cut.log10()
    );
    Ok(Status::Success.into())
}

fn stability(a: &StabilityArgs) -> anyhow::Result<ExitCode> {
    let params = StabilityParameters {
        i_m: a.i_m,
        i_s: a.i_s,
        i_arm: a.i_arm,
        omega_ne: a.omega_ne,
        omega_lo: a.omega_lo,
        b_c: a.b_c,
        i_h: a.i_h,
        b_h: a.b_h,
        k_h: a.k_h,
    };
    params.validate()?;
    for (name, v) in [
        ("k_p", a.k_p),
        ("freq", a.freq),
        ("ic_fraction", a.ic_fraction),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(crate::exit::usage(format_args!(
                "--{} must be a positive number, got {v}",
                name.replace('_', "-")
            )));
        }
    }
    let simple = SimplifiedModel {
        k_p: a.k_p,
        ..SimplifiedModel::new(params, 0.0)
    };
    let min_vi = params.min_virtual_inertia();
    let min_vi_num = numeric_min_virtual_inertia(&simple)
        .map_err(|e| anyhow::Error::new(e).context("eq (9) pole search"))?;
    let ic_bound = params.ic_lower_bound();
    let ic_bound_num = numeric_ic_lower_bound(&simple)
        .map_err(|e| anyhow::Error::new(e).context("eq (13) pole search"))?;
    let ic_fig9 = -a.ic_fraction * (params.i_arm + params.i_h);
    let db = admittance_gain_db(&simple, ic_fig9, a.freq);

    let mut detailed = DetailedModel::seed_with_our_controller();
    detailed.params = params;
    detailed.encoder = match a.encoder {
        EncoderArg::Motor => Encoder::Motor,
        EncoderArg::Output => Encoder::Output,
    };
    detailed.drive = match a.drive {
        DriveArg::Compliant => Drive::Compliant,
        DriveArg::Rigid => Drive::Rigid,
    };
    let location = a.torque_sensor.location();
    detailed.port = match location {
        exo_control::config::TorqueSensorLocation::DriveSide => SensorPort::S,
        exo_control::config::TorqueSensorLocation::Cuff => SensorPort::P,
    };
    let least_damping = a.min_wearer_damping.unwrap_or_else(|| {
        f64::from(exo_control::compensation::InertiaConfig::default().min_wearer_damping)
    });
    let bound = controller_bound(location, least_damping)?;
    if let Some(ib) = a.virtual_inertia {
        detailed.controller = detailed.controller.with_admittance_model(ib, 0.0, 0.0)?;
    }
    let t = alpha_threshold(&detailed)?;
    let verdict = match t.alpha {
        Some(_) => "stable at I_c = 0; loses stability at the threshold",
        None if t.radius_at_zero >= 1.0 => "UNSTABLE already at I_c = 0 (no threshold)",
        None => "stable for every I_c down to −10 (I_arm + I_h)",
    };
    if a.json {
        return print_json(&json!({
            "min_virtual_inertia": min_vi,
            "min_virtual_inertia_numeric": min_vi_num,
            "min_virtual_inertia_approx_eq10": params.i_m,
            "ic_lower_bound": ic_bound,
            "ic_lower_bound_numeric": ic_bound_num,
            "alpha_threshold": t.alpha,
            "alpha_threshold_ic": t.ic,
            "detailed_radius_at_ic_zero": t.radius_at_zero,
            "detailed_dominant_pole_at_ic_zero": t.dominant_pole_at_zero,
            "detailed_dominant_pole_hz": t.dominant_pole_hz,
            "detailed_drive": detailed.drive,
            "detailed_encoder": detailed.encoder,
            "detailed_port": detailed.port,
            "admittance_gain_db_1hz": db,
            "admittance_gain_freq_hz": a.freq,
            "admittance_gain_ic": ic_fig9,
            "controller_bound": bound,
        }));
    }
    outln!("Aguirre-Ollinger et al. 2010 stability analyses");
    outln!("simplified model (Fig. 6–8, k_p = {} N m s/rad):", a.k_p);
    outln!(
        "  min virtual inertia eq (9)      {:>10.6} kg m²  (poles: {:.6}; eq (10) ≈ I_m = {})",
        min_vi,
        min_vi_num,
        params.i_m
    );
    outln!(
        "  I_c lower bound eq (13)         {:>10.6} kg m²  (poles: {:.6})",
        ic_bound,
        ic_bound_num
    );
    outln!(
        "  |Y_e^h| at {} Hz, I_c = {:.4}   {:>+10.3} dB relative to I_c = 0 (Fig. 9)",
        a.freq,
        ic_fig9,
        db
    );
    outln!(
        "detailed model (Fig. 10, our controller, {:?} drive, {:?} encoder, sensor at port {:?}):",
        detailed.drive,
        detailed.encoder,
        detailed.port
    );
    outln!(
        "  closed-loop spectral radius at I_c = 0: {:.6} -> {verdict}",
        t.radius_at_zero
    );
    outln!(
        "  dominant pole at I_c = 0: z = {:.4}{:+.4}i ({:.1} Hz)",
        t.dominant_pole_at_zero[0],
        t.dominant_pole_at_zero[1],
        t.dominant_pole_hz
    );
    match (t.alpha, t.ic) {
        (Some(alpha), Some(ic)) => outln!(
            "  α_i threshold eq (20)           {alpha:>10.4}      (I_c = {ic:.4} kg m²; seed: ≈ 0.53)"
        ),
        _ => outln!(
            "  α_i threshold eq (20)           none (seed: ≈ 0.53); see docs/control/stability.md"
        ),
    }
    outln!(
        "controller bound (what exo-control enforces; sensor {}, wearer damping ≥ {} N m s/rad, \
         limb inertia {} kg m²):",
        bound.location,
        bound.min_wearer_damping,
        bound.limb_inertia
    );
    match bound.analysis_threshold {
        Some(ic) => outln!("  threshold, detailed model       {ic:>10.4} kg m²"),
        None => outln!("  threshold, detailed model       none found"),
    }
    outln!(
        "  threshold, controller table     {:>10.4} kg m²",
        bound.table_threshold
    );
    outln!(
        "  I_c accepted                    [{:.4}, 0] kg m² (80 % of the threshold)",
        bound.bound
    );
    Ok(Status::Success.into())
}

fn calibrate(
    path: &std::path::Path,
    task: Option<TaskArg>,
    base: Option<&std::path::Path>,
    out: Option<&std::path::Path>,
    force: bool,
    json: bool,
) -> anyhow::Result<ExitCode> {
    // Before any work: an output that would replace the trial, the base or an existing file
    // is refused now, not after the calibration.
    let inputs: Vec<&std::path::Path> = std::iter::once(path).chain(base).collect();
    let output = out
        .map(|o| Output::prepare(o, force, &inputs))
        .transpose()?;
    let (series, logged_task): (SensorSeries, Option<TrialTask>) = if log_input::is_mcap(path) {
        let trial = log_input::series_from_log(path)?;
        if let Some(t) = &trial.truncated {
            eprintln!(
                "exo: warning: {}: {t}; calibrating from the readable part",
                path.display()
            );
        }
        let logged = match trial.task {
            Some(exo_frames::Task::Walk | exo_frames::Task::WalkSupport) => Some(TrialTask::Walk),
            Some(exo_frames::Task::StandUp) => Some(TrialTask::StandUp),
            Some(exo_frames::Task::Stairs) => Some(TrialTask::Stairs),
            _ => None,
        };
        (trial.series, logged)
    } else {
        (SensorSeries::from_table(&Table::load(path)?)?, None)
    };
    let task = match (task, logged_task) {
        (Some(TaskArg::Walk), _) => TrialTask::Walk,
        (Some(TaskArg::StandUp), _) => TrialTask::StandUp,
        (Some(TaskArg::Stairs), _) => TrialTask::Stairs,
        (None, Some(t)) => t,
        (None, None) => {
            return Err(crate::exit::usage(format_args!(
                "{}: cannot tell which motion the trial shows; pass --task walk|stand-up|stairs",
                path.display()
            )));
        }
    };
    let base_config = match base {
        Some(p) => exo_profile::load(p)?,
        None => exo_control::Config::default(),
    };
    let cal = exo_design::calibrate::calibrate(&series, task, &base_config)?;
    let text = exo_profile::to_toml_string(&cal.config);
    // Round trip through the one profile reader: what we write must load.
    exo_profile::from_toml_str(&text, "<calibrated profile>")?;
    if let Some(output) = output {
        std::fs::write(output.temp(), &text)
            .map_err(|e| {
                anyhow::Error::new(e).context(format!("writing {}", output.temp().display()))
            })
            .status(Status::Output)?;
        output.publish()?;
    }
    if json {
        return print_json(&json!({
            "task": format!("{task:?}"),
            "findings": cal.findings,
            "profile_path": out.map(|p| p.display().to_string()),
        }));
    }
    outln!(
        "calibration of {:?} thresholds from {}",
        task,
        path.display()
    );
    outln!("  {:<40} {:>10} {:>10}  basis", "key", "value", "paper");
    for f in &cal.findings {
        outln!(
            "  {:<40} {:>10.3} {:>10.3}  {}",
            f.key,
            f.value,
            f.seed,
            f.basis
        );
    }
    match out {
        Some(p) => outln!("profile written to {}", p.display()),
        None => out!("\n{text}"),
    }
    Ok(Status::Success.into())
}
