//! Inputs the fuzzers found (docs/reliability.md), kept as regression tests.

#[test]
fn issue_11_fuzz_a_torque_of_8e187_is_refused_not_identified_as_1e182() {
    // Seeded mutator, target identify_csv: one torque cell became 7.96E187; the fit "succeeded"
    // with parameters around 1e182 and an infinite residual.
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/fuzz-identify-huge-torque.csv");
    let e = exo_design::identify::identify_csv(&path)
        .expect_err("refused")
        .to_string();
    assert!(e.contains("torque sample 78 is 7.96e187"), "{e}");
}
