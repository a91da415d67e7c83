//! The host reference: the same exo-control, built for the host, on the same frames, driven
//! by the same `exo_runtime::TickDriver` as the image: a thin adapter that replays the script
//! and acts out its injections as the image does.

use crate::proof_script::ProofScript;
use anyhow::{Context, Result, bail};
use exo_control::{Config, Controller};
use exo_frames::{DiagnosticsFrame, FaultFlags, Phase, TorqueFrame};
use exo_runtime::driver::StepTimer;
use exo_runtime::replay_script::{Injection, ReplayScript};
use exo_runtime::{Acquired, SensorInput, Telemetry, TickDriver, TickOutcome, TorqueOutput};
use std::path::Path;

/// What the host computed.
#[derive(Debug)]
pub struct HostRun {
    /// The configuration, read from the profile exactly as the firmware build read it.
    pub config: Config,
    /// Its postcard encoding (the firmware reports its decoded copy re-encoded).
    pub config_bytes: Vec<u8>,
    /// One torque frame per script frame, after the firmware's overrun rules.
    pub torques: Vec<TorqueFrame>,
    /// One diagnostics frame per script frame.
    pub diagnostics: Vec<DiagnosticsFrame>,
}

/// The script as the image's sensors and outputs.
struct Replay<'a> {
    script: &'a ReplayScript,
    torques: Vec<TorqueFrame>,
    diagnostics: Vec<DiagnosticsFrame>,
}

impl SensorInput for Replay<'_> {
    fn acquire(&mut self, tick: u64) -> Acquired {
        let i = tick as usize;
        match self.script.frames.get(i) {
            None => Acquired::End,
            Some(_) if self.script.injection_at(i) == Some(Injection::Missing) => Acquired::Missing,
            Some(f) => Acquired::Frame(*f),
        }
    }
}

impl TorqueOutput for Replay<'_> {
    fn command(&mut self, frame: &TorqueFrame) {
        self.torques.push(*frame);
    }
}

impl Telemetry for Replay<'_> {
    fn record(&mut self, _: &TorqueFrame, diagnostics: &DiagnosticsFrame, _: u32) {
        self.diagnostics.push(*diagnostics);
    }
}

impl StepTimer for Replay<'_> {}

/// Runs the controller over the script as the image does: `stale_tick` where the frame is
/// lost, `step` otherwise, and an overrun at each overrun injection (the image burns 1.5 ms
/// in that tick).
pub fn run(profile: &Path, sc: &ProofScript) -> Result<HostRun> {
    let config = exo_profile::load(profile)?;
    let config_bytes = postcard::to_allocvec(&config).context("encoding the config")?;
    let controller = Controller::new(&config)
        .map_err(|e| anyhow::anyhow!("profile {} rejected: {e:?}", profile.display()))?;
    let mut driver = TickDriver::new(controller);
    let mut replay = Replay {
        script: &sc.script,
        torques: Vec::with_capacity(sc.len()),
        diagnostics: Vec::with_capacity(sc.len()),
    };
    while driver.run_tick(&mut replay) == TickOutcome::Ran {
        let i = driver.ticks() as usize;
        driver.end_tick(sc.script.injection_at(i) == Some(Injection::Overrun));
    }
    Ok(HostRun {
        config,
        config_bytes,
        torques: replay.torques,
        diagnostics: replay.diagnostics,
    })
}

/// Checks that the script exercises what its segments claim, on the host run.
pub fn check_expectations(sc: &ProofScript, run: &HostRun) -> Result<()> {
    let compensation_on = run.config.compensation != Default::default();
    let mut problems = Vec::new();
    for seg in &sc.segments {
        let torques = &run.torques[seg.start..seg.end];
        let diags = &run.diagnostics[seg.start..seg.end];
        let e = &seg.expect;
        for fault in &e.faults {
            if !torques
                .iter()
                .any(|t| FaultFlags(t.faults).contains(*fault))
            {
                problems.push(format!(
                    "{}: fault {} never flagged",
                    seg.name,
                    fault.name()
                ));
            }
        }
        for (leg, phases) in &e.phases {
            let seen: Vec<Phase> = torques
                .iter()
                .filter(|t| e.task.is_none_or(|task| t.task == task.code()))
                .filter_map(|t| Phase::from_code(t.phase[*leg as usize]))
                .collect();
            for p in phases {
                if !seen.contains(p) {
                    problems.push(format!(
                        "{}: {} leg never in {}",
                        seg.name,
                        leg.name(),
                        p.name()
                    ));
                }
            }
            if e.ordered {
                let firsts: Vec<usize> = phases
                    .iter()
                    .filter_map(|p| seen.iter().position(|s| s == p))
                    .collect();
                if firsts.windows(2).any(|w| w[0] > w[1]) {
                    problems.push(format!(
                        "{}: {} leg phases not entered in the order {:?}",
                        seg.name,
                        leg.name(),
                        phases.iter().map(|p| p.name()).collect::<Vec<_>>()
                    ));
                }
            }
        }
        if e.compensation && compensation_on {
            let acts = diags.iter().any(|d| {
                (0..exo_frames::JOINTS)
                    .any(|j| d.impedance[j] != 0.0 || d.admittance[j] != 0.0 || d.inertia[j] != 0.0)
            });
            if !acts {
                problems.push(format!(
                    "{}: the profile enables compensation but no compensation torque appears",
                    seg.name
                ));
            }
        }
    }
    if !problems.is_empty() {
        bail!(
            "the script does not exercise what it claims on the host build:\n  {}",
            problems.join("\n  ")
        );
    }
    Ok(())
}
