//! The episodic settings shared by the task side (`EpisodicTask`, in `env`) and the
//! black-box wrapper (`BlackBox`, in `blackbox`): which primitive, which controller gains,
//! which time grid and desired velocities. Data only: both sides read it, it reads neither.

use movprim::MpConfig;
use serde::{Deserialize, Serialize};

/// Which times the desired trajectory is evaluated at.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TimeGrid {
    /// `dt, 2dt, …, T·dt`: control step i tracks the point at (i+1)·dt (fancy_gym 0.3.0,
    /// checked against its recorded black-box episodes; the default for every task).
    #[default]
    FromDt,
    /// `linspace(0, duration, T)`: step 0 tracks t = 0 (the paper-era wrapper of hopper
    /// jump and beer pong).
    Linspace,
}

/// Which desired velocities the controller tracks.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DesiredVelocity {
    /// Forward differences of the desired positions, the last one repeated (the reference).
    #[default]
    ForwardDifference,
    /// The primitive's analytic time derivative.
    Analytic,
}

/// The black-box settings of a task: trajectory generator, controller gains, grid.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BlackBoxConfig {
    /// The movement primitive (its `duration` and `dt` must be the task's).
    pub mp: MpConfig,
    /// PD gains of the tracking controller, one per controlled joint.
    pub gains: PdGains,
    /// The time grid of the desired trajectory.
    #[serde(default)]
    pub time_grid: TimeGrid,
    /// The desired velocities the controller tracks.
    #[serde(default)]
    pub desired_velocity: DesiredVelocity,
}

impl BlackBoxConfig {
    /// The paper's ProMP of reacher, hopper jump and Meta-World: per degree of freedom
    /// 5 learned basis functions plus 1 zero-start one, bandwidth factor 3, weight
    /// scale 1 (`mp.with_weight_scale` changes it), over `num_steps` control steps of
    /// `dt` seconds; the reference's `dt, 2dt, …` grid and forward-difference desired
    /// velocities.
    pub fn zero_start_promp(num_dof: usize, num_steps: usize, dt: f64, gains: PdGains) -> Self {
        Self {
            mp: MpConfig::Promp(movprim::ProMpConfig {
                common: movprim::MpCommon {
                    num_dof,
                    num_basis: 5,
                    num_basis_zero_start: 1,
                    num_basis_zero_goal: 0,
                    basis_bandwidth_factor: 3.0,
                    weight_scale: 1.0,
                    duration: num_steps as f64 * dt,
                    dt,
                    ..movprim::MpCommon::promp()
                },
            }),
            gains,
            time_grid: TimeGrid::FromDt,
            desired_velocity: DesiredVelocity::ForwardDifference,
        }
    }
}

/// Gains of the PD tracking controller, one per degree of freedom.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PdGains {
    /// Proportional gains (action units per rad).
    pub p: Vec<f64>,
    /// Derivative gains (action units per rad/s).
    pub d: Vec<f64>,
}

impl PdGains {
    /// The same gains for every degree of freedom.
    pub fn uniform(dof: usize, p: f64, d: f64) -> Self {
        Self {
            p: vec![p; dof],
            d: vec![d; dof],
        }
    }
}
