//! `exo sim --live [ADDR]` and `--log-profile`: the log options of a run, and what the live
//! view's viewers got at the end.

use anyhow::Context;
use exo_log::live::LiveServer;
use exo_log::{LogOptions, LogProfile};

/// The log options for `--log-profile` and `--live`, and the live server if one was asked.
pub fn log_options(
    profile: &str,
    live: Option<&str>,
) -> anyhow::Result<(LogOptions, Option<LiveServer>)> {
    let profile = LogProfile::parse(profile)
        .with_context(|| format!("--log-profile {profile:?}: choose full or compact"))?;
    let server = match live {
        Some(addr) => {
            let s = LiveServer::bind(addr)
                .with_context(|| format!("--live: cannot listen on {addr}"))?;
            eprintln!(
                "exo sim: live view on ws://{} (Foxglove: Open connection → Foxglove WebSocket)",
                s.local_addr()
            );
            Some(s)
        }
        None => None,
    };
    let tap = server.as_ref().map(LiveServer::tap);
    Ok((LogOptions { profile, tap }, server))
}

/// Closes the live view and says what each viewer received and lost.
pub fn report(server: Option<LiveServer>) {
    let Some(server) = server else { return };
    for v in server.shutdown() {
        eprintln!(
            "exo sim: live viewer {}: {} messages sent, {} dropped (too slow; the log has them all)",
            v.peer, v.sent, v.dropped
        );
    }
}
