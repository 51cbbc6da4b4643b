//! Serde configuration of the three generators, with documented defaults.
//!
//! Every struct uses `#[serde(default, deny_unknown_fields)]`: a field left out takes the
//! default written on it, a misspelt field is an error. [`MpConfig`] is the closed set of
//! generators, tagged by `kind` (`"promp"`, `"dmp"`, `"prodmp"`).

use serde::{Deserialize, Serialize};

/// Default episode duration in seconds (fancy_gym's ProDMP default; box pushing runs 2 s).
pub const DEFAULT_DURATION: f64 = 2.0;
/// Default control time step in seconds (box pushing: 10 MuJoCo steps of 2 ms).
pub const DEFAULT_DT: f64 = 0.02;

/// A movement-primitive configuration: which generator, and its settings.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum MpConfig {
    /// Probabilistic movement primitive (linear phase, normalised RBF). The paper's choice.
    Promp(ProMpConfig),
    /// Dynamic movement primitive, integrated with semi-implicit Euler.
    Dmp(DmpConfig),
    /// Probabilistic dynamic movement primitive: the DMP in closed form.
    Prodmp(ProDmpConfig),
}

impl MpConfig {
    /// Number of degrees of freedom.
    pub fn num_dof(&self) -> usize {
        self.common().num_dof
    }

    /// The factor the learned weights are multiplied by before they shape the trajectory.
    pub fn weight_scale(&self) -> f64 {
        self.common().weight_scale
    }

    /// The same configuration with another weight scale (validated by [`build`]).
    ///
    /// [`build`]: MpConfig::build
    pub fn with_weight_scale(mut self, scale: f64) -> Self {
        match &mut self {
            MpConfig::Promp(c) => c.weight_scale = scale,
            MpConfig::Dmp(c) => c.weight_scale = scale,
            MpConfig::Prodmp(c) => c.weight_scale = scale,
        }
        self
    }

    /// Basis functions per degree of freedom: learned ones, zero-start ones and
    /// zero-goal ones (the tables' `basis_functions`, `zero_basis`, `zero_goal_basis`).
    pub fn basis_counts(&self) -> (usize, usize, usize) {
        let c = self.common();
        (c.num_basis, c.num_basis_zero_start, c.num_basis_zero_goal)
    }

    /// The same configuration with other basis counts (see [`basis_counts`]; validated by
    /// [`build`]).
    ///
    /// [`basis_counts`]: MpConfig::basis_counts
    /// [`build`]: MpConfig::build
    pub fn with_basis_counts(
        mut self,
        learned: usize,
        zero_start: usize,
        zero_goal: usize,
    ) -> Self {
        match &mut self {
            MpConfig::Promp(c) => {
                (c.num_basis, c.num_basis_zero_start, c.num_basis_zero_goal) =
                    (learned, zero_start, zero_goal)
            }
            MpConfig::Dmp(c) => {
                (c.num_basis, c.num_basis_zero_start, c.num_basis_zero_goal) =
                    (learned, zero_start, zero_goal)
            }
            MpConfig::Prodmp(c) => {
                (c.num_basis, c.num_basis_zero_start, c.num_basis_zero_goal) =
                    (learned, zero_start, zero_goal)
            }
        }
        self
    }

    /// The fields every generator shares.
    pub(crate) fn common(&self) -> Common {
        match self {
            MpConfig::Promp(c) => Common {
                num_dof: c.num_dof,
                num_basis: c.num_basis,
                num_basis_zero_start: c.num_basis_zero_start,
                num_basis_zero_goal: c.num_basis_zero_goal,
                basis_bandwidth_factor: c.basis_bandwidth_factor,
                weight_scale: c.weight_scale,
                tau: c.tau,
                delay: c.delay,
                learn_tau: c.learn_tau,
                learn_delay: c.learn_delay,
                tau_bounds: c.tau_bounds,
                delay_bounds: c.delay_bounds,
                duration: c.duration,
                dt: c.dt,
            },
            MpConfig::Dmp(c) => Common {
                num_dof: c.num_dof,
                num_basis: c.num_basis,
                num_basis_zero_start: c.num_basis_zero_start,
                num_basis_zero_goal: c.num_basis_zero_goal,
                basis_bandwidth_factor: c.basis_bandwidth_factor,
                weight_scale: c.weight_scale,
                tau: c.tau,
                delay: c.delay,
                learn_tau: c.learn_tau,
                learn_delay: c.learn_delay,
                tau_bounds: c.tau_bounds,
                delay_bounds: c.delay_bounds,
                duration: c.duration,
                dt: c.dt,
            },
            MpConfig::Prodmp(c) => Common {
                num_dof: c.num_dof,
                num_basis: c.num_basis,
                num_basis_zero_start: c.num_basis_zero_start,
                num_basis_zero_goal: c.num_basis_zero_goal,
                basis_bandwidth_factor: c.basis_bandwidth_factor,
                weight_scale: c.weight_scale,
                tau: c.tau,
                delay: c.delay,
                learn_tau: c.learn_tau,
                learn_delay: c.learn_delay,
                tau_bounds: c.tau_bounds,
                delay_bounds: c.delay_bounds,
                duration: c.duration,
                dt: c.dt,
            },
        }
    }
}

