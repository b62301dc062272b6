//! Learning: skills from a curriculum, their refinement, and conditions.
//!
//! What it is for: the paper's learning loop on top of the planner.
//!
//! What it must never do: consult the simulator's truth except through
//! executing steps, or keep anything learned between independent runs.

pub mod checkpoint;
pub mod conditions;
pub mod curriculum;
pub mod experiments;
pub mod log;
pub mod memo;
pub mod questions;
pub mod refine;
pub mod report;
pub mod right_by_step;
