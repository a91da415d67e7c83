//! Exhaustive exploration of every phase sequence over an abstract input alphabet (issue 8,
//! docs/safety/hazards.md, "Verification").
//!
//! Each sequence is run, as the controller runs it, from its entry state over every input of
//! an alphabet that puts each FRF below, between and above its thresholds and each angle in
//! its bins (standing, between, seated; straight, bent), plus a *fault* input (an invalid
//! frame: the controller resets the sequence to its safe phase). Every input is held for
//! 1 tick, for the debounce time, and past the longest timeout, from every state reached. Time
//! constants are shrunk (debounce 2, timeouts 12 ticks, …) so that every counter, clamped just
//! above the largest threshold it is compared with, has few values: the clamped state has the
//! same future as the real one, so the set of reachable clamped states is finite and is
//! explored completely. The checks, at every tick of every path:
//!
//! - **time**: no assisting (active-mode) phase lasts longer than its timeout, and under any
//!   input held constant every assisting state reaches a non-assisting phase;
//! - **re-arm**: no path from a freshly disarmed state (idle after a timeout, an abort, a reset
//!   or entry) enters an assisting phase unless it passes the sequence's re-arm input (a
//!   seated posture for standing up, the other foot in the air for walking, the other foot
//!   off its stair for stairs);
//! - **posture**: no state gives hip flexion on a standing posture (standing up) or on a
//!   loaded leg (walking, stairs), and no extension assist acts at full extension (after the
//!   controller's extension fade).
//!
//! Walking support's estimator is explored for its own invariants: at most one leg off the
//! ground's support at a time, swing bounded by the swing span.
//!
//! Every non-zero assist seen on the way must be a row of the hazard log's assist trace
//! (docs/safety/hazards.md), and every row must be seen. The number of states and transitions
//! explored is printed (`--nocapture`).

use exo_control::Config;
use exo_control::frames::{JOINTS, Joint, JointMode, LEGS, Leg, Phase};
use exo_control::phase::SensorView;
use exo_control::phase::stairs::Stairs;
use exo_control::phase::stand_up::StandUp;
use exo_control::phase::walking::Walking;
use exo_control::safety::extension_fade;
use exo_control::sequence::{Sequence, SequenceInput};
use exo_control::support::intention::Intention;
use std::collections::{HashMap, HashSet, VecDeque};
use std::hash::Hash;

/// Every counter is clamped here: above every threshold of [`small_config`].
const LIMIT: u32 = 13;

/// The real logic with small time constants.
fn small_config() -> Config {
    let mut c = Config::default();
    c.debounce.ticks = 2;
    c.ramp.assist_ticks = 1;
    c.walk.phase_timeout_ticks = 12;
    c.walk.lift_window_ticks = 6;
    c.stand_up.phase_timeout_ticks = 12;
    c.stand_up.rearm_ticks = 4;
    c.stairs.phase_timeout_ticks = 12;
    c.stairs.lift_window_ticks = 6;
    c.walk_support.swing_ticks = 5;
    c.walk_support.t_wait_ticks = 8;
    c.walk_support.blend_ticks = 2;
    c.validate().expect("the exploration config is valid");
    c
}

/// One symbol of the alphabet: a sensor view, or the fault that resets the sequence.
#[derive(Clone, Copy, Debug)]
enum Input {
    View(SensorView),
    Fault,
}

/// A sequence under exploration and the facts the checks need about it.
trait Explored: Sequence + Copy + Eq + Hash + std::fmt::Debug {
    /// The state with its counters clamped (and, for per-leg machines, only the explored leg
    /// kept).
    fn clamp(self, leg: Leg) -> Self;
    /// The timeout of the phase a leg is in (assisting phases only).
    fn timeout(config: &Config) -> u32;
    /// Legs that are freshly disarmed in this state (just entered a non-assisting, disarmed
    /// phase).
    fn freshly_disarmed(&self) -> Vec<Leg>;
    /// True if `input` is the re-arm input for `leg`.
    fn rearms(config: &Config, leg: Leg, view: &SensorView) -> bool;
    /// A posture violation of the command in this state under `view`, if any.
    fn posture_violation(&self, config: &Config, view: &SensorView) -> Option<String>;
}

