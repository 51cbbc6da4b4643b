//! Inverse kinematics for the box-pushing start pose.
//!
//! The reference's offline IK (fancy_gym's `calculateOfflineIK`, MIT): damped least
//! squares on the `tcp` body's 6-D Jacobian (regulariser 10⁻⁶), a null-space velocity
//! towards a rest posture plus a joint-limit term (margin 0.1), integrated with an
//! adaptive step (10⁻³, × 0.7 and retry when the error grows, × 1.025 otherwise); the
//! position error is clipped to ±0.1 and the orientation error to ±0.5, `q` to the joint
//! limits; it stops when the error is below 10⁻⁵ or after 1000 iterations.
//!
//! Positions and Jacobians come from MuJoCo's kinematics (`mj_kinematics` + `mj_comPos`,
//! the parts of `mj_forward` they depend on), so the iterates are those of the reference.

use crate::EnvError;
use crate::math::{norm3, quaternion_error};
use crate::sim::Sim;

use super::reward::{Q_MAX, Q_MIN};

/// Stop when `‖pos error‖² + ‖quat − desired‖²` is below this.
const EPS: f64 = 1e-5;
/// Iteration cap of the reference.
const IT_MAX: usize = 1000;
/// Hard cap on evaluations including rejected steps (the reference has none; a rejected
/// step shrinks the step size, so this is never reached in practice).
const EVAL_MAX: usize = 20 * IT_MAX;
const J_REG: f64 = 1e-6;
const TARGET_THETA_NULL: [f64; 7] = [
    3.57795216e-09,
    1.74532920e-01,
    3.30500960e-08,
    -8.72664630e-01,
    -1.14096181e-07,
    1.22173047e00,
    7.85398126e-01,
];
const PGAIN: [f64; 6] = [
    33.9403713446798,
    30.9403713446798,
    33.9403713446798,
    27.69370238555632,
    33.98706171459314,
    30.9185531893281,
];
const PGAIN_NULL: [f64; 7] = [
    5.0 * 7.675519770796831,
    5.0 * 2.676935478437176,
    5.0 * 8.539040163444975,
    5.0 * 1.270446361314313,
    5.0 * 8.87752182480855,
    5.0 * 2.186782233762969,
    5.0 * 4.414432577659688,
];
const PGAIN_LIMIT: f64 = 20.0;
const MARGIN_TO_LIMIT: f64 = 0.1;

/// Outcome of an IK solve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IkSolution {
    /// Joint angles of the arm (rad).
    pub q: [f64; 7],
    /// Accepted iterations.
    pub iterations: usize,
    /// Final error `‖pos error‖² + ‖quat − desired‖²`.
    pub error: f64,
}

fn set_arm(sim: &mut Sim, q: &[f64; 7]) {
    sim.data_mut().qpos_mut()[..7].copy_from_slice(q);
    sim.data_mut().kinematics();
    sim.data_mut().com_pos();
}

