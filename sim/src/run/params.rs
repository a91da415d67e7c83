//! The simulator's end of run-time parameter changes: it sends each set the schedule asks for
//! to the controller ahead of the tick's sensor frame, and turns each answer into the audit
//! event of the log (requested and applied tick, paths, old and new values, source, or the
//! refusal's reason; docs/control/parameters.md).
//!
//! The old values come from a mirror of the controller's configuration, which takes every
//! change the controller reports applied; the controller validates, so the mirror only follows.

use super::link::ControllerLink;
use super::schedule::ParamSet;
use crate::transport::ParamReply;
use anyhow::Result;
use exo_control::Config;
use exo_control::config::params;
use exo_frames::ParamValue;
use exo_log::{ChangedField, Event, ParameterChange};

/// A value as the log's audit records it: switches as 0/1, exact for every f32 and count.
pub fn as_f64(v: ParamValue) -> f64 {
    match v {
        ParamValue::F32(x) => f64::from(x),
        ParamValue::U32(n) => f64::from(n),
        ParamValue::Bool(b) => f64::from(u8::from(b)),
    }
}

/// A set sent and not yet answered.
#[derive(Clone, Debug)]
struct Pending {
    request: u64,
    tick: u64,
    set: ParamSet,
    old: Vec<f64>,
}

/// Parameter sets in flight and the controller's configuration as changed so far.
#[derive(Clone, Debug)]
pub struct ParamAudit {
    mirror: Config,
    pending: Vec<Pending>,
    next_request: u64,
    /// Changes applied.
    pub applied: u64,
    /// Changes refused.
    pub refused: u64,
}

impl ParamAudit {
    /// Starts from the configuration the controller runs with.
    pub fn new(config: &Config) -> Self {
        Self {
            mirror: *config,
            pending: Vec::new(),
            next_request: 1,
            applied: 0,
            refused: 0,
        }
    }

    /// Sends `set` at tick `tick`. A set the link cannot carry (a path too long for it, too
    /// many entries) is refused here, and its audit event returned.
    pub fn send(
        &mut self,
        tick: u64,
        set: ParamSet,
        link: &mut dyn ControllerLink,
    ) -> Result<Option<Event>> {
        let old = set
            .entries
            .iter()
            .map(|(p, _)| params::get(&self.mirror, p).map_or(f64::NAN, as_f64))
            .collect();
        let request = self.next_request;
        self.next_request += 1;
        let pending = Pending {
            request,
            tick,
            set,
            old,
        };
        let entries: Vec<(&str, ParamValue)> = pending
            .set
            .entries
            .iter()
            .map(|(p, v)| (p.as_str(), *v))
            .collect();
        let mut bytes = vec![0u8; crate::transport::PARAM_SET_BYTES];
        match exo_link::params::encode(&entries, &mut bytes) {
            Ok(n) => {
                link.send_params(request, pending.set.interlock, &bytes[..n])?;
                self.pending.push(pending);
                Ok(None)
            }
            Err(e) => {
                self.refused += 1;
                Ok(Some(event(&pending, None, Some(e.to_string()))))
            }
        }
    }

    /// The audit event of an answer (an answer to no request of ours is reported as such).
    pub fn answer(&mut self, reply: &ParamReply, tick: u64) -> Event {
        let Some(i) = self.pending.iter().position(|p| p.request == reply.request) else {
            return Event::Message {
                tick,
                text: format!(
                    "parameter reply to unknown request {} (status {})",
                    reply.request, reply.status
                ),
            };
        };
        let p = self.pending.swap_remove(i);
        match reply.reason() {
            None => {
                self.applied += 1;
                for (path, v) in &p.set.entries {
                    // Applied by the controller, so it fits; the mirror follows.
                    let _ = params::set(&mut self.mirror, path, *v);
                }
                event(&p, Some(reply.applied_tick), None)
            }
            Some(why) => {
                self.refused += 1;
                event(&p, None, Some(why))
            }
        }
    }

    /// Sets never answered (the run ended or the controller died first), as refused events.
    pub fn unanswered(&mut self) -> Vec<Event> {
        let left = std::mem::take(&mut self.pending);
        self.refused += left.len() as u64;
        left.iter()
            .map(|p| {
                event(
                    p,
                    None,
                    Some("no answer from the controller before the run ended".into()),
                )
            })
            .collect()
    }
}

fn event(p: &Pending, applied_tick: Option<u64>, refused: Option<String>) -> Event {
    Event::ParameterChange(ParameterChange {
        requested_tick: p.tick,
        applied_tick,
        source: p.set.source.to_string(),
        interlock: p.set.interlock.name().to_string(),
        fields: p
            .set
            .entries
            .iter()
            .zip(&p.old)
            .map(|((path, v), old)| ChangedField {
                path: path.clone(),
                old: *old,
                new: as_f64(*v),
            })
            .collect(),
        refused,
    })
}
