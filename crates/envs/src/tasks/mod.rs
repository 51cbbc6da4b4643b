//! The task families.

pub mod box_pushing;
pub mod reacher;