impl From<ProMpConfig> for MpConfig {
    fn from(c: ProMpConfig) -> Self {
        MpConfig::Promp(c)
    }
}

impl From<DmpConfig> for MpConfig {
    fn from(c: DmpConfig) -> Self {
        MpConfig::Dmp(c)
    }
}

impl From<ProDmpConfig> for MpConfig {
    fn from(c: ProDmpConfig) -> Self {
        MpConfig::Prodmp(c)
    }
}

/// The settings all three generators share (internal, for validation and layout).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Common {
    pub num_dof: usize,
    pub num_basis: usize,
    pub num_basis_zero_start: usize,
    pub num_basis_zero_goal: usize,
    pub basis_bandwidth_factor: f64,
    pub weight_scale: f64,
    pub tau: Option<f64>,
    pub delay: f64,
    pub learn_tau: bool,
    pub learn_delay: bool,
    pub tau_bounds: Option<(f64, f64)>,
    pub delay_bounds: Option<(f64, f64)>,
    pub duration: f64,
    pub dt: f64,
}

/// ProMP: y(t) = y₀ + s Σₖ φₖ(z(t)) wₖ per DoF with the linear phase z.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(default, deny_unknown_fields)]
pub struct ProMpConfig {
    /// Degrees of freedom (joints). Default 1.
    pub num_dof: usize,
    /// Learned basis functions per DoF. Default 5 (the paper).
    pub num_basis: usize,
    /// Basis functions at the start whose weights are fixed to 0; when > 0 the initial
    /// position y₀ is added, so the movement starts near the robot's state. Default 1.
    pub num_basis_zero_start: usize,
    /// Basis functions at the end whose weights are fixed to 0 (the movement comes to rest
    /// at y₀). Default 0.
    pub num_basis_zero_goal: usize,
    /// Width factor b of the RBFs: h = b (N − 1)². Default 3 (box pushing uses 2).
    pub basis_bandwidth_factor: f64,
    /// Scale s multiplying every weight. Default 1.
    pub weight_scale: f64,
    /// Fixed (or initial) phase duration τ in seconds; `None` means `duration`. Default `None`.
    pub tau: Option<f64>,
    /// Fixed start delay in seconds. Default 0.
    pub delay: f64,
    /// Learn τ as the first parameter. Default false.
    pub learn_tau: bool,
    /// Learn the delay as the next parameter. Default false.
    pub learn_delay: bool,
    /// Bounds of the learned τ in seconds; `None` means [2 dt, duration]. Default `None`.
    pub tau_bounds: Option<(f64, f64)>,
    /// Bounds of the learned delay in seconds; `None` means [0, duration − 2 dt]. Default `None`.
    pub delay_bounds: Option<(f64, f64)>,
    /// Episode duration in seconds; the default grid is dt, 2 dt, …, duration. Default 2.
    pub duration: f64,
    /// Control time step in seconds. Default 0.02.
    pub dt: f64,
}

impl Default for ProMpConfig {
    fn default() -> Self {
        Self {
            num_dof: 1,
            num_basis: 5,
            num_basis_zero_start: 1,
            num_basis_zero_goal: 0,
            basis_bandwidth_factor: 3.0,
            weight_scale: 1.0,
            tau: None,
            delay: 0.0,
            learn_tau: false,
            learn_delay: false,
            tau_bounds: None,
            delay_bounds: None,
            duration: DEFAULT_DURATION,
            dt: DEFAULT_DT,
        }
    }
}

/// DMP: ÿ = α(β(g − y) − ẏ) + x Σₖ φₖ(x) wₖ in scaled time, β = α/4, integrated with
/// semi-implicit Euler on the output grid. Per DoF the parameters are [w₁ … wₙ, g].
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(default, deny_unknown_fields)]
pub struct DmpConfig {
    /// Degrees of freedom. Default 1.
    pub num_dof: usize,
    /// Learned basis functions per DoF. Default 5.
    pub num_basis: usize,
    /// Zero-weight basis functions at the start. Default 0.
    pub num_basis_zero_start: usize,
    /// Zero-weight basis functions at the end. Default 0.
    pub num_basis_zero_goal: usize,
    /// Width factor b: hₖ = b / (cₖ₊₁ − cₖ)². Default 3.
    pub basis_bandwidth_factor: f64,
    /// Scale of the forcing weights. Default 1.
    pub weight_scale: f64,
    /// Scale of the goal parameter. Default 1.
    pub goal_scale: f64,
    /// Stiffness α of the transformation system. Default 25.
    pub alpha: f64,
    /// Decay α_z of the phase x = exp(−α_z s). Default 3.
    pub alpha_phase: f64,
    /// Fixed (or initial) τ in seconds; `None` means `duration`. Default `None`.
    pub tau: Option<f64>,
    /// Fixed start delay in seconds. Default 0.
    pub delay: f64,
    /// Learn τ as the first parameter. Default false.
    pub learn_tau: bool,
    /// Learn the delay as the next parameter. Default false.
    pub learn_delay: bool,
    /// Bounds of the learned τ; `None` means [2 dt, duration]. Default `None`.
    pub tau_bounds: Option<(f64, f64)>,
    /// Bounds of the learned delay; `None` means [0, duration − 2 dt]. Default `None`.
    pub delay_bounds: Option<(f64, f64)>,
    /// Episode duration in seconds. Default 2.
    pub duration: f64,
    /// Control time step in seconds. Default 0.02.
    pub dt: f64,
}

