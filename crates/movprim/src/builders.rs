//! Per-generator builders: validate a configuration and precompute everything that does
//! not depend on the parameters (basis centres and widths, ProDMP integrals, the rows of
//! the default grid when τ and the delay are fixed).

use crate::basis::NormalizedRbf;
use crate::check::{check_bounds, finite, non_negative, positive};
use crate::config::{DmpConfig, MpCommon, MpConfig, ProDmpConfig};
use crate::dmp::Dmp;
use crate::error::MpError;
use crate::prodmp::{self, ProDmp, Tables};
use crate::promp::ProMp;
use crate::shared::{Layout, MAX_BASIS, build_row_cache};

/// The built generator of a primitive.
#[derive(Clone, Debug)]
pub(crate) enum Engine {
    ProMp(ProMp),
    Dmp(Dmp),
    ProDmp(ProDmp),
}

/// The checked settings every generator shares, and the default time grid.
struct Timing {
    total: usize,
    tau: f64,
    delay: f64,
    tau_bounds: (f64, f64),
    delay_bounds: (f64, f64),
    duration: f64,
    dt: f64,
    grid: Vec<f64>,
    /// Neither τ nor the delay is learned: the default-grid rows can be cached.
    fixed: bool,
}

fn timing(c: &MpCommon) -> Result<Timing, MpError> {
    if c.num_dof == 0 {
        return Err(MpError::ZeroCount { name: "num_dof" });
    }
    if c.num_basis == 0 {
        return Err(MpError::ZeroCount { name: "num_basis" });
    }
    let total = c.num_basis + c.num_basis_zero_start + c.num_basis_zero_goal;
    if total > MAX_BASIS {
        return Err(MpError::TooManyBasisFunctions {
            total,
            max: MAX_BASIS,
        });
    }
    positive("basis_bandwidth_factor", c.basis_bandwidth_factor)?;
    finite("weight_scale", c.weight_scale)?;
    let duration = positive("duration", c.duration)?;
    let dt = positive("dt", c.dt)?;
    let steps = (duration / dt).round();
    if steps < 1.0 {
        return Err(MpError::NoTimeSteps { dt, duration });
    }
    let steps = steps as usize;
    let grid: Vec<f64> = (1..=steps)
        .map(|i| duration * i as f64 / steps as f64)
        .collect();
    let tau = positive("tau", c.tau.unwrap_or(duration))?;
    let delay = non_negative("delay", c.delay)?;
    let tau_bounds = c.tau_bounds.unwrap_or((2.0 * dt, duration));
    let delay_bounds = c.delay_bounds.unwrap_or((0.0, duration - 2.0 * dt));
    if c.learn_tau {
        check_bounds("tau_bounds", tau_bounds, 0.0, true)?;
    }
    if c.learn_delay {
        check_bounds("delay_bounds", delay_bounds, 0.0, false)?;
    }
    Ok(Timing {
        total,
        tau,
        delay,
        tau_bounds,
        delay_bounds,
        duration,
        dt,
        grid,
        fixed: !c.learn_tau && !c.learn_delay,
    })
}

/// Validates `config` and builds its generator and parameter layout.
pub(crate) fn build(config: &MpConfig) -> Result<(Layout, Engine), MpError> {
    let c = config.common();
    let t = timing(c)?;
    let (engine, weights_per_dof) = match config {
        MpConfig::Promp(_) => promp(c, &t),
        MpConfig::Dmp(d) => dmp(c, d, &t)?,
        MpConfig::Prodmp(p) => prodmp(c, p, &t)?,
    };
    let layout = Layout {
        num_dof: c.num_dof,
        learn_tau: c.learn_tau,
        learn_delay: c.learn_delay,
        num_phase_params: usize::from(c.learn_tau) + usize::from(c.learn_delay),
        weights_per_dof,
        tau: t.tau,
        delay: t.delay,
        tau_bounds: t.tau_bounds,
        delay_bounds: t.delay_bounds,
        duration: t.duration,
        dt: t.dt,
        grid: t.grid,
    };
    Ok((layout, engine))
}

/// ProMP: `num_basis` weights per DoF.
fn promp(c: &MpCommon, t: &Timing) -> (Engine, usize) {
    let learned = c.num_basis;
    let mut e = ProMp {
        basis: NormalizedRbf::linear(t.total, c.basis_bandwidth_factor),
        first: c.num_basis_zero_start,
        learned,
        weight_scale: c.weight_scale,
        add_init_pos: c.num_basis_zero_start > 0,
        cache: None,
    };
    if t.fixed {
        e.cache = Some(build_row_cache(&e, &t.grid, t.tau, t.delay));
    }
    (Engine::ProMp(e), learned)
}

/// DMP: `num_basis` weights and the goal per DoF.
fn dmp(c: &MpCommon, d: &DmpConfig, t: &Timing) -> Result<(Engine, usize), MpError> {
    finite("goal_scale", d.goal_scale)?;
    positive("alpha", d.alpha)?;
    positive("alpha_phase", d.alpha_phase)?;
    let learned = c.num_basis;
    let mut e = Dmp {
        basis: NormalizedRbf::exponential(t.total, c.basis_bandwidth_factor, d.alpha_phase),
        first: c.num_basis_zero_start,
        learned,
        alpha: d.alpha,
        alpha_phase: d.alpha_phase,
        weight_scale: c.weight_scale,
        goal_scale: d.goal_scale,
        cache: None,
    };
    if t.fixed {
        e.cache = Some(e.build_cache(&t.grid, t.tau, t.delay));
    }
    Ok((Engine::Dmp(e), learned + 1))
}

/// ProDMP: `num_basis` weights per DoF, and the goal unless `disable_goal`.
fn prodmp(c: &MpCommon, p: &ProDmpConfig, t: &Timing) -> Result<(Engine, usize), MpError> {
    finite("goal_scale", p.goal_scale)?;
    let alpha = positive("alpha", p.alpha)?;
    if alpha > prodmp::ALPHA_MAX {
        return Err(MpError::AlphaTooLarge {
            alpha,
            max: prodmp::ALPHA_MAX,
        });
    }
    positive("alpha_phase", p.alpha_phase)?;
    let basis_dt = positive("basis_dt", p.basis_dt)?;
    let learned = c.num_basis;
    let delta = basis_dt / t.tau;
    let points = Tables::points_for(delta);
    let max_points = prodmp::MAX_TABLE_ENTRIES / (learned + 1);
    if points > max_points {
        return Err(MpError::GridTooLarge {
            points,
            max: max_points,
        });
    }
    let basis = NormalizedRbf::exponential(t.total, c.basis_bandwidth_factor, p.alpha_phase);
    let tables = Tables::new(
        &basis,
        c.num_basis_zero_start,
        learned,
        alpha,
        p.alpha_phase,
        delta,
    );
    let auto = if p.auto_scale_basis {
        tables.auto_scale()
    } else {
        vec![1.0; learned + 1]
    };
    let mut col_scale: Vec<f64> = auto[..learned].iter().map(|a| a * c.weight_scale).collect();
    col_scale.push(auto[learned] * p.goal_scale);
    let mut e = ProDmp {
        tables,
        learned,
        alpha,
        col_scale,
        relative_goal: p.relative_goal,
        disable_goal: p.disable_goal,
        cache: None,
    };
    if t.fixed {
        e.cache = Some(build_row_cache(&e, &t.grid, t.tau, t.delay));
    }
    Ok((Engine::ProDmp(e), learned + usize::from(!p.disable_goal)))
}
