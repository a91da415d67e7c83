//! Helpers shared by the closed-loop integration tests in `tests/tests/`.
