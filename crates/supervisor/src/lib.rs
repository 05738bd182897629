//! # horizon-supervisor — the service set's processes and their policies
//!
//! A [`Supervisor`] starts one process per [`ServiceSpec`], watches them and
//! applies each one's [`Policy`]: a service that dies is restarted after a
//! backoff ([`Restart::OnFailure`], [`Restart::Always`]) within a budget of
//! restarts per window, or left down ([`Restart::Never`], budget spent);
//! the failure of a [`Policy::critical`] service is a protective stop of
//! the whole set, which the caller carries out. Every decision is an
//! [`Event`] the caller reports.
//!
//! The split follows what a real arm needs: the controller and the drive
//! (plant) must stay up and are critical; the planner and the obstacle
//! source may come and go, and restart on failure by default
//! ([`Policy::default_for`]).
//!
//! The supervisor never blocks: [`Supervisor::poll`] reaps exits, starts the
//! restarts that are due and returns at once, so the caller's own loop
//! (progress, fault injection) keeps its pace.
#![warn(missing_docs)]

mod event;
pub mod fault;
mod policy;
mod spec;
mod supervisor;

pub use event::Event;
pub use fault::{Fault, FaultKind};
pub use policy::{Backoff, Budget, Policy, PolicyKeys, Restart};
pub use spec::ServiceSpec;
pub use supervisor::{ServiceState, StartError, Supervisor};
