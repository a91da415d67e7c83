//! The detailed stability model's controller is exo-control's: run the real
//! `Compensation::step` (f32) and exo-design's f64 mirror side by side in closed loop with the
//! same simulated joint, and require the same torques (to f32 precision).

use exo_control::compensation::{
    Compensation, CompensationConfig, CompensationInput, CompensationOutput,
};
use exo_design::discretize::zoh;
use exo_design::matrix::Mat;
use exo_design::stability::StabilityParameters;
use exo_design::stability::detailed::ControllerDesign;
use exo_frames::Joint;

/// Rigid joint: J ẇ = u + τ_h − b_h w − k_h θ; the sensor behind I_s reads
/// τ_s = τ_h − b_h w − k_h θ − (I_arm + I_h) ẇ.
struct Plant {
    phi: Mat,
    gamma: Mat,
    x: [f64; 2],
    p: StabilityParameters,
    j: f64,
}

impl Plant {
    fn new() -> Self {
        let p = StabilityParameters::default();
        let j = p.i_m + p.i_s + p.i_arm + p.i_h;
        let a = Mat::from_row_slice(2, 2, &[0.0, 1.0, -p.k_h / j, -p.b_h / j]);
        let b = Mat::from_row_slice(2, 2, &[0.0, 0.0, 1.0 / j, 1.0 / j]);
        let (phi, gamma) = zoh(&a, &b, 0.001).expect("valid");
        Self {
            phi,
            gamma,
            x: [0.0; 2],
            p,
            j,
        }
    }
    fn sensor(&self, u_held: f64, tau_h: f64) -> f64 {
        let [th, w] = self.x;
        let acc = (u_held + tau_h - self.p.b_h * w - self.p.k_h * th) / self.j;
        tau_h - self.p.b_h * w - self.p.k_h * th - (self.p.i_arm + self.p.i_h) * acc
    }
    fn step(&mut self, u: f64, tau_h: f64) {
        let [a, b] = self.x;
        self.x = std::array::from_fn(|r| {
            self.phi[(r, 0)] * a
                + self.phi[(r, 1)] * b
                + self.gamma[(r, 0)] * u
                + self.gamma[(r, 1)] * tau_h
        });
    }
}

fn human(k: usize) -> f64 {
    // A 2 N m push for 0.2 s from tick 10, then a 1 Hz sway.
    let t = k as f64 * 0.001;
    let push = if (10..210).contains(&k) { 2.0 } else { 0.0 };
    push + 0.5 * (2.0 * std::f64::consts::PI * t).sin() * (k > 500) as u8 as f64
}

#[test]
fn mirror_torques_equal_the_runtime_torques() {
    let ic = -0.1;
    let ib = 0.1;
    // The runtime config: admittance + inertia compensation on the right knee, Ī = 0.1.
    let mirror = ControllerDesign::from_control_defaults()
        .with_admittance_model(ib, 0.0, 0.0)
        .expect("valid");
    let mut config = CompensationConfig::default();
    {
        let j = &mut config.right_knee;
        j.admittance.enabled = true;
        j.admittance.inertia = ib as f32;
        j.admittance.phi = mirror.phi.map(|r| r.map(|v| v as f32));
        j.admittance.gamma = mirror.gamma.map(|v| v as f32);
        j.admittance.torque_limit = 1.0e6;
        j.admittance.integral_limit = 1.0e6;
        j.admittance.tracking_limit = 1.0e6;
        j.inertia.enabled = true;
        j.inertia.gain = ic as f32;
    }
    config
        .validate(exo_control::config::TorqueSensorLocation::DriveSide)
        .expect("valid config");
    let mut runtime = Compensation::new(&config);
    let mut out = CompensationOutput::default();
    let knee = Joint::RightKnee as usize;
    let mut input = CompensationInput {
        valid: [true; 4],
        enabled: [true; 4],
        ..CompensationInput::default()
    };

    let (mut plant_rt, mut plant_m) = (Plant::new(), Plant::new());
    let mut xc = vec![0.0; mirror.states()];
    let (mut u_rt, mut u_m) = (0.0_f64, 0.0_f64);
    let mut worst: f64 = 0.0;
    let mut peak: f64 = 0.0;
    for k in 0..3000 {
        let th = human(k);
        // runtime
        input.angle[knee] = plant_rt.x[0] as f32;
        input.interaction_torque[knee] = plant_rt.sensor(u_rt, th) as f32;
        runtime.step(&config, &input, &mut out);
        u_rt = f64::from(out.admittance[knee] + out.inertia[knee] + out.impedance[knee]);
        plant_rt.step(u_rt, th);
        // mirror
        let tau_s = plant_m.sensor(u_m, th);
        let (next, u) = mirror.step(&xc, plant_m.x[0], tau_s, ic);
        xc = next;
        u_m = u;
        plant_m.step(u_m, th);
        worst = worst.max((u_rt - u_m).abs());
        peak = peak.max(u_m.abs());
    }
    assert!(
        peak > 0.1,
        "the test must exercise the loop (peak torque {peak})"
    );
    assert!(
        worst <= 2e-3 * peak,
        "runtime and mirror differ by {worst} N m (peak {peak} N m)"
    );
    eprintln!("peak {peak} N m, worst difference {worst} N m");
}
