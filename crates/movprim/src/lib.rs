#![doc = include_str!("../README.md")]
//!
//! ## Layout
//!
//! The parameter vector of a primitive holds the learned τ and delay when enabled, then the
//! weights DoF-major. Layers, bottom up: [`phase`] (linear and exponential phase), [`basis`] (normalised RBFs
//! with zero-start/zero-goal padding), then the generators (ProMP, DMP, ProDMP; see
//! [`primitive`] for the parameter layout and shapes), and [`distribution`] for the
//! Gaussian trajectory distribution of ProMP/ProDMP. [`ndp_dmp`] holds the DMP in the
//! formulation of Neural Dynamic Policies ([`NdpDmp`]), a separate type because its phase,
//! forcing and integrator differ from the standard DMP's.
//!
//! Inside, [`primitive`] is the front door ([`MpConfig::build`], [`MovementPrimitive`]); the
//! private modules beneath it are the per-generator builders (validation and
//! precomputation), the generators themselves, the batch engine (the SIMD-lane evaluation
//! of a batch), and two leaves that import none of their users: the shared limits, row
//! interface and parameter layout, and the input checks. No two modules import each other.

pub mod basis;
mod batch;
mod builders;
mod check;
pub mod config;
pub mod distribution;
mod dmp;
mod error;
mod kernel;
pub mod ndp_dmp;
pub mod phase;
pub mod primitive;
mod prodmp;
mod promp;
mod shared;

pub use config::{DmpConfig, MpCommon, MpConfig, ProDmpConfig, ProMpConfig};
pub use distribution::TrajectoryDistribution;
pub use error::MpError;
pub use ndp_dmp::{NdpDmp, NdpDmpConfig};
pub use primitive::{MAX_BASIS, MovementPrimitive, Trajectory};

#[cfg(test)]
mod tests {
    use super::*;

    /// The hot-path type must be shareable across rollout threads.
    #[test]
    fn primitive_is_send_and_sync() {
        fn assert_send_sync<T: Send + Sync>() {}
        assert_send_sync::<MovementPrimitive>();
    }
}
