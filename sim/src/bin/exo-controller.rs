//! The host controller process (work in progress).
fn main() {}
