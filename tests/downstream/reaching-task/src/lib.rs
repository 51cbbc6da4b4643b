//! A task written outside the project: a point mass in the plane must reach a goal.
//!
//! The context is the goal `g ∈ [−1, 1]²`. The parameters are the weights of a 2-DoF ProMP
//! from `movprim` (two learned basis functions per axis after a zero-start one), which
//! gives the desired positions and velocities over one second at 50 Hz. A PD controller
//! tracks them, the mass integrates the resulting acceleration (semi-implicit Euler), and
//! the return is `−‖x_T − g‖ − c_u Σ_t ‖u_t‖² dt`: distance to the goal at the end minus a
//! small control cost. It implements `algos::EpisodicBatchEnv`, so `algos`' BBRL-TRPL trains
//! on it unchanged.

use algos::{EnvError, EpisodeJob, EpisodeOutcome, EpisodicBatchEnv};
use movprim::{MovementPrimitive, MpCommon, MpConfig, MpError, ProMpConfig};

/// Degrees of freedom: the two axes of the plane.
const DOF: usize = 2;
/// Control step in seconds.
pub const DT: f64 = 0.02;
/// Episode duration in seconds.
pub const DURATION: f64 = 1.0;
/// Proportional gain of the tracking controller (1/s²).
pub const KP: f64 = 100.0;
/// Derivative gain of the tracking controller (1/s).
pub const KD: f64 = 20.0;
/// Weight of the control cost in the return.
pub const CONTROL_COST: f64 = 1e-4;
/// Distance to the goal (m) under which an episode counts as a success.
pub const SUCCESS_RADIUS: f64 = 0.1;

/// The reaching task; see the crate docs.
pub struct Reaching {
    mp: MovementPrimitive,
    times: Vec<f64>,
}

impl Reaching {
    /// Builds the task and its movement primitive.
    ///
    /// # Errors
    /// The primitive's configuration is rejected by `movprim`.
    pub fn new() -> Result<Self, MpError> {
        let mp = MpConfig::Promp(ProMpConfig {
            common: MpCommon {
                num_dof: DOF,
                num_basis: 2,
                num_basis_zero_start: 1,
                duration: DURATION,
                dt: DT,
                ..MpCommon::promp()
            },
        })
        .build()?;
        let times = mp.default_times().to_vec();
        Ok(Self { mp, times })
    }

    /// The goal of a seed, uniform in `[−1, 1]²` (a SplitMix64 hash of the seed).
    pub fn goal(seed: u64) -> [f64; 2] {
        let mut z = seed;
        let mut next = || {
            z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut x = z;
            x = (x ^ (x >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            x = (x ^ (x >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            x ^= x >> 31;
            (x >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        [next(), next()]
    }

    fn episode(&self, job: &EpisodeJob) -> Result<EpisodeOutcome, EnvError> {
        let t = self.times.len();
        let (mut des_pos, mut des_vel) = (vec![0.0; t * DOF], vec![0.0; t * DOF]);
        self.mp.trajectory_into(
            &job.params,
            0.0,
            &[0.0; DOF],
            &[0.0; DOF],
            &self.times,
            &mut des_pos,
            &mut des_vel,
        )?;
        let (mut x, mut v) = ([0.0; DOF], [0.0; DOF]);
        let mut effort = 0.0;
        for k in 0..t {
            for i in 0..DOF {
                let u = KP * (des_pos[k * DOF + i] - x[i]) + KD * (des_vel[k * DOF + i] - v[i]);
                effort += u * u * DT;
                v[i] += u * DT;
                x[i] += v[i] * DT;
            }
        }
        let g = [job.context[0], job.context[1]];
        let dist = ((x[0] - g[0]).powi(2) + (x[1] - g[1]).powi(2)).sqrt();
        let ret = -dist - CONTROL_COST * effort;
        if !ret.is_finite() {
            return Err(EnvError::NonFinite {
                what: "return",
                index: 0,
            });
        }
        Ok(EpisodeOutcome {
            ret,
            success: dist < SUCCESS_RADIUS,
            steps: t,
            metrics: vec![("final_distance", dist)],
            ..EpisodeOutcome::default()
        })
    }
}

impl EpisodicBatchEnv for Reaching {
    fn name(&self) -> &str {
        "point_mass_reaching"
    }
    fn context_dim(&self) -> usize {
        DOF
    }
    fn num_params(&self) -> usize {
        self.mp.num_params()
    }
    fn episode_steps(&self) -> usize {
        self.times.len()
    }
    fn sample_contexts(&self, seeds: &[u64]) -> Result<Vec<Vec<f64>>, EnvError> {
        Ok(seeds.iter().map(|&s| Self::goal(s).to_vec()).collect())
    }
    fn run_episodes(&self, jobs: &[EpisodeJob]) -> Result<Vec<EpisodeOutcome>, EnvError> {
        jobs.iter().map(|j| self.episode(j)).collect()
    }
}
