//! Valid inputs of each target, the corpus a campaign starts from: a short synthetic log, the
//! default and a light wearer's profile, an identification CSV, and frames in both encodings.

use exo_frames::IntoBytes;
use exo_log::schema::{SensorCodec, TorqueCodec, TruthCodec};

/// The seed inputs of target `name` (empty for an unknown name).
pub fn seeds(name: &str) -> Vec<Vec<u8>> {
    match name {
        "mcap_reader" => mcap_logs(),
        "profile_toml" => vec![
            exo_profile::to_toml_string(&exo_control::Config::default()).into_bytes(),
            b"[wearer]\nbody_mass = 52.5\n[walk]\nrear_threshold = 150.0\n".to_vec(),
            b"[compensation.left_knee.admittance]\nenabled = true\n".to_vec(),
            Vec::new(),
        ],
        "identify_csv" => vec![
            identification_csv(1500),
            b"t,angle,torque\n0,0,0\n".to_vec(),
        ],
        "frame_decode" => frames(),
        _ => Vec::new(),
    }
}

fn mcap_logs() -> Vec<Vec<u8>> {
    let dir = std::env::temp_dir().join(format!("exo-fuzz-seeds-{}", std::process::id()));
    let _ = std::fs::create_dir_all(&dir);
    let path = dir.join("seed.mcap");
    let mut out = Vec::new();
    for ticks in [40, 300] {
        if exo_log::synthetic::write(&path, ticks, false).is_ok()
            && let Ok(bytes) = std::fs::read(&path)
        {
            out.push(bytes);
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
    out
}

/// An identification CSV (`t,angle,torque`): Lee & Sankai 2005 eq (1) with their Table 1
/// parameters (I 0.17, D 3.13, Mgl 3.31, C 0.57) under a 0.33/0.67/1.33 Hz excitation, `n`
/// samples at 1 kHz. Also the tests' input of `exo design identify`.
pub fn identification_csv(n: usize) -> Vec<u8> {
    let mut s = String::from("t,angle,torque\n");
    for k in 0..n {
        let t = k as f64 * 1e-3;
        let (mut th, mut w, mut a) = (0.0, 0.0, 0.0);
        for (f, amp) in [(0.33, 0.35), (0.67, 0.25), (1.33, 0.12)] {
            let om = 2.0 * std::f64::consts::PI * f;
            th += amp * (om * t).sin();
            w += amp * om * (om * t).cos();
            a -= amp * om * om * (om * t).sin();
        }
        let tau = 0.17 * a + 3.13 * w + 3.31 * f64::sin(th) + 0.57 * w.signum();
        s.push_str(&format!("{t:.3},{th:.6},{tau:.6}\n"));
    }
    s.into_bytes()
}

fn frames() -> Vec<Vec<u8>> {
    let (sensor, torque, diagnostics, truth) = exo_log::synthetic::frames(1234, true);
    let mut out = vec![
        sensor.as_bytes().to_vec(),
        torque.as_bytes().to_vec(),
        diagnostics.as_bytes().to_vec(),
        truth.as_bytes().to_vec(),
    ];
    let mut buf = Vec::new();
    SensorCodec::encode(&sensor, &mut buf);
    out.push(std::mem::take(&mut buf));
    TorqueCodec::encode(&torque, &mut buf);
    out.push(std::mem::take(&mut buf));
    TruthCodec::encode(&truth, &mut buf);
    out.push(buf);
    out
}
