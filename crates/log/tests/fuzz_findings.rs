//! Inputs the fuzzers found (docs/reliability.md), kept as regression tests.

#[test]
fn issue_11_fuzz_a_damaged_string_length_in_a_chunk_header_allocates_nothing_huge() {
    // libFuzzer, target mcap_reader: a 29 KB file whose chunk header's `compression` string
    // claims 3.2 GB; the `mcap` crate reserved it before reading (out-of-memory under
    // libFuzzer's 2 GB limit, an abort on a machine without overcommit). Now the record is
    // refused by its bounds check and the reader reports the damage.
    let bytes = include_bytes!("data/fuzz-mcap-reader-oom-chunk-string.bin");
    let why = match exo_log::read_bytes(bytes) {
        Ok(log) => log.truncated.expect("reported as damaged"),
        Err(e) => e.to_string(),
    };
    assert!(why.contains("a field longer than the record"), "{why}");
}
