//! The exo host simulator (work in progress).
