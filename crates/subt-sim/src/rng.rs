//! The simulator's random numbers: the one generator of the workspace,
//! `subt_core::rng` (`crates/subt-core/src/rng.rs`), re-exported so that `crate::rng::SimRng`
//! paths keep working.

pub use subt_core::rng::*;
