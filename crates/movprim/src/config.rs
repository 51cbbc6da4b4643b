//! Serde configuration of the three generators, with documented defaults.
//!
//! Each generator's config nests the shared basis and timing block [`MpCommon`] as
//! `common`. The serialized form is flat: one table per generator whose rows are the
//! shared fields and the generator's own, as the task tables spell them. A row left out
//! takes the default written on it, a misspelt row is an error naming it. [`MpConfig`] is
//! the closed set of generators, tagged by `kind` (`"promp"`, `"dmp"`, `"prodmp"`).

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
        self.common_mut().weight_scale = scale;
        self
    }

    /// The fixed phase duration τ in seconds, `None` when it is the grid's `duration`.
    pub fn tau(&self) -> Option<f64> {
        self.common().tau
    }

    /// The same configuration with another fixed phase duration τ (`None`: the grid's
    /// `duration`; validated by [`build`]).
    ///
    /// [`build`]: MpConfig::build
    pub fn with_tau(mut self, tau: Option<f64>) -> Self {
        self.common_mut().tau = tau;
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
        let c = self.common_mut();
        (c.num_basis, c.num_basis_zero_start, c.num_basis_zero_goal) =
            (learned, zero_start, zero_goal);
        self
    }

    /// The basis and timing settings every generator shares.
    pub fn common(&self) -> &MpCommon {
        match self {
            MpConfig::Promp(c) => &c.common,
            MpConfig::Dmp(c) => &c.common,
            MpConfig::Prodmp(c) => &c.common,
        }
    }

    /// The shared basis and timing settings, to change in place (validated by [`build`]).
    ///
    /// [`build`]: MpConfig::build
    pub fn common_mut(&mut self) -> &mut MpCommon {
        match self {
            MpConfig::Promp(c) => &mut c.common,
            MpConfig::Dmp(c) => &mut c.common,
            MpConfig::Prodmp(c) => &mut c.common,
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

/// The basis and timing settings all three generators share, nested as `common` in
/// [`ProMpConfig`], [`DmpConfig`] and [`ProDmpConfig`]. In TOML and JSON these fields are
/// rows of the generator's own table, next to its specific ones (there is no `common`
/// table). The defaults differ by generator only in `num_basis_zero_start`; see
/// [`MpCommon::promp`], [`MpCommon::dmp`] and [`MpCommon::prodmp`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MpCommon {
    /// Degrees of freedom (joints). Default 1.
    pub num_dof: usize,
    /// Learned basis functions per DoF. Default 5 (the paper).
    pub num_basis: usize,
    /// Basis functions at the start whose weights are fixed to 0. For a ProMP, when > 0
    /// the initial position y₀ is added, so the movement starts near the robot's state.
    /// Default 1 for a ProMP, 0 for a DMP and a ProDMP.
    pub num_basis_zero_start: usize,
    /// Basis functions at the end whose weights are fixed to 0 (for a ProMP the movement
    /// comes to rest at y₀). Default 0.
    pub num_basis_zero_goal: usize,
    /// Width factor b of the RBFs. ProMP: h = b (N − 1)²; DMP: hₖ = b / (cₖ₊₁ − cₖ)²;
    /// ProDMP: the same, on its phase-space RBFs. Default 3 (box pushing uses 2).
    pub basis_bandwidth_factor: f64,
    /// Scale s multiplying every learned (forcing) weight. Default 1.
    pub weight_scale: f64,
    /// Fixed (or initial) phase duration τ in seconds; `None` means `duration`. For a
    /// ProDMP it also sets the spacing `basis_dt / τ` of the pre-computation grid in
    /// scaled time. Default `None`.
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

impl MpCommon {
    /// The defaults of a ProMP: one zero-weight basis function at the start (the movement
    /// starts at y₀), the rest as in [`MpCommon::dmp`].
    pub const fn promp() -> Self {
        Self {
            num_basis_zero_start: 1,
            ..Self::dmp()
        }
    }

    /// The defaults of a DMP: 1 DoF, 5 learned basis functions, none fixed to zero,
    /// bandwidth factor 3, weight scale 1, τ = duration, no delay, nothing of the phase
    /// learned, 2 s at 0.02 s.
    pub const fn dmp() -> Self {
        Self {
            num_dof: 1,
            num_basis: 5,
            num_basis_zero_start: 0,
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

    /// The defaults of a ProDMP: those of a DMP ([`MpCommon::dmp`]).
    pub const fn prodmp() -> Self {
        Self::dmp()
    }
}

/// ProMP: y(t) = y₀ + s Σₖ φₖ(z(t)) wₖ per DoF with the linear phase z. It has no
/// settings of its own beyond the shared block.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(from = "ProMpRows", into = "ProMpRows")]
pub struct ProMpConfig {
    /// Basis and timing (defaults [`MpCommon::promp`]).
    pub common: MpCommon,
}

impl Default for ProMpConfig {
    fn default() -> Self {
        Self {
            common: MpCommon::promp(),
        }
    }
}

/// DMP: ÿ = α(β(g − y) − ẏ) + x Σₖ φₖ(x) wₖ in scaled time, β = α/4, integrated with
/// semi-implicit Euler on the output grid. Per DoF the parameters are [w₁ … wₙ, g].
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(from = "DmpRows", into = "DmpRows")]
pub struct DmpConfig {
    /// Basis and timing (defaults [`MpCommon::dmp`]).
    pub common: MpCommon,
    /// Scale of the goal parameter. Default 1.
    pub goal_scale: f64,
    /// Stiffness α of the transformation system. Default 25.
    pub alpha: f64,
    /// Decay α_z of the phase x = exp(−α_z s). Default 3.
    pub alpha_phase: f64,
}

impl Default for DmpConfig {
    fn default() -> Self {
        Self {
            common: MpCommon::dmp(),
            goal_scale: 1.0,
            alpha: 25.0,
            alpha_phase: 3.0,
        }
    }
}

/// ProDMP: the DMP's closed-form solution with exactly matched initial position and
/// velocity. Per DoF the parameters are [w₁ … wₙ, g] (just [w₁ … wₙ] with `disable_goal`).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(from = "ProDmpRows", into = "ProDmpRows")]
pub struct ProDmpConfig {
    /// Basis and timing (defaults [`MpCommon::prodmp`]).
    pub common: MpCommon,
    /// Scale of the goal parameter. Default 1.
    pub goal_scale: f64,
    /// Stiffness α. Default 10 (fancy_gym's ProDMP; MP_PyTorch's own default is 25).
    pub alpha: f64,
    /// Decay α_z of the phase x = exp(−α_z s). Default 3.
    pub alpha_phase: f64,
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
            common: MpCommon::prodmp(),
            goal_scale: 1.0,
            alpha: 10.0,
            alpha_phase: 3.0,
            basis_dt: 0.01,
            relative_goal: false,
            disable_goal: false,
            auto_scale_basis: false,
        }
    }
}

// The serialized form: one flat table per generator, its rows in this order. Each
// `…Rows` struct is the wire image of its config (`serde(from, into)`); it carries the
// config's name so that serde's messages name the config, and its defaults are the
// config's.

/// Declares the flat wire struct of a generator: the shared rows, with the generator's
/// own rows `$($own: $ty),*` inserted after `weight_scale` and `$($tail: $tty),*`
/// appended after `dt`, and the conversions to and from the nested config.
macro_rules! wire_rows {
    (
        $rows:ident, $config:ident, $name:literal, $expecting:literal,
        own { $($own:ident: $ty:ty),* },
        tail { $($tail:ident: $tty:ty),* }
    ) => {
        #[derive(Clone, Serialize, Deserialize)]
        #[serde(rename = $name, expecting = $expecting, default, deny_unknown_fields)]
        struct $rows {
            num_dof: usize,
            num_basis: usize,
            num_basis_zero_start: usize,
            num_basis_zero_goal: usize,
            basis_bandwidth_factor: f64,
            weight_scale: f64,
            $($own: $ty,)*
            tau: Option<f64>,
            delay: f64,
            learn_tau: bool,
            learn_delay: bool,
            tau_bounds: Option<(f64, f64)>,
            delay_bounds: Option<(f64, f64)>,
            duration: f64,
            dt: f64,
            $($tail: $tty,)*
        }

        impl Default for $rows {
            fn default() -> Self {
                $config::default().into()
            }
        }

        impl From<$config> for $rows {
            fn from(c: $config) -> Self {
                let MpCommon {
                    num_dof,
                    num_basis,
                    num_basis_zero_start,
                    num_basis_zero_goal,
                    basis_bandwidth_factor,
                    weight_scale,
                    tau,
                    delay,
                    learn_tau,
                    learn_delay,
                    tau_bounds,
                    delay_bounds,
                    duration,
                    dt,
                } = c.common;
                Self {
                    num_dof,
                    num_basis,
                    num_basis_zero_start,
                    num_basis_zero_goal,
                    basis_bandwidth_factor,
                    weight_scale,
                    $($own: c.$own,)*
                    tau,
                    delay,
                    learn_tau,
                    learn_delay,
                    tau_bounds,
                    delay_bounds,
                    duration,
                    dt,
                    $($tail: c.$tail,)*
                }
            }
        }

        impl From<$rows> for $config {
            fn from(r: $rows) -> Self {
                Self {
                    common: MpCommon {
                        num_dof: r.num_dof,
                        num_basis: r.num_basis,
                        num_basis_zero_start: r.num_basis_zero_start,
                        num_basis_zero_goal: r.num_basis_zero_goal,
                        basis_bandwidth_factor: r.basis_bandwidth_factor,
                        weight_scale: r.weight_scale,
                        tau: r.tau,
                        delay: r.delay,
                        learn_tau: r.learn_tau,
                        learn_delay: r.learn_delay,
                        tau_bounds: r.tau_bounds,
                        delay_bounds: r.delay_bounds,
                        duration: r.duration,
                        dt: r.dt,
                    },
                    $($own: r.$own,)*
                    $($tail: r.$tail,)*
                }
            }
        }
    };
}

wire_rows!(
    ProMpRows,
    ProMpConfig,
    "ProMpConfig",
    "struct ProMpConfig",
    own {},
    tail {}
);
wire_rows!(
    DmpRows,
    DmpConfig,
    "DmpConfig",
    "struct DmpConfig",
    own {
        goal_scale: f64,
        alpha: f64,
        alpha_phase: f64
    },
    tail {}
);
wire_rows!(
    ProDmpRows,
    ProDmpConfig,
    "ProDmpConfig",
    "struct ProDmpConfig",
    own {
        goal_scale: f64,
        alpha: f64,
        alpha_phase: f64
    },
    tail {
        basis_dt: f64,
        relative_goal: bool,
        disable_goal: bool,
        auto_scale_basis: bool
    }
);
