//! Movement primitives: ProMP, DMP and ProDMP trajectory generators.
//!
//! A primitive turns a parameter vector (learned τ and delay when enabled, then weights
//! DoF-major) plus an initial state and a time grid into desired positions and velocities.
//! The API is stateless and batched: build a [`MovementPrimitive`] once from an
//! [`MpConfig`], then call [`MovementPrimitive::trajectories_into`] for many parameter
//! vectors at once, without allocation.
//!
//! ```
//! use movprim::{MpConfig, ProMpConfig};
//!
//! // Box pushing: 7 joints, 5 learned + 1 zero-start basis, bandwidth 2, 2 s at 50 Hz.
//! let mp = MpConfig::Promp(ProMpConfig {
//!     num_dof: 7,
//!     basis_bandwidth_factor: 2.0,
//!     ..ProMpConfig::default()
//! })
//! .build()?;
//! assert_eq!(mp.num_params(), 35);
//!
//! let batch = 4;
//! let params = vec![0.1; batch * mp.num_params()];
//! let (init_pos, init_vel) = (vec![0.0; batch * 7], vec![0.0; batch * 7]);
//! let times = mp.default_times().to_vec();
//! let mut pos = vec![0.0; batch * times.len() * 7];
//! let mut vel = vec![0.0; batch * times.len() * 7];
//! mp.trajectories_into(&params, 0.0, &init_pos, &init_vel, &times, &mut pos, &mut vel)?;
//! # Ok::<(), movprim::MpError>(())
//! ```
//!
//! Layers, bottom up: [`phase`] (linear and exponential phase), [`basis`] (normalised RBFs
//! with zero-start/zero-goal padding), then the generators (ProMP, DMP, ProDMP; see
//! [`primitive`] for the parameter layout and shapes), and [`distribution`] for the
//! Gaussian trajectory distribution of ProMP/ProDMP. [`ndp_dmp`] holds the DMP in the
//! formulation of Neural Dynamic Policies ([`NdpDmp`]), a separate type because its phase,
//! forcing and integrator differ from the standard DMP's.

pub mod basis;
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

pub use config::{DmpConfig, MpConfig, ProDmpConfig, ProMpConfig};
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
