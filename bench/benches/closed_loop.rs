//! The closed loop: a simulated minute of `exo sim walk` (physics + iceoryx2 lockstep with the
//! controller process + control + MCAP logging), reported as wall time per tick, real-time
//! factor, and MCAP size per simulated minute. One run, not a criterion sample: a minute of
//! simulation is the unit the budget is stated in (docs/architecture.md "Budgets": a closed-loop simulated minute
//! in a few seconds; under 10 s on a 2-core machine).
//!
//! Needs the controller binary built with the same profile: `cargo build --release -p exo-sim`
//! (or set `EXO_CONTROLLER`). Seconds simulated: `EXO_BENCH_SECONDS` (default 60).

use exo_sim::run::{ControllerCommand, Options, run};
use exo_sim::scenario::{Scenario, ScenarioOptions};
use std::path::PathBuf;
use std::time::Duration;

fn controller() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("EXO_CONTROLLER") {
        return Some(PathBuf::from(p));
    }
    // target/<profile>/deps/closed_loop-… -> target/<profile>/exo-controller
    let me = std::env::current_exe().ok()?;
    let p = me.parent()?.parent()?.join("exo-controller");
    p.is_file().then_some(p)
}

fn main() {
    // `cargo bench` passes `--bench`; `cargo test --benches` passes nothing we need.
    if std::env::args().any(|a| a == "--list") {
        return;
    }
    let Some(program) = controller() else {
        eprintln!(
            "closed_loop: no exo-controller next to the bench; run `cargo build --release -p exo-sim` first"
        );
        return;
    };
    let seconds: f32 = std::env::var("EXO_BENCH_SECONDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(60.0);
    let out =
        std::env::temp_dir().join(format!("exo-bench-closed-loop-{}.mcap", std::process::id()));
    let opts = Options {
        scenario: Scenario::named("walk", &ScenarioOptions::default()).expect("walk"),
        assist: true,
        duration: seconds,
        out: out.clone(),
        config: exo_control::Config::default(),
        seed: 0,
        realtime: false,
        controller: ControllerCommand {
            program,
            args: Vec::new(),
        },
        peer_timeout: Duration::from_millis(500),
        noise: true,
        events: Vec::new(),
        overrides: Vec::new(),
    };
    let s = run(&opts, |_, _| {}).expect("closed-loop run");
    let bytes = s.log.as_ref().map(|l| l.bytes).unwrap_or(0);
    println!(
        "closed_loop_walk: {} ticks in {:.3} s wall: {:.2} us per tick (physics + IPC + control + logging), real-time factor {:.1}",
        s.ticks,
        s.wall_s,
        s.wall_s * 1e6 / s.ticks.max(1) as f64,
        s.realtime_factor
    );
    println!(
        "closed_loop_walk: a simulated minute takes {:.2} s; MCAP {:.2} MB per simulated minute; lockstep misses {}",
        s.wall_s * 60.0 / (s.ticks as f64 / 1000.0),
        bytes as f64 / 1e6 * 60.0 / (s.ticks as f64 / 1000.0),
        s.lockstep_misses
    );
    let _ = std::fs::remove_file(out);
}
