//! The parameter paths against the profile format itself: serde's serialisation of the
//! configuration is the oracle for which fields exist and what they are called, so a field
//! added to a section but not to the path tables (or named differently) fails here.

use exo_control::Config;
use exo_control::config::params::{self, PathError};
use exo_control::frames::ParamValue;

/// Every value of a TOML tree, with its parameter path.
fn leaves(prefix: &str, value: &toml::Value, out: &mut Vec<(String, toml::Value)>) {
    match value {
        toml::Value::Table(t) => {
            for (k, v) in t {
                let path = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                leaves(&path, v, out);
            }
        }
        toml::Value::Array(a) => {
            for (i, v) in a.iter().enumerate() {
                leaves(&format!("{prefix}[{i}]"), v, out);
            }
        }
        v => out.push((prefix.to_owned(), v.clone())),
    }
}

fn profile_leaves(config: &Config) -> Vec<(String, toml::Value)> {
    let text = exo_profile::to_toml_string(config);
    let tree: toml::Value = toml::from_str(&text).expect("our own profile parses");
    let mut out = Vec::new();
    leaves("", &tree, &mut out);
    out
}

#[test]
fn every_profile_value_is_reachable_by_its_path_and_reads_the_same() {
    let config = Config::default();
    let all = profile_leaves(&config);
    assert!(all.len() > 300, "the profile has {} values", all.len());
    for (path, value) in &all {
        let got = params::get(&config, path);
        match value {
            toml::Value::Float(x) => {
                assert_eq!(got, Ok(ParamValue::F32(*x as f32)), "{path}")
            }
            toml::Value::Integer(n) => assert_eq!(got, Ok(ParamValue::U32(*n as u32)), "{path}"),
            toml::Value::Boolean(b) => assert_eq!(got, Ok(ParamValue::Bool(*b)), "{path}"),
            // Enumerations are written as their names: choices, not parameters.
            toml::Value::String(_) => assert_eq!(got, Err(PathError::NotAParameter), "{path}"),
            other => panic!("{path}: unexpected {other:?}"),
        }
    }
}

#[test]
fn writing_a_path_changes_exactly_that_profile_value() {
    let base = Config::default();
    let before = profile_leaves(&base);
    // A sample across every section: each tenth value, and the issue's own example.
    let sample = before
        .iter()
        .enumerate()
        .filter(|(i, (p, v))| {
            (i % 10 == 0 || p == "compensation.left_knee.inertia.gain") && !v.is_str()
        })
        .map(|(_, pv)| pv.clone());
    for (path, value) in sample {
        let mut c = base;
        let new = match value {
            toml::Value::Float(x) => ParamValue::F32(x as f32 + 0.5),
            toml::Value::Integer(n) => ParamValue::U32(n as u32 + 1),
            toml::Value::Boolean(b) => ParamValue::Bool(!b),
            _ => unreachable!("strings filtered out"),
        };
        params::set(&mut c, &path, new).expect(&path);
        let after = profile_leaves(&c);
        let changed: Vec<&str> = before
            .iter()
            .zip(&after)
            .filter(|(a, b)| a != b)
            .map(|(a, _)| a.0.as_str())
            .collect();
        assert_eq!(changed, [path.as_str()], "setting {path}");
    }
}

#[test]
fn overrides_apply_all_or_nothing_and_name_the_field() {
    let base = Config::default();
    let ok = [exo_profile::parse_override("walk.hip_assist = 12").expect("syntax")];
    let c = exo_profile::with_overrides(&base, &ok).expect("valid");
    assert_eq!(c.walk.hip_assist, 12.0);

    let e = exo_profile::parse_override("walk.hip_assist").unwrap_err();
    assert!(e.to_string().contains("PATH=VALUE"), "{e}");
    let e = exo_profile::parse_override("walk.hip_assist=lots").unwrap_err();
    assert!(
        e.to_string().starts_with("walk.hip_assist = \"lots\""),
        "{e}"
    );

    let typo = [exo_profile::parse_override("walk.hip_asist=12").expect("syntax")];
    let e = exo_profile::with_overrides(&base, &typo).unwrap_err();
    assert_eq!(e.to_string(), "walk.hip_asist: no such field");

    // A value the rules refuse is named by the validator with its field and range.
    let unsafe_limit = [
        exo_profile::parse_override("walk.hip_assist=10").expect("syntax"),
        exo_profile::parse_override("safety.torque_limit[1]=1e30").expect("syntax"),
    ];
    let e = exo_profile::with_overrides(&base, &unsafe_limit).unwrap_err();
    let text = e.to_string();
    assert!(text.contains("safety.torque_limit[1] = 1e30 N m"), "{text}");
}
