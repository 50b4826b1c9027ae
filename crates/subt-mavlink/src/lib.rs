//! # subt-mavlink
//!
//! The MAVLink adapter of `subt fly`: a thin layer around the onboard core
//! (`crates/subt-onboard`, which drives `Navigator::step`). It owns the link, the frames
//! (NED/FRD <-> FLU, [`frames`], the only place they are converted), the hand-shake with
//! PX4/ArduCopter, heartbeats, status texts and message signing.
#![deny(missing_docs)]

pub mod autopilot_sim;
pub mod codec;
pub mod fc_messages;
pub mod flight;
pub mod frames;
pub mod link;
pub mod lockstep;
pub mod settings;

pub use flight::{fly, FlyOptions, FlySummary};
pub use settings::{Autopilot, MavlinkSettings};