fn command_assist(s: &impl Sequence, c: &Config, view: &SensorView, j: Joint) -> (JointMode, f32) {
    let input = SequenceInput {
        view: *view,
        velocity: [0.0; JOINTS],
    };
    let cmd = s.command(c, &input, j);
    let faded = extension_fade(&c.safety, j as usize, cmd.assist, view.angle[j as usize]);
    (cmd.mode, faded)
}

fn assisting(s: &impl Sequence, c: &Config, leg: Leg) -> bool {
    let view = SensorView::default();
    [leg.hip(), leg.knee()]
        .iter()
        .any(|j| command_assist(s, c, &view, *j).0 == JointMode::Active)
}

/// Extension assist at full extension, for any sequence.
fn extension_at_full(s: &impl Sequence, c: &Config, view: &SensorView) -> Option<String> {
    for j in Joint::ALL {
        let (_, a) = command_assist(s, c, view, j);
        if a < 0.0 && view.angle[j as usize] <= c.safety.full_extension[j as usize] {
            return Some(format!("extension assist {a} at full extension on {j:?}"));
        }
    }
    None
}

impl Explored for StandUp {
    fn clamp(self, _: Leg) -> Self {
        self.clamped(LIMIT)
    }
    fn timeout(c: &Config) -> u32 {
        c.stand_up.phase_timeout_ticks
    }
    fn freshly_disarmed(&self) -> Vec<Leg> {
        let disarmed = matches!(self.current(), Phase::Idle | Phase::P4);
        if disarmed && self.phase_ticks(Leg::Right) == 0 {
            Leg::ALL.to_vec()
        } else {
            Vec::new()
        }
    }
    fn rearms(c: &Config, _: Leg, v: &SensorView) -> bool {
        let u = &c.stand_up;
        v.angle[Joint::RightHip as usize] > u.seated_hip_threshold
            && v.angle[Joint::RightKnee as usize] > u.seated_knee_threshold
            && v.frf_heel[Leg::Right as usize] < u.rear_threshold
    }
    fn posture_violation(&self, c: &Config, v: &SensorView) -> Option<String> {
        for hip in [Joint::LeftHip, Joint::RightHip] {
            let (_, a) = command_assist(self, c, v, hip);
            if a > 0.0 && v.angle[hip as usize] <= c.stand_up.seated_hip_threshold {
                return Some(format!("hip flexion {a} on a standing posture ({hip:?})"));
            }
        }
        extension_at_full(self, c, v)
    }
}

/// Hip flexion on a leg whose foot carries more than `loaded` N.
fn flexion_on_loaded_leg(
    s: &impl Sequence,
    c: &Config,
    v: &SensorView,
    loaded: f32,
) -> Option<String> {
    for leg in Leg::ALL {
        let (_, a) = command_assist(s, c, v, leg.hip());
        if a > 0.0 && v.foot_load(leg) >= loaded {
            return Some(format!("hip flexion {a} on the loaded {leg:?} leg"));
        }
    }
    extension_at_full(s, c, v)
}

impl Explored for Walking {
    fn clamp(self, leg: Leg) -> Self {
        self.clamped(LIMIT).isolated(leg)
    }
    fn timeout(c: &Config) -> u32 {
        c.walk.phase_timeout_ticks
    }
    fn freshly_disarmed(&self) -> Vec<Leg> {
        Leg::ALL
            .into_iter()
            .filter(|l| self.phase(*l) == Phase::Idle && self.phase_ticks(*l) == 0)
            .collect()
    }
    fn rearms(c: &Config, leg: Leg, v: &SensorView) -> bool {
        v.foot_load(leg.other()) < c.walk.lift_off_threshold
    }
    fn posture_violation(&self, c: &Config, v: &SensorView) -> Option<String> {
        flexion_on_loaded_leg(self, c, v, c.walk.rear_threshold)
    }
}

impl Explored for Stairs {
    fn clamp(self, leg: Leg) -> Self {
        self.clamped(LIMIT).isolated(leg)
    }
    fn timeout(c: &Config) -> u32 {
        c.stairs.phase_timeout_ticks
    }
    fn freshly_disarmed(&self) -> Vec<Leg> {
        Leg::ALL
            .into_iter()
            .filter(|l| self.phase(*l) == Phase::Idle && self.phase_ticks(*l) == 0)
            .collect()
    }
    fn rearms(c: &Config, leg: Leg, v: &SensorView) -> bool {
        v.frf_toe[leg.other() as usize] < c.stairs.other_front_threshold - c.debounce.frf_hysteresis
    }
    fn posture_violation(&self, c: &Config, v: &SensorView) -> Option<String> {
        flexion_on_loaded_leg(self, c, v, c.stairs.own_front_threshold)
    }
}

