//! Developer probe: runs a scenario headless (no controller) and prints what the body does.
use exo_sim::run::Headless;
use exo_sim::scenario::{Scenario, ScenarioOptions};
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let name = args.get(1).map(String::as_str).unwrap_or("walk");
    let secs: f32 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(5.0);
    let s = Scenario::named(name, &ScenarioOptions::default()).unwrap();
    let mut h = Headless::new(&s, Vec::new()).unwrap();
    let w = h.weight();
    let n = (secs * 1000.0) as usize;
    let t0 = std::time::Instant::now();
    let mut sum_abs = [0.0f64; 6];
    let mut cnt = 0;
    for k in 0..n {
        let tr = h.step();
        if k % 100 == 0 {
            println!(
                "t {:.2} pelvis ({:.3},{:.3}) pitch {:.3} ang [{:.2},{:.2},{:.2},{:.2}] ank [{:.2},{:.2}] heel [{:.0},{:.0}] toe [{:.0},{:.0}] m [{:.0},{:.0},{:.0},{:.0}] am [{:.0},{:.0}] stab [{:.0},{:.0}] {:.0}",
                k as f32 * 0.001,
                tr.pelvis_position[0],
                tr.pelvis_position[1],
                tr.trunk_pitch,
                tr.angle[0],
                tr.angle[1],
                tr.angle[2],
                tr.angle[3],
                tr.ankle_angle[0],
                tr.ankle_angle[1],
                tr.contact_heel[0],
                tr.contact_heel[1],
                tr.contact_toe[0],
                tr.contact_toe[1],
                tr.muscle_torque[0],
                tr.muscle_torque[1],
                tr.muscle_torque[2],
                tr.muscle_torque[3],
                tr.ankle_torque[0],
                tr.ankle_torque[1],
                tr.stabiliser_force[0],
                tr.stabiliser_force[1],
                tr.stabiliser_torque
            );
        }
        if k as f32 * 0.001 > secs / 2.0 {
            for j in 0..4 {
                sum_abs[j] += tr.muscle_torque[j].abs() as f64;
            }
            for l in 0..2 {
                sum_abs[4 + l] += tr.ankle_torque[l].abs() as f64;
            }
            cnt += 1;
        }
    }
    let el = t0.elapsed().as_secs_f64();
    println!(
        "{} ticks in {:.3} s: {:.1} us/tick; weight {:.0} N",
        n,
        el,
        el * 1e6 / n as f64,
        w
    );
    println!(
        "mean |muscle| second half: {:?}",
        sum_abs.map(|v| (v / cnt.max(1) as f64 * 10.0).round() / 10.0)
    );
}
