//! Shared inputs for the exo benchmarks (see `benches/`).
