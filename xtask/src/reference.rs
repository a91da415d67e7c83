//! The host reference: the same exo-control, built for the host, on the same frames.

use crate::overrun::OverrunSupervisor;
use crate::scenario::{Scenario, TickEvent};
use anyhow::{Context, Result, bail};
use exo_control::{Config, Controller};
use exo_frames::{DiagnosticsFrame, FaultFlags, Phase, TorqueFrame};
use std::path::Path;

/// What the host computed.
#[derive(Debug)]
pub struct HostRun {
    /// The configuration, read from the profile exactly as the firmware build read it.
    pub config: Config,
    /// Its postcard encoding (the firmware reports its decoded copy re-encoded).
    pub config_bytes: Vec<u8>,
    /// One torque frame per scenario frame, after the firmware's overrun rules.
    pub torques: Vec<TorqueFrame>,
    /// One diagnostics frame per scenario frame.
    pub diagnostics: Vec<DiagnosticsFrame>,
}

/// Runs the controller over the scenario as the firmware does: `stale_tick` where the frame is
/// lost, `step` otherwise, and the overrun rules with an overrun at each overrun event (the
/// firmware burns 1.5 ms in that tick).
pub fn run(profile: &Path, sc: &Scenario) -> Result<HostRun> {
    let config = exo_profile::load(profile)?;
    let config_bytes = postcard::to_allocvec(&config).context("encoding the config")?;
    let mut controller = Controller::new(&config)
        .map_err(|e| anyhow::anyhow!("profile {} rejected: {e:?}", profile.display()))?;
    let mut supervisor = OverrunSupervisor::new();
    let mut torques = Vec::with_capacity(sc.frames.len());
    let mut diagnostics = Vec::with_capacity(sc.frames.len());
    for (i, frame) in sc.frames.iter().enumerate() {
        let event = sc.event_at(i);
        let mut t = if event == Some(TickEvent::Missing) {
            controller.stale_tick()
        } else {
            controller.step(frame)
        };
        supervisor.apply(&mut t);
        torques.push(t);
        diagnostics.push(*controller.diagnostics());
        supervisor.end_tick(event == Some(TickEvent::Overrun));
    }
    Ok(HostRun {
        config,
        config_bytes,
        torques,
        diagnostics,
    })
}

/// Checks that the scenario exercises what its segments claim, on the host run.
pub fn check_expectations(sc: &Scenario, run: &HostRun) -> Result<()> {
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
            "the scenario does not exercise what it claims on the host build:\n  {}",
            problems.join("\n  ")
        );
    }
    Ok(())
}