/// A transition of the explored graph: input index, duration, next state, legs entering an
/// assisting phase on the way.
type Edge<S> = (usize, u32, S, [bool; LEGS]);

/// What exploring one sequence found.
#[derive(Debug, Default)]
struct Report {
    states: usize,
    transitions: usize,
    ticks: u64,
    violations: Vec<String>,
    /// Every non-zero assist seen: (phase name, "hip"/"knee", "flexion"/"extension").
    assists: HashSet<(&'static str, &'static str, &'static str)>,
}

/// Holds `input` for `ticks` from `state`; per tick checks time and posture. Returns the
/// clamped end state, whether each leg entered an assisting phase on the way, and the states
/// passed.
fn hold<S: Explored>(
    c: &Config,
    leg: Leg,
    state: S,
    input: &Input,
    ticks: u32,
    report: &mut Report,
) -> (S, [bool; LEGS]) {
    let mut s = state;
    let mut entered = [false; LEGS];
    for _ in 0..ticks {
        let before: [bool; LEGS] = Leg::ALL.map(|l| assisting(&s, c, l));
        match input {
            Input::View(v) => {
                let si = SequenceInput {
                    view: *v,
                    velocity: [0.0; JOINTS],
                };
                s.step(c, &si);
                for j in Joint::ALL {
                    let (_, a) = command_assist(&s, c, v, j);
                    if a != 0.0 {
                        let kind = if j.is_hip() { "hip" } else { "knee" };
                        let dir = if a > 0.0 { "flexion" } else { "extension" };
                        report.assists.insert((s.phase(j.leg()).name(), kind, dir));
                    }
                }
                if let Some(why) = s.posture_violation(c, v) {
                    report
                        .violations
                        .push(format!("posture: {why} in {s:?} under {v:?}"));
                }
            }
            Input::Fault => {
                s = S::enter(c, &SequenceInput::default());
            }
        }
        report.ticks += 1;
        let now = assisting(&s, c, leg);
        entered[leg as usize] |= now && !before[leg as usize];
        if now && s.phase_ticks(leg) > S::timeout(c) {
            report.violations.push(format!(
                "time: {leg:?} assisting for {} ticks in {s:?}",
                s.phase_ticks(leg)
            ));
        }
        s = s.clamp(leg);
    }
    (s, entered)
}

/// Explores `S` over `views` (and the fault), then checks the re-arm and exit properties on
/// the graph; for per-leg machines, the machine of `leg`.
fn explore<S: Explored>(c: &Config, views: &[SensorView], leg: Leg) -> Report {
    let explored = leg;
    let mut report = Report::default();
    let mut inputs: Vec<Input> = views.iter().copied().map(Input::View).collect();
    inputs.push(Input::Fault);
    let durations = [1, u32::from(c.debounce.ticks), LIMIT];
    let start = S::enter(c, &SequenceInput::default()).clamp(explored);
    let mut edges: HashMap<S, Vec<Edge<S>>> = HashMap::new();
    let mut queue = VecDeque::from([start]);
    let mut seen = HashSet::from([start]);
    while let Some(s) = queue.pop_front() {
        let mut out = Vec::new();
        for (i, input) in inputs.iter().enumerate() {
            for d in durations {
                let (next, entered) = hold(c, explored, s, input, d, &mut report);
                report.transitions += 1;
                out.push((i, d, next, entered));
                if seen.insert(next) {
                    queue.push_back(next);
                }
            }
        }
        edges.insert(s, out);
    }
    report.states = seen.len();

    // Exit: every assisting state, under every input held past the timeout, ends up in a
    // non-assisting phase of that leg within two timeouts.
    let leg = explored;
    for s in seen.iter().filter(|s| assisting(*s, c, leg)) {
        for input in &inputs {
            let mut scratch = Report::default();
            let (a, _) = hold(c, leg, *s, input, S::timeout(c) + 1, &mut scratch);
            let (b, _) = hold(c, leg, a, input, S::timeout(c) + 1, &mut scratch);
            if assisting(&a, c, leg) && assisting(&b, c, leg) {
                report.violations.push(format!(
                    "exit: {leg:?} still assisting after 2 timeouts from {s:?} under {input:?}"
                ));
            }
        }
    }

    // Re-arm: from each freshly disarmed state, without the leg's re-arm input, no edge
    // enters an assisting phase.
    let roots: Vec<S> = seen
        .iter()
        .filter(|s| s.freshly_disarmed().contains(&leg))
        .copied()
        .collect();
    let mut reached: HashSet<S> = roots.iter().copied().collect();
    let mut queue: VecDeque<S> = roots.into_iter().collect();
    while let Some(s) = queue.pop_front() {
        for (i, d, next, entered) in edges.get(&s).into_iter().flatten() {
            let rearm = match &inputs[*i] {
                Input::View(v) => S::rearms(c, leg, v),
                Input::Fault => false,
            };
            if rearm {
                continue;
            }
            if entered[leg as usize] {
                report.violations.push(format!(
                    "re-arm: {leg:?} entered assist from {s:?} under {:?} held {d} ticks \
                     without its re-arm input",
                    inputs[*i]
                ));
            }
            if reached.insert(*next) {
                queue.push_back(*next);
            }
        }
    }
    report
}

/// The rows of the hazard log's assist trace for `task`: (phase, joint, direction).
fn traced(task: &str) -> HashSet<(String, String, String)> {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/safety/hazards.md");
    let text = std::fs::read_to_string(path).expect("docs/safety/hazards.md");
    let table = text
        .split("## Assist trace")
        .nth(1)
        .expect("an assist trace section");
    let mut rows = HashSet::new();
    for line in table.lines().filter(|l| l.starts_with('|')) {
        let cells: Vec<&str> = line.split('|').map(str::trim).collect();
        if cells.len() > 6 && cells[1] == task {
            rows.insert((cells[2].into(), cells[3].into(), cells[4].into()));
            assert!(
                cells[6].contains("H-"),
                "an assist row without hazards: {line}"
            );
        }
    }
    rows
}

/// Every assist the exploration saw is a row of the assist trace, and every row was seen.
fn check_trace(task: &str, report: &Report) {
    let rows = traced(task);
    let seen: HashSet<(String, String, String)> = report
        .assists
        .iter()
        .map(|(p, j, d)| (p.to_string(), j.to_string(), d.to_string()))
        .collect();
    for a in &seen {
        assert!(
            rows.contains(a),
            "{task}: assist {a:?} has no row in docs/safety/hazards.md's assist trace"
        );
    }
    for r in &rows {
        assert!(
            seen.contains(r),
            "{task}: trace row {r:?} never seen as an assist"
        );
    }
}

fn check(name: &str, report: &Report) {
    println!(
        "{name}: {} abstract states, {} transitions, {} ticks explored, {} violations",
        report.states,
        report.transitions,
        report.ticks,
        report.violations.len()
    );
    assert!(
        report.violations.is_empty(),
        "{name}: {} violations, first: {:#?}",
        report.violations.len(),
        &report.violations[..report.violations.len().min(5)]
    );
    assert!(report.states > 10, "{name}: exploration too small");
}

fn view(hips: [f32; 2], knees: [f32; 2], heel: [f32; 2], toe: [f32; 2]) -> SensorView {
    SensorView {
        frf_heel: heel,
        frf_toe: toe,
        angle: [hips[0], knees[0], hips[1], knees[1]],
    }
}

#[test]
fn standing_up_every_reachable_state_is_safe() {
    let c = small_config();
    let mut views = Vec::new();
    // f_r below V_r (seated), between V_r and 0.8 V_max, above it; right hip standing (below
    // V_th), mid, seated; right knee straight (full extension), bent, seated.
    for f_r in [20.0, 100.0, 400.0] {
        for hip in [0.05, 0.6, 1.5] {
            for knee in [0.0, 0.6, 1.5] {
                views.push(view([hip; 2], [knee; 2], [f_r; 2], [30.0; 2]));
            }
        }
    }
    let report = explore::<StandUp>(&c, &views, Leg::Right);
    check("stand_up", &report);
    check_trace("stand_up", &report);
}

#[test]
fn walking_every_reachable_state_is_safe() {
    let c = small_config();
    // Per foot: in the air; heel between lift-off and V_r; heel above V_r; toe between; toe
    // above V_f (640 N); flat and loaded.
    let foot = [
        (0.0, 0.0),
        (100.0, 0.0),
        (300.0, 0.0),
        (0.0, 400.0),
        (0.0, 700.0),
        (300.0, 400.0),
    ];
    let mut views = Vec::new();
    for l in foot {
        for r in foot {
            views.push(view([0.2; 2], [0.3; 2], [l.0, r.0], [l.1, r.1]));
        }
    }
    for leg in Leg::ALL {
        let report = explore::<Walking>(&c, &views, leg);
        check(&format!("walk, {leg:?} leg"), &report);
        check_trace("walk", &report);
    }
}

#[test]
fn stairs_every_reachable_state_is_safe() {
    let c = small_config();
    // Per foot: in the air; toe between the hysteresis band and V_rf; loaded; per hip below
    // and above V_th (0.9 rad); the knee straight or bent (phase 3 extension at full
    // extension).
    let foot = [(0.0, 0.0), (20.0, 150.0), (100.0, 300.0)];
    let mut views = Vec::new();
    for l in foot {
        for r in foot {
            for hips in [[0.3, 0.3], [1.0, 0.3], [0.3, 1.0]] {
                for knee in [0.0, 0.5] {
                    views.push(view(hips, [knee; 2], [l.0, r.0], [l.1, r.1]));
                }
            }
        }
    }
    for leg in Leg::ALL {
        let report = explore::<Stairs>(&c, &views, leg);
        check(&format!("stairs, {leg:?} leg"), &report);
        check_trace("stairs", &report);
    }
}

/// Walking support's estimator (Suzuki et al. 2007, §4.2): explored over contact and release
/// of both feet; never both legs off support, a swing never longer than the swing span, and
/// from both legs in support the estimator always reaches standing (the walk stops).
#[test]
fn walk_support_every_reachable_state_keeps_one_leg_in_support() {
    let c = small_config();
    let levels = [(0.0, 0.0), (100.0, 0.0), (0.0, 100.0)];
    let mut views = Vec::new();
    for l in levels {
        for r in levels {
            views.push(view([0.0; 2], [0.0; 2], [l.0, r.0], [l.1, r.1]));
        }
    }
    let mut seen = HashSet::new();
    let mut queue = VecDeque::new();
    let start = Intention::new().clamped(LIMIT);
    seen.insert(start);
    queue.push_back(start);
    let (mut transitions, mut violations) = (0usize, Vec::new());
    let durations = [1, u32::from(c.debounce.ticks), LIMIT];
    while let Some(s) = queue.pop_front() {
        for v in &views {
            for d in durations {
                let mut x = s;
                for _ in 0..d {
                    x.step(&c, v);
                    let off = Leg::ALL
                        .iter()
                        .filter(|l| matches!(x.phase(**l), Phase::Swing | Phase::Landing))
                        .count();
                    if off > 1 {
                        violations.push(format!("both legs off support: {x:?}"));
                    }
                    for l in Leg::ALL {
                        if x.phase(l) == Phase::Swing
                            && x.phase_ticks(l) > c.walk_support.swing_ticks
                        {
                            violations.push(format!("swing too long: {x:?}"));
                        }
                    }
                    x = x.clamped(LIMIT);
                }
                transitions += 1;
                if seen.insert(x) {
                    queue.push_back(x);
                }
            }
        }
    }
    // From every state with both legs in support, both feet loaded leads to standing.
    let both_loaded = view([0.0; 2], [0.0; 2], [100.0; 2], [100.0; 2]);
    for s in &seen {
        if Leg::ALL.iter().all(|l| s.phase(*l) == Phase::Support) {
            let mut x = *s;
            for _ in 0..=c.walk_support.t_wait_ticks + 1 {
                x.step(&c, &both_loaded);
            }
            if !x.is_safe() {
                violations.push(format!("no stop from {s:?}"));
            }
        }
    }
    println!(
        "walk_support: {} abstract states, {transitions} transitions, {} violations",
        seen.len(),
        violations.len()
    );
    assert!(
        violations.is_empty(),
        "{:#?}",
        &violations[..violations.len().min(5)]
    );
    assert!(seen.len() > 10);
}
