//! Which projection to run and with which bounds.

use serde::{Deserialize, Serialize};

use crate::TrplError;

/// The divergence a projection enforces. Mean and covariance are bounded separately
/// ("decomposed" bounds); each kind fixes both metrics.
///
/// | kind        | mean part `m`                          | covariance part                          |
/// |-------------|----------------------------------------|------------------------------------------|
/// | `Kl`        | ½ (μ − μ_o)ᵀ Σ_o⁻¹ (μ − μ_o)           | ½ (tr(Σ_o⁻¹Σ) − d + log\|Σ_o\| − log\|Σ\|) |
/// | `W2`        | ‖μ − μ_o‖²                             | tr(Σ_o + Σ − 2 S_o S) = ‖S − S_o‖²_F     |
/// | `W2Prec`    | (μ − μ_o)ᵀ Σ_o⁻¹ (μ − μ_o)             | ‖S_o⁻¹ S − I‖²_F                          |
/// | `Frobenius` | ‖μ − μ_o‖²                             | ‖Σ − Σ_o‖²_F                             |
///
/// `S` is the symmetric square root of `Σ`. Serialised as `"kl"`, `"w2"`, `"w2_prec"`,
/// `"frob"`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum ProjectionKind {
    /// Kullback–Leibler projection (the one BBRL-TRPL uses).
    #[serde(rename = "kl")]
    Kl,
    /// Wasserstein-2 projection with Euclidean mean part.
    #[serde(rename = "w2")]
    W2,
    /// Precision-scaled Wasserstein-2 projection (Mahalanobis mean part).
    #[serde(rename = "w2_prec")]
    W2Prec,
    /// Frobenius projection of the covariance, Euclidean mean part.
    #[serde(rename = "frob")]
    Frobenius,
}

/// How the mean part of a divergence measures `δ = μ − μ_o`: `m = c · δᵀ P δ`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MeanMetric {
    /// `c = ½`, `P = Σ_o⁻¹` (the KL mean part).
    HalfMahalanobis,
    /// `c = 1`, `P = Σ_o⁻¹`.
    Mahalanobis,
    /// `c = 1`, `P = I`.
    Euclidean,
}

impl MeanMetric {
    /// The factor `c` in `m = c · δᵀ P δ`.
    pub fn factor(self) -> f64 {
        match self {
            MeanMetric::HalfMahalanobis => 0.5,
            MeanMetric::Mahalanobis | MeanMetric::Euclidean => 1.0,
        }
    }

    /// Whether `P = Σ_o⁻¹` (otherwise `P = I`).
    pub fn uses_precision(self) -> bool {
        !matches!(self, MeanMetric::Euclidean)
    }
}

impl ProjectionKind {
    /// All kinds, for sweeps in tests and benches.
    pub const ALL: [ProjectionKind; 4] = [
        ProjectionKind::Kl,
        ProjectionKind::W2,
        ProjectionKind::W2Prec,
        ProjectionKind::Frobenius,
    ];

    /// The metric of this kind's mean part.
    pub fn mean_metric(self) -> MeanMetric {
        match self {
            ProjectionKind::Kl => MeanMetric::HalfMahalanobis,
            ProjectionKind::W2Prec => MeanMetric::Mahalanobis,
            ProjectionKind::W2 | ProjectionKind::Frobenius => MeanMetric::Euclidean,
        }
    }

    /// The serialised name (`"kl"`, `"w2"`, `"w2_prec"`, `"frob"`).
    pub fn name(self) -> &'static str {
        match self {
            ProjectionKind::Kl => "kl",
            ProjectionKind::W2 => "w2",
            ProjectionKind::W2Prec => "w2_prec",
            ProjectionKind::Frobenius => "frob",
        }
    }
}

/// A projection and its two bounds.
///
/// `eps_mean` bounds the mean part and `eps_cov` the covariance part of the divergence of
/// [`ProjectionKind`] (for KL the mean part carries the factor ½, see the crate docs).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProjectionConfig {
    /// Which divergence to bound.
    pub kind: ProjectionKind,
    /// Bound ε_μ on the mean part (e.g. 0.005 for box pushing).
    pub eps_mean: f64,
    /// Bound ε_Σ on the covariance part (e.g. 0.0005 for box pushing).
    pub eps_cov: f64,
}

impl ProjectionConfig {
    /// A configuration with the given kind and bounds.
    pub fn new(kind: ProjectionKind, eps_mean: f64, eps_cov: f64) -> Self {
        Self {
            kind,
            eps_mean,
            eps_cov,
        }
    }

    /// Checks that both bounds are positive and finite.
    ///
    /// # Errors
    /// [`TrplError::InvalidBound`] naming the bad bound.
    pub fn validate(&self) -> Result<(), TrplError> {
        for (name, value) in [("eps_mean", self.eps_mean), ("eps_cov", self.eps_cov)] {
            if !(value > 0.0 && value.is_finite()) {
                return Err(TrplError::InvalidBound { name, value });
            }
        }
        Ok(())
    }
}
