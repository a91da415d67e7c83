//! What "the same seed gives the same log" means, in code (docs/determinism.md says it in
//! words): two logs are the same run when every message of every channel is identical, bit for
//! bit and in order, and the run metadata is identical except the keys that record wall-clock
//! facts ([`WALL_CLOCK_KEYS`]). The bytes of the files are not compared: the writer closes
//! chunks on a wall-clock interval too (so a crash loses little), which moves chunk boundaries
//! from one run to the next without changing a message.

use crate::reader::LogContents;
use exo_frames::IntoBytes;

/// Metadata keys excluded from the comparison because they record when or where a run
/// happened, not what it did. `start_unix_ns`: the wall-clock start of the run.
pub const WALL_CLOCK_KEYS: &[&str] = &["start_unix_ns"];

/// `Ok` if `a` and `b` are the same run, ignoring the metadata keys in `excluded`; otherwise
/// the first difference, named (channel and message index, or metadata key).
pub fn same_run(a: &LogContents, b: &LogContents, excluded: &[&str]) -> Result<(), String> {
    // Bit for bit (a NaN equals the same NaN), concrete types for zerocopy's bounds.
    macro_rules! frames {
        ($name:expr, $a:expr, $b:expr) => {
            if $a.len() != $b.len() {
                return Err(format!(
                    "{}: {} messages against {}",
                    $name,
                    $a.len(),
                    $b.len()
                ));
            }
            if let Some(i) = $a
                .iter()
                .zip(&$b)
                .position(|(x, y)| x.as_bytes() != y.as_bytes())
            {
                return Err(format!("{}: message {i} differs", $name));
            }
        };
    }
    for (name, problem) in [("a", &a.truncated), ("b", &b.truncated)] {
        if let Some(p) = problem {
            return Err(format!("log {name} is incomplete: {p}"));
        }
    }
    frames!("/sensor", a.sensors, b.sensors);
    frames!("/torque", a.torques, b.torques);
    frames!("/diagnostics", a.diagnostics, b.diagnostics);
    frames!("/truth", a.truths, b.truths);
    if a.events.len() != b.events.len() {
        return Err(format!(
            "/events: {} messages against {}",
            a.events.len(),
            b.events.len()
        ));
    }
    if let Some(i) = a.events.iter().zip(&b.events).position(|(x, y)| x != y) {
        return Err(format!("/events: message {i} differs"));
    }
    if a.inputs.len() != b.inputs.len() {
        return Err(format!(
            "/input: {} messages against {}",
            a.inputs.len(),
            b.inputs.len()
        ));
    }
    if let Some(i) = a
        .inputs
        .iter()
        .zip(&b.inputs)
        .position(|(x, y)| format!("{:?}", x.to_record()) != format!("{:?}", y.to_record()))
    {
        return Err(format!("/input: message {i} differs"));
    }
    if a.other_messages != b.other_messages {
        return Err("messages on other channels differ in number".into());
    }
    let pairs = |c: &LogContents| -> Vec<(String, String)> {
        let Some(m) = &c.metadata else {
            return Vec::new();
        };
        let mut v: Vec<(String, String)> = [
            ("scenario", m.scenario.clone()),
            ("assist", m.assist.to_string()),
            ("seed", m.seed.to_string()),
            ("profile_toml", m.profile_toml.clone()),
        ]
        .into_iter()
        .map(|(k, v)| (k.to_owned(), v))
        .chain(m.extra.iter().cloned())
        .chain(
            c.start_unix_ns
                .map(|t| (crate::meta::START_UNIX_NS.to_owned(), t.to_string())),
        )
        .filter(|(k, _)| !excluded.contains(&k.as_str()))
        .collect();
        v.sort();
        v
    };
    let (ma, mb) = (pairs(a), pairs(b));
    if a.metadata.is_some() != b.metadata.is_some() {
        return Err("only one log has run metadata".into());
    }
    let keys: std::collections::BTreeSet<&String> = ma.iter().chain(&mb).map(|(k, _)| k).collect();
    for k in keys {
        let get = |m: &[(String, String)]| m.iter().find(|(x, _)| x == k).map(|(_, v)| v.clone());
        if get(&ma) != get(&mb) {
            return Err(format!(
                "metadata `{k}` differs: {:?} against {:?}",
                get(&ma),
                get(&mb)
            ));
        }
    }
    Ok(())
}
