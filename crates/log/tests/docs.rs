//! The documentation cannot drift from the schemas: `docs/log-format.md` lists every field of
//! every message with its number, and every path in `docs/foxglove-layout.json` names a real
//! topic, field and array index.

use exo_log::schema;
use std::path::PathBuf;

fn doc(name: &str) -> String {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../docs")
        .join(name);
    std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

fn message_of_topic(topic: &str) -> Option<&'static str> {
    Some(match topic {
        "/sensor" => "SensorFrame",
        "/torque" => "TorqueFrame",
        "/diagnostics" => "DiagnosticsFrame",
        "/truth" => "TruthFrame",
        "/events" => "Event",
        "/input" => "ControllerInput",
        _ => return None,
    })
}

#[test]
fn log_format_documents_every_field() {
    let text = doc("log-format.md");
    for (message, fields) in schema::messages() {
        let heading = format!("`exo.{message}`");
        let start = text
            .find(&format!("— {heading}"))
            .unwrap_or_else(|| panic!("no section for {heading}"));
        let section = &text[start..];
        let section = &section[..section[3..].find("\n### ").map_or(section.len(), |i| i + 3)];
        for f in fields {
            let row = format!("| {} | `{}` |", f.number, f.name);
            assert!(
                section.contains(&row),
                "{heading}: field {} not documented as {row:?}",
                f.name
            );
        }
    }
}

#[test]
fn foxglove_layout_paths_name_real_fields() {
    let v: serde_json::Value = serde_json::from_str(&doc("foxglove-layout.json")).unwrap();
    let configs = v["configById"].as_object().unwrap();
    let messages = schema::messages();
    let mut paths = Vec::new();
    for (id, cfg) in configs {
        if let Some(list) = cfg["paths"].as_array() {
            paths.extend(
                list.iter()
                    .map(|p| p["value"].as_str().unwrap().to_string()),
            );
        }
        if let Some(t) = cfg["topicPath"].as_str() {
            assert!(message_of_topic(t).is_some(), "{id}: unknown topic {t}");
        }
    }
    assert!(paths.len() >= 20);
    for path in paths {
        // "/topic.field[index]"
        let (topic, rest) = path.split_once('.').unwrap();
        let (field, index) = rest
            .trim_end_matches(']')
            .split_once('[')
            .unwrap_or((rest, ""));
        let msg = message_of_topic(topic).unwrap_or_else(|| panic!("{path}: unknown topic"));
        let fields = &messages.iter().find(|(m, _)| *m == msg).unwrap().1;
        let spec = fields
            .iter()
            .find(|f| f.name == field)
            .unwrap_or_else(|| panic!("{path}: no field {field} in {msg}"));
        if !index.is_empty() {
            let i: usize = index.parse().unwrap();
            assert!(spec.repeated && i < spec.len, "{path}: index out of range");
        }
    }
    // Every panel in the layout tree has a config and vice versa.
    fn leaves(v: &serde_json::Value, out: &mut Vec<String>) {
        match v {
            serde_json::Value::String(s) => out.push(s.clone()),
            serde_json::Value::Object(o) => {
                leaves(&o["first"], out);
                leaves(&o["second"], out);
            }
            _ => panic!("bad layout node {v}"),
        }
    }
    let mut ids = Vec::new();
    leaves(&v["layout"], &mut ids);
    ids.sort();
    let mut keys: Vec<String> = configs.keys().cloned().collect();
    keys.sort();
    assert_eq!(ids, keys);
}
