#![doc = include_str!("../README.md")]
//!
//! ## The projection
//!
//! A policy predicts, per state, a Gaussian `N(μ, Σ)`; the policy that sampled the data
//! gives the reference `N(μ_o, Σ_o)`. A projection returns the Gaussian `N(μ̃, Σ̃)` closest
//! to the prediction that satisfies two separate bounds,
//!
//! ```text
//! d_mean(μ̃, μ_o) ≤ ε_μ,      d_cov(Σ̃, Σ_o) ≤ ε_Σ,
//! ```
//!
//! and a backward pass that maps `∂L/∂μ̃, ∂L/∂Σ̃` back to `∂L/∂μ, ∂L/∂Σ`, so a policy can be
//! trained through the projected distribution (Otto et al., "Differentiable Trust Region
//! Layers for Deep Reinforcement Learning", ICLR 2021; used by BBRL-TRPL).
//!
//! **The ½ convention.** The KL mean part is `m = ½ (μ − μ_o)ᵀ Σ_o⁻¹ (μ − μ_o)`, the mean
//! term of the true KL divergence, and `ε_μ` bounds this quantity. The BBRL paper's
//! appendix writes `ω = √((μ_o − μ)ᵀ Σ_o⁻¹ (μ_o − μ) / ε_μ) − 1` without the ½; we follow the
//! true KL (as the reference implementation does), so `ω = √(m / ε_μ) − 1`.
//!
//! Formulas per projection and their backward passes: [`diag`] (diagonal covariances),
//! [`full`] (full covariances as Cholesky factors), [`kl_solver`] (the 1-D dual of the KL
//! covariance projection), [`divergence`] (the divergences themselves, log-density and
//! entropy), [`loss`] (the trust-region regression loss), [`entropy`] (optional entropy
//! control).
//!
//! The slice tier ([`diag::project_cov_diag`], [`full::project_cov_full`], ...) allocates
//! nothing; the batch types ([`DiagProjection`], [`FullProjection`]) validate, parallelise
//! over states with rayon (deterministically: the result never depends on the thread
//! count) and keep what the backward pass needs; with the default feature `burn`,
//! `burn_ops` exposes the same projections as differentiable burn operations whose
//! backward calls these analytic gradients.

// Index loops mirror the matrix formulas they implement (several arrays share one index).
#![allow(clippy::needless_range_loop)]

pub mod config;
pub mod diag;
pub mod divergence;
pub mod entropy;
mod error;
pub mod full;
#[doc(hidden)]
pub mod json;
pub mod kl_solver;
pub mod linalg;
pub mod loss;
pub mod numeric;

#[cfg(feature = "burn")]
pub mod burn_ops;

pub use config::{MeanMetric, ProjectionConfig, ProjectionKind};
pub use diag::{CovStep, DiagProjection, MeanStep, ProjectionStats};
pub use divergence::{
    cov_part_diag, cov_part_full, entropy_diag, entropy_full, log_density_diag, log_density_full,
    mean_part_diag, mean_part_full,
};
pub use entropy::{EntropyControl, EntropySchedule};
pub use error::TrplError;
pub use full::FullProjection;
pub use loss::{
    DivergenceParts, divergence_parts_diag, divergence_parts_full, kl_parts_diag, kl_parts_full,
};
pub use numeric::Real;

/// `docs/trpl.md`, compiled here so that its example is run as a doctest and cannot drift
/// from the API.
#[cfg(doctest)]
#[doc = include_str!("../../../docs/trpl.md")]
pub struct DocsTrplMd;
