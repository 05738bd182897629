//! # horizon-tests — the workspace's end-to-end tests
//!
//! This package holds the tests that no single crate owns, in `tests/tests/`:
//! `run.rs` and `gravity.rs` start `horizon run` (four real processes over
//! real iceoryx2) and judge its `--json` report; `scenarios.rs` solves every
//! shipped scenario by every method in process, through `horizon_ocp`. What
//! the process tests share (finding the `horizon` binary of this profile,
//! running an experiment and checking that nothing is left behind, the
//! checks every report must pass) is `tests/tests/common/mod.rs`.
//!
//! The library itself is empty: it exists so that the package has a target
//! for `cargo test -p horizon-tests` to build the tests beside.
#![warn(missing_docs)]
