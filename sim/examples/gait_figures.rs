//! Developer tool: normative-style gait figures of a walk log from `/truth` (issue 10 makes
//! this `exo review --normative`): mean |hip| and |knee| muscle moment per kg, the ankle's
//! plantarflexor peak per kg, each foot's vertical ground reaction peaks and mid-stance valley
//! in body weights, stance and double-support shares, the stabiliser's mean force and torque,
//! from `FROM` s on. Usage: `cargo run --example gait_figures -- LOG [FROM]`.

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let Some(path) = args.get(1) else {
        eprintln!("usage: gait_figures LOG [FROM_S]");
        std::process::exit(2);
    };
    let from: f64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(5.0);
    let log = exo_log::read(std::path::Path::new(path)).expect("log");
    let mass: f64 = log
        .metadata
        .as_ref()
        .and_then(|m| m.extra.iter().find(|(k, _)| k == "total_mass_kg"))
        .and_then(|(_, v)| v.parse().ok())
        .unwrap_or(78.0);
    let bw = mass * 9.81;
    let t: Vec<_> = log
        .truths
        .iter()
        .filter(|t| t.tick as f64 * 1e-3 >= from)
        .collect();
    let n = t.len().max(1) as f64;
    let mean = |f: &dyn Fn(&exo_frames::TruthFrame) -> f64| t.iter().map(|x| f(x)).sum::<f64>() / n;
    let hip = mean(&|x| 0.5 * (x.muscle_torque[0].abs() + x.muscle_torque[2].abs()) as f64) / mass;
    let knee = mean(&|x| 0.5 * (x.muscle_torque[1].abs() + x.muscle_torque[3].abs()) as f64) / mass;
    let pf = t
        .iter()
        .map(|x| -(x.ankle_torque[0].min(x.ankle_torque[1])) as f64)
        .fold(0.0, f64::max)
        / mass;
    let grf = |x: &exo_frames::TruthFrame, l: usize| (x.contact_heel[l] + x.contact_toe[l]) as f64;
    let stance = t.iter().filter(|x| grf(x, 0) > 20.0).count() as f64 / n;
    let double = t
        .iter()
        .filter(|x| grf(x, 0) > 20.0 && grf(x, 1) > 20.0)
        .count() as f64
        / n;
    // Peaks and valley per stance of the left foot: first half peak, second half peak, valley.
    let mut stances: Vec<Vec<f64>> = Vec::new();
    let mut cur: Vec<f64> = Vec::new();
    for x in &t {
        let g = grf(x, 0);
        if g > 20.0 {
            cur.push(g / bw);
        } else if !cur.is_empty() {
            stances.push(std::mem::take(&mut cur));
        }
    }
    let (mut p1, mut p2, mut v) = (Vec::new(), Vec::new(), Vec::new());
    let mut rise = Vec::new();
    for s in stances.iter().filter(|s| s.len() > 200) {
        let h = s.len() / 2;
        let first = (0..h).max_by(|a, b| s[*a].total_cmp(&s[*b])).unwrap_or(0);
        rise.push(first as f64 * 1e-3);
        p1.push(s[..h].iter().copied().fold(0.0, f64::max));
        p2.push(s[h..].iter().copied().fold(0.0, f64::max));
        v.push(
            s[s.len() / 4..3 * s.len() / 4]
                .iter()
                .copied()
                .fold(f64::INFINITY, f64::min),
        );
    }
    let avg = |x: &[f64]| x.iter().sum::<f64>() / x.len().max(1) as f64;
    // Loading response: from heel contact until the forefoot carries more than the heel.
    let mut lr = Vec::new();
    let mut start: Option<usize> = None;
    for (i, x) in t.iter().enumerate() {
        let (h, f) = (x.contact_heel[0], x.contact_toe[0]);
        if start.is_none()
            && h > 20.0
            && (i == 0 || t[i - 1].contact_heel[0] + t[i - 1].contact_toe[0] <= 20.0)
        {
            start = Some(i);
        }
        if let Some(s0) = start
            && f > h
        {
            lr.push((i - s0) as f64 * 1e-3);
            start = None;
        }
    }
    let fz = mean(&|x| x.stabiliser_force[1].abs() as f64);
    let fx = mean(&|x| x.stabiliser_force[0].abs() as f64);
    let ty = mean(&|x| x.stabiliser_torque.abs() as f64);
    println!(
        "walk figures from {from} s ({} ticks, {mass:.1} kg):",
        t.len()
    );
    println!("  mean |hip muscle moment|   {hip:.3} N m/kg   (normative 0.3–0.45)");
    println!("  mean |knee muscle moment|  {knee:.3} N m/kg   (normative 0.2–0.35)");
    println!("  ankle plantarflexor peak   {pf:.3} N m/kg   (normative 1.3–1.6)");
    println!(
        "  vertical GRF per foot      peaks {:.2} / {:.2} BW, valley {:.2} BW over {} stances (normative 1.0–1.3, valley 0.6–0.85)",
        avg(&p1),
        avg(&p2),
        avg(&v),
        p1.len()
    );
    println!(
        "  heel loading (strike until the forefoot carries more) {:.3} s (normative ≈ 0.1–0.15 s of heel loading)",
        avg(&lr)
    );
    println!(
        "  stance / double support    {:.1} % / {:.1} % of the time (normative ≈ 60 % / ≈ 20 %)",
        100.0 * stance,
        100.0 * double
    );
    println!(
        "  stabiliser mean |force|    forward {fx:.1} N, up {fz:.1} N ({:.1} % BW); mean |pitch torque| {ty:.1} N m ({:.3} N m/kg)",
        100.0 * fz / bw,
        ty / mass
    );
    println!(
        "  loading response: initial contact to the first vertical GRF peak {:.3} s (normative ≈ 0.1–0.15 s)",
        rise.iter().sum::<f64>() / rise.len().max(1) as f64
    );
    let zmin = t
        .iter()
        .map(|x| x.pelvis_position[1])
        .fold(f32::INFINITY, f32::min);
    let (pmin, pmax) = t
        .iter()
        .fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), x| {
            (a.min(x.trunk_pitch), b.max(x.trunk_pitch))
        });
    println!("  pelvis height min {zmin:.3} m; trunk pitch {pmin:.3} … {pmax:.3} rad");
    let names = ["left_hip", "left_knee", "right_hip", "right_knee"];
    for (j, name) in names.iter().enumerate() {
        let jt = mean(&|x| x.muscle_torque[j].abs() as f64);
        let af = mean(&|x| x.activation_flexor[j] as f64);
        let ae = mean(&|x| x.activation_extensor[j] as f64);
        println!("  {name}: J_tm {jt:.2} N m, activation flexors {af:.4}, extensors {ae:.4}");
    }
}