impl Default for DmpConfig {
    fn default() -> Self {
        Self {
            num_dof: 1,
            num_basis: 5,
            num_basis_zero_start: 0,
            num_basis_zero_goal: 0,
            basis_bandwidth_factor: 3.0,
            weight_scale: 1.0,
            goal_scale: 1.0,
            alpha: 25.0,
            alpha_phase: 3.0,
            tau: None,
            delay: 0.0,
            learn_tau: false,
            learn_delay: false,
            tau_bounds: None,
            delay_bounds: None,
            duration: DEFAULT_DURATION,
            dt: DEFAULT_DT,
        }
    }
}

/// ProDMP: the DMP's closed-form solution with exactly matched initial position and
/// velocity. Per DoF the parameters are [w₁ … wₙ, g] (just [w₁ … wₙ] with `disable_goal`).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(default, deny_unknown_fields)]
pub struct ProDmpConfig {
    /// Degrees of freedom. Default 1.
    pub num_dof: usize,
    /// Learned basis functions per DoF. Default 5.
    pub num_basis: usize,
    /// Zero-weight basis functions at the start. Default 0.
    pub num_basis_zero_start: usize,
    /// Zero-weight basis functions at the end. Default 0.
    pub num_basis_zero_goal: usize,
    /// Width factor b of the phase-space RBFs. Default 3.
    pub basis_bandwidth_factor: f64,
    /// Scale of the forcing weights. Default 1.
    pub weight_scale: f64,
    /// Scale of the goal parameter. Default 1.
    pub goal_scale: f64,
    /// Stiffness α. Default 10 (fancy_gym's ProDMP; MP_PyTorch's own default is 25).
    pub alpha: f64,
    /// Decay α_z of the phase x = exp(−α_z s). Default 3.
    pub alpha_phase: f64,
    /// Fixed (or initial) τ in seconds; `None` means `duration`. It also sets the spacing
    /// `basis_dt / τ` of the pre-computation grid in scaled time. Default `None`.
    pub tau: Option<f64>,
    /// Fixed start delay in seconds. Default 0.
    pub delay: f64,
    /// Learn τ as the first parameter. Default false.
    pub learn_tau: bool,
    /// Learn the delay as the next parameter. Default false.
    pub learn_delay: bool,
    /// Bounds of the learned τ; `None` means [2 dt, duration]. Default `None`.
    pub tau_bounds: Option<(f64, f64)>,
    /// Bounds of the learned delay; `None` means [0, duration − 2 dt]. Default `None`.
    pub delay_bounds: Option<(f64, f64)>,
    /// Episode duration in seconds. Default 2.
    pub duration: f64,
    /// Control time step in seconds. Default 0.02.
    pub dt: f64,
    /// Time step in seconds of the grid the basis integrals are pre-computed on. Default 0.01.
    pub basis_dt: f64,
    /// Interpret the goal relative to the initial position: g ← s_g g + y₀. Default false.
    pub relative_goal: bool,
    /// Drop the goal parameter (it is 0, or y₀ with `relative_goal`). Default false.
    pub disable_goal: bool,
    /// Scale every basis function (and the goal basis) so that its maximum is 1. Default false.
    pub auto_scale_basis: bool,
}

impl Default for ProDmpConfig {
    fn default() -> Self {
        Self {
            num_dof: 1,
            num_basis: 5,
            num_basis_zero_start: 0,
            num_basis_zero_goal: 0,
            basis_bandwidth_factor: 3.0,
            weight_scale: 1.0,
            goal_scale: 1.0,
            alpha: 10.0,
            alpha_phase: 3.0,
            tau: None,
            delay: 0.0,
            learn_tau: false,
            learn_delay: false,
            tau_bounds: None,
            delay_bounds: None,
            duration: DEFAULT_DURATION,
            dt: DEFAULT_DT,
            basis_dt: 0.01,
            relative_goal: false,
            disable_goal: false,
            auto_scale_basis: false,
        }
    }
}