/// Solves for arm joints that put body `tcp_body` at `desired_pos` with orientation
/// `desired_quat`, starting from `q0`. The simulation's arm is left at the solution with
/// its kinematics computed (the caller runs `mj_forward`).
pub fn solve(
    sim: &mut Sim,
    tcp_body: usize,
    q0: [f64; 7],
    desired_pos: [f64; 3],
    desired_quat: [f64; 4],
) -> Result<IkSolution, EnvError> {
    let nv = sim.model().nv() as usize;
    let mut q = q0;
    let mut qd_d = [0.0; 7];
    let mut old_err = f64::INFINITY;
    let mut dt = 1e-3;
    let mut i = 0;
    let mut err_norm = f64::INFINITY;
    for _ in 0..EVAL_MAX {
        let q_old = q;
        for k in 0..7 {
            q[k] = (q[k] + dt * qd_d[k]).clamp(Q_MIN[k], Q_MAX[k]);
        }
        set_arm(sim, &q);
        let cur_pos = sim.body_pos(tcp_body);
        let mut cur_quat = sim.body_quat(tcp_body);

        let mut pos_err = [0.0; 3];
        for k in 0..3 {
            pos_err[k] = (desired_pos[k] - cur_pos[k]).clamp(-0.1, 0.1);
        }
        let diff_minus: f64 = (0..4)
            .map(|k| (cur_quat[k] - desired_quat[k]).powi(2))
            .sum();
        let diff_plus: f64 = (0..4)
            .map(|k| (cur_quat[k] + desired_quat[k]).powi(2))
            .sum();
        if diff_minus.sqrt() > diff_plus.sqrt() {
            cur_quat = cur_quat.map(|x| -x);
        }
        let quat_err = quaternion_error(cur_quat, desired_quat).map(|x| x.clamp(-0.5, 0.5));
        let err = [
            pos_err[0],
            pos_err[1],
            pos_err[2],
            quat_err[0],
            quat_err[1],
            quat_err[2],
        ];
        err_norm = norm3(pos_err).powi(2)
            + (0..4)
                .map(|k| (cur_quat[k] - desired_quat[k]).powi(2))
                .sum::<f64>();
        if err_norm > old_err {
            q = q_old;
            dt *= 0.7;
            continue;
        }
        dt *= 1.025;
        if err_norm < EPS || i > IT_MAX {
            break;
        }
        old_err = err_norm;

        // Jacobian of the tcp body, arm columns only: rows 0..3 linear, 3..6 angular.
        let (jacp, jacr) = sim.data().jac_body(true, true, tcp_body);
        let mut jac = [[0.0; 7]; 6];
        for c in 0..7 {
            for r in 0..3 {
                jac[r][c] = jacp[r * nv + c];
                jac[r + 3][c] = jacr[r * nv + c];
            }
        }

        // Null-space velocity towards the rest posture, plus the joint-limit push.
        let mut qd_null = [0.0; 7];
        for k in 0..7 {
            qd_null[k] = PGAIN_NULL[k] * (TARGET_THETA_NULL[k] - q[k]);
            if q[k] > Q_MAX[k] - MARGIN_TO_LIMIT {
                qd_null[k] += PGAIN_LIMIT * (Q_MAX[k] - MARGIN_TO_LIMIT - q[k]);
            }
            if q[k] < Q_MIN[k] + MARGIN_TO_LIMIT {
                qd_null[k] += PGAIN_LIMIT * (Q_MIN[k] + MARGIN_TO_LIMIT - q[k]);
            }
        }

        // (J Jᵀ + reg I) x = pgain ∘ err − J qd_null;  qd_d = Jᵀ x + qd_null.
        let mut a = [[0.0; 6]; 6];
        let mut rhs = [0.0; 6];
        for r in 0..6 {
            for c in 0..6 {
                a[r][c] = (0..7).map(|k| jac[r][k] * jac[c][k]).sum::<f64>();
            }
            a[r][r] += J_REG;
            rhs[r] = PGAIN[r] * err[r] - (0..7).map(|k| jac[r][k] * qd_null[k]).sum::<f64>();
        }
        let x = solve_spd6(a, rhs).ok_or(EnvError::InverseKinematics {
            reason: "the damped normal matrix is not positive definite",
        })?;
        for k in 0..7 {
            qd_d[k] = (0..6).map(|r| jac[r][k] * x[r]).sum::<f64>() + qd_null[k];
        }
        i += 1;
    }
    set_arm(sim, &q);
    Ok(IkSolution {
        q,
        iterations: i,
        error: err_norm,
    })
}

/// Solves the symmetric positive definite 6×6 system `a x = b` by Cholesky
/// factorisation; `None` if `a` is not positive definite.
fn solve_spd6(a: [[f64; 6]; 6], b: [f64; 6]) -> Option<[f64; 6]> {
    let mut l = [[0.0; 6]; 6];
    for i in 0..6 {
        for j in 0..=i {
            let s: f64 = a[i][j] - (0..j).map(|k| l[i][k] * l[j][k]).sum::<f64>();
            if i == j {
                if s <= 0.0 {
                    return None;
                }
                l[i][i] = s.sqrt();
            } else {
                l[i][j] = s / l[j][j];
            }
        }
    }
    let mut y = [0.0; 6];
    for i in 0..6 {
        y[i] = (b[i] - (0..i).map(|k| l[i][k] * y[k]).sum::<f64>()) / l[i][i];
    }
    let mut x = [0.0; 6];
    for i in (0..6).rev() {
        x[i] = (y[i] - (i + 1..6).map(|k| l[k][i] * x[k]).sum::<f64>()) / l[i][i];
    }
    Some(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cholesky_solve_matches_the_product() {
        // a = m mᵀ + I is SPD; check a x = b to rounding.
        let m: [[f64; 6]; 6] =
            std::array::from_fn(|i| std::array::from_fn(|j| ((i * 7 + j * 3) % 5) as f64 - 2.0));
        let a: [[f64; 6]; 6] = std::array::from_fn(|i| {
            std::array::from_fn(|j| {
                (0..6).map(|k| m[i][k] * m[j][k]).sum::<f64>() + if i == j { 1.0 } else { 0.0 }
            })
        });
        let b = [1.0, -2.0, 0.5, 3.0, 0.0, -1.0];
        let x = solve_spd6(a, b).expect("SPD");
        let worst = (0..6)
            .map(|i| ((0..6).map(|j| a[i][j] * x[j]).sum::<f64>() - b[i]).abs())
            .fold(0.0, f64::max);
        assert!(worst < 1e-10, "largest residual {worst}");
        assert!(solve_spd6([[0.0; 6]; 6], b).is_none());
    }
}
