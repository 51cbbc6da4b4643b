//! The shared reward helpers of the Meta-World "v2" dense rewards, as pure functions.
//!
//! - [`tolerance`]: 1 inside `[lo, hi]`; outside, a sigmoid of the distance to the nearest
//!   bound divided by the margin, 0.1 at distance = margin; margin 0 is a step.
//! - [`hamacher_product`]: the Hamacher t-norm `a b / (a + b − a b)`, 0 when both are 0.
//! - [`rect_prism_tolerance`]: the product of the fractional positions inside a box, 1
//!   outside it (peg-insert-side's collision boxes).
//! - [`gripper_caging_reward`]: pads around the object in y, TCP near the object in xz,
//!   gripper effort, combined with Hamacher products.

use serde::{Deserialize, Serialize};

/// The value of the sigmoid at distance = margin.
pub const VALUE_AT_MARGIN: f64 = 0.1;

/// The sigmoid that [`tolerance`] applies outside the bounds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Sigmoid {
    /// `1 / ((d s)² + 1)` with `s = √(1/0.1 − 1)`: a heavy tail, never quite 0.
    LongTail,
    /// `exp(−½ (d s)²)` with `s = √(−2 ln 0.1)`.
    Gaussian,
}

impl Sigmoid {
    /// The sigmoid at the normalised distance `d` (≥ 0): 1 at 0, [`VALUE_AT_MARGIN`] at 1.
    pub fn eval(self, d: f64) -> f64 {
        match self {
            Sigmoid::LongTail => {
                let s = (1.0 / VALUE_AT_MARGIN - 1.0).sqrt();
                1.0 / ((d * s).powi(2) + 1.0)
            }
            Sigmoid::Gaussian => {
                let s = (-2.0 * VALUE_AT_MARGIN.ln()).sqrt();
                (-0.5 * (d * s).powi(2)).exp()
            }
        }
    }
}

/// 1 when `x ∈ [lo, hi]`; outside, `sigmoid(dist(x, [lo, hi]) / margin)`. A margin of 0
/// (or below: the reference rejects negative margins, this returns the step) gives 0
/// outside the bounds.
pub fn tolerance(x: f64, bounds: (f64, f64), margin: f64, sigmoid: Sigmoid) -> f64 {
    let (lo, hi) = bounds;
    if lo <= x && x <= hi {
        return 1.0;
    }
    if margin <= 0.0 {
        return 0.0;
    }
    let d = if x < lo { lo - x } else { x - hi } / margin;
    sigmoid.eval(d)
}

/// The Hamacher product `a b / (a + b − a b)` of two values in [0, 1]; 0 when the
/// denominator is 0 (both 0).
pub fn hamacher_product(a: f64, b: f64) -> f64 {
    let den = a + b - a * b;
    if den > 0.0 { a * b / den } else { 0.0 }
}

/// Inside the axis-aligned box with corners `zero` (value 0) and `one` (value 1): the
/// product over x, y, z of `(p − zero) / (one − zero)`; outside it: 1.
pub fn rect_prism_tolerance(p: [f64; 3], zero: [f64; 3], one: [f64; 3]) -> f64 {
    let inside = (0..3).all(|k| {
        let (a, b) = if one[k] >= zero[k] {
            (zero[k], one[k])
        } else {
            (one[k], zero[k])
        };
        a <= p[k] && p[k] <= b
    });
    if !inside {
        return 1.0;
    }
    (0..3)
        .map(|k| (p[k] - zero[k]) / (one[k] - zero[k]))
        .product()
}

/// How [`gripper_caging_reward`] blends in extra shaping.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CagingDensity {
    /// Caging and gripping only.
    Plain,
    /// The mean of (caging and gripping) and caging.
    High,
    /// The mean of (caging and gripping) and a reach term on the TCP–object distance.
    Medium,
}

/// The task constants of the gripper caging reward.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CagingParams {
    /// Radius of the object's bounding sphere (m): pads closer than this in y lose reward.
    pub obj_radius: f64,
    /// Pad–object distance in y that counts as caged (m).
    pub pad_success_thresh: f64,
    /// TCP–object distance that counts as reached (m), for [`CagingDensity::Medium`].
    pub object_reach_radius: f64,
    /// TCP–object distance in the xz plane that counts as caged (m).
    pub xz_thresh: f64,
    /// Gripper command that counts as fully closed.
    pub desired_gripper_effort: f64,
    /// Extra shaping.
    pub density: CagingDensity,
}

impl CagingParams {
    /// The constants most tasks use: object reach radius 0.01 and full effort 1, with the
    /// given object radius, pad threshold and xz threshold (m) and density; adjust the
    /// rest with [`Self::with_effort`] and [`Self::with_reach`].
    pub const fn new(
        obj_radius: f64,
        pad_success_thresh: f64,
        xz_thresh: f64,
        density: CagingDensity,
    ) -> Self {
        Self {
            obj_radius,
            pad_success_thresh,
            object_reach_radius: 0.01,
            xz_thresh,
            desired_gripper_effort: 1.0,
            density,
        }
    }

    /// The same constants with the gripper command that counts as fully closed.
    pub const fn with_effort(self, desired_gripper_effort: f64) -> Self {
        Self {
            desired_gripper_effort,
            ..self
        }
    }

    /// The same constants with the TCP–object reach radius (m) of the medium density.
    pub const fn with_reach(self, object_reach_radius: f64) -> Self {
        Self {
            object_reach_radius,
            ..self
        }
    }
}

/// The positions the caging reward reads (m).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CagingState {
    /// The object now.
    pub obj: [f64; 3],
    /// The object at reset.
    pub obj_init: [f64; 3],
    /// The TCP now.
    pub tcp: [f64; 3],
    /// The TCP after the hand reset.
    pub init_tcp: [f64; 3],
    /// Position of the left pad body now.
    pub left_pad: [f64; 3],
    /// Position of the right pad body now.
    pub right_pad: [f64; 3],
    /// The gripper command `a₃` (clipped to [−1, 1]).
    pub grip: f64,
}

fn norm_xz(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// The gripper caging reward in [0, 1].
///
/// For each pad, `x = |pad_y − obj_y|` with bounds `(obj_radius, pad_success_thresh)`
/// and margin `| |pad_y − obj_init_y| − pad_success_thresh |` (long tail), combined by
/// a Hamacher product (y caging); the xz term is `tolerance(‖tcp − obj‖_xz, (0,
/// xz_thresh), ‖obj_init − init_tcp‖_xz − xz_thresh)`; caging = H(y, xz); gripping = the
/// closing effort `clip(a₃, 0, effort)/effort` once caging > 0.97; result H(caging,
/// gripping), then the density blend.
pub fn gripper_caging_reward(p: &CagingParams, s: &CagingState) -> f64 {
    let caging_lr = [s.left_pad[1], s.right_pad[1]].map(|pad_y| {
        let x = (pad_y - s.obj[1]).abs();
        let margin = ((pad_y - s.obj_init[1]).abs() - p.pad_success_thresh).abs();
        tolerance(
            x,
            (p.obj_radius, p.pad_success_thresh),
            margin,
            Sigmoid::LongTail,
        )
    });
    let caging_y = hamacher_product(caging_lr[0], caging_lr[1]);
    let xz_margin = norm_xz(s.obj_init, s.init_tcp) - p.xz_thresh;
    let caging_xz = tolerance(
        norm_xz(s.tcp, s.obj),
        (0.0, p.xz_thresh),
        xz_margin,
        Sigmoid::LongTail,
    );
    let closed = s.grip.max(0.0).min(p.desired_gripper_effort) / p.desired_gripper_effort;
    let caging = hamacher_product(caging_y, caging_xz);
    let gripping = if caging > 0.97 { closed } else { 0.0 };
    let both = hamacher_product(caging, gripping);
    match p.density {
        CagingDensity::Plain => both,
        CagingDensity::High => (both + caging) / 2.0,
        CagingDensity::Medium => {
            let init = dist(s.obj_init, s.init_tcp);
            let reach = tolerance(
                dist(s.obj, s.tcp),
                (0.0, p.object_reach_radius),
                (init - p.object_reach_radius).abs(),
                Sigmoid::LongTail,
            );
            (both + reach) / 2.0
        }
    }
}

/// Pick-place's own caging reward (it overrides the shared one): signed pad offsets
/// `left_y − obj_y` and `obj_y − right_y` against `(0.015, 0.05)`, margins from the pads'
/// positions after the hand reset, the xz term as in [`gripper_caging_reward`] with
/// threshold 0.005, and the high-density blend.
pub fn pick_place_caging_reward(s: &CagingState, init_left_pad: f64, init_right_pad: f64) -> f64 {
    const PAD: f64 = 0.05;
    const XZ: f64 = 0.005;
    const RADIUS: f64 = 0.015;
    let right_margin = ((s.obj[1] - init_right_pad).abs() - PAD).abs();
    let left_margin = ((s.obj[1] - init_left_pad).abs() - PAD).abs();
    let right = tolerance(
        s.obj[1] - s.right_pad[1],
        (RADIUS, PAD),
        right_margin,
        Sigmoid::LongTail,
    );
    let left = tolerance(
        s.left_pad[1] - s.obj[1],
        (RADIUS, PAD),
        left_margin,
        Sigmoid::LongTail,
    );
    let caging_y = hamacher_product(left, right);
    let xz_margin = norm_xz(s.obj_init, s.init_tcp) - XZ;
    let caging_xz = tolerance(
        norm_xz(s.tcp, s.obj),
        (0.0, XZ),
        xz_margin,
        Sigmoid::LongTail,
    );
    let closed = s.grip.clamp(0.0, 1.0);
    let caging = hamacher_product(caging_y, caging_xz);
    let gripping = if caging > 0.97 { closed } else { 0.0 };
    let both = hamacher_product(caging, gripping);
    (both + caging) / 2.0
}

/// The block-pushing tasks' own caging reward (push-back, sweep, sweep-into, soccer
/// override the shared one): signed pad offsets `obj_y − right_y` and `left_y − obj_y`
/// against `(obj_radius, 0.05)` (caging) and `(obj_radius, grip_margin)` (gripping),
/// margins from the pads' positions after the hand reset, the xz term as in
/// [`gripper_caging_reward`] with `xz_thresh`; gripping counts once caging > 0.95, and the
/// result is `(caging + gripping) / 2` (the gripper command does not enter).
pub fn push_caging_reward(
    s: &CagingState,
    init_left_pad: f64,
    init_right_pad: f64,
    obj_radius: f64,
    grip_margin: f64,
    xz_thresh: f64,
) -> f64 {
    const PAD: f64 = 0.05;
    let right_margin = ((s.obj[1] - init_right_pad).abs() - PAD).abs();
    let left_margin = ((s.obj[1] - init_left_pad).abs() - PAD).abs();
    let right_dy = s.obj[1] - s.right_pad[1];
    let left_dy = s.left_pad[1] - s.obj[1];
    let tol = |x: f64, hi: f64, m: f64| tolerance(x, (obj_radius, hi), m, Sigmoid::LongTail);
    let caging_y = hamacher_product(
        tol(right_dy, PAD, right_margin),
        tol(left_dy, PAD, left_margin),
    );
    let gripping_y = hamacher_product(
        tol(right_dy, grip_margin, right_margin),
        tol(left_dy, grip_margin, left_margin),
    );
    let xz_margin = norm_xz(s.obj_init, s.init_tcp) - xz_thresh;
    let caging_xz = tolerance(
        norm_xz(s.tcp, s.obj),
        (0.0, xz_thresh),
        xz_margin,
        Sigmoid::LongTail,
    );
    let caging = hamacher_product(caging_y, caging_xz);
    let gripping = if caging > 0.95 { gripping_y } else { 0.0 };
    (caging + gripping) / 2.0
}

#[cfg(test)]
mod tests {
    use super::*;

    const TOL: f64 = 1e-12;

    #[test]
    fn tolerance_is_one_inside_and_point_one_at_the_margin() {
        for s in [Sigmoid::LongTail, Sigmoid::Gaussian] {
            assert_eq!(tolerance(0.3, (0.0, 0.5), 1.0, s), 1.0);
            assert_eq!(
                tolerance(0.5, (0.0, 0.5), 1.0, s),
                1.0,
                "upper bound inclusive"
            );
            // Distance 0.2 beyond the upper bound with margin 0.2: d = 1.
            let v = tolerance(0.7, (0.0, 0.5), 0.2, s);
            assert!((v - 0.1).abs() < TOL, "{s:?}: {v}");
            // Below the lower bound the distance counts from lo.
            let v = tolerance(-0.2, (0.0, 0.5), 0.2, s);
            assert!((v - 0.1).abs() < TOL, "{s:?}: {v}");
        }
    }

    #[test]
    fn tolerance_sigmoids_match_hand_values() {
        // long tail, d = 2: s² = 9 → 1 / (4·9 + 1) = 1/37.
        let v = tolerance(2.0, (0.0, 0.0), 1.0, Sigmoid::LongTail);
        assert!((v - 1.0 / 37.0).abs() < TOL, "{v}");
        // gaussian, d = 2: exp(−½ · 4 · (−2 ln 0.1)) = 0.1⁴.
        let v = tolerance(2.0, (0.0, 0.0), 1.0, Sigmoid::Gaussian);
        assert!((v - 1e-4).abs() < TOL, "{v}");
        // long tail, d = 0.5: 1 / (0.25·9 + 1) = 1/3.25.
        let v = tolerance(0.15, (0.0, 0.05), 0.2, Sigmoid::LongTail);
        assert!((v - 1.0 / 3.25).abs() < TOL, "{v}");
    }

    #[test]
    fn tolerance_with_zero_margin_is_a_step() {
        assert_eq!(tolerance(0.05, (0.0, 0.05), 0.0, Sigmoid::LongTail), 1.0);
        assert_eq!(
            tolerance(0.050001, (0.0, 0.05), 0.0, Sigmoid::LongTail),
            0.0
        );
        assert_eq!(tolerance(-1e-9, (0.0, 0.05), 0.0, Sigmoid::Gaussian), 0.0);
    }

    #[test]
    fn hamacher_product_matches_hand_values() {
        assert_eq!(hamacher_product(0.0, 0.0), 0.0);
        assert_eq!(hamacher_product(1.0, 0.3), 0.3);
        assert_eq!(hamacher_product(0.0, 0.7), 0.0);
        // 0.5·0.5 / (1 − 0.25) = 1/3.
        assert!((hamacher_product(0.5, 0.5) - 1.0 / 3.0).abs() < TOL);
        // 0.2·0.4 / (0.6 − 0.08) = 0.08 / 0.52.
        assert!((hamacher_product(0.2, 0.4) - 0.08 / 0.52).abs() < TOL);
        assert_eq!(hamacher_product(0.2, 0.4), hamacher_product(0.4, 0.2));
    }

    #[test]
    fn rect_prism_is_the_product_inside_and_one_outside() {
        let zero = [0.0, 0.0, 0.0];
        let one = [1.0, 2.0, -1.0];
        let v = rect_prism_tolerance([0.5, 1.0, -0.5], zero, one);
        assert!((v - 0.125).abs() < TOL, "{v}");
        assert_eq!(rect_prism_tolerance([1.5, 1.0, -0.5], zero, one), 1.0);
    }

    fn caging_state() -> CagingState {
        CagingState {
            obj: [0.0, 0.6, 0.02],
            obj_init: [0.0, 0.6, 0.02],
            tcp: [0.0, 0.6, 0.02],
            init_tcp: [0.0, 0.6, 0.2],
            left_pad: [0.0, 0.63, 0.02],
            right_pad: [0.0, 0.57, 0.02],
            grip: 0.5,
        }
    }

    const PUSH: CagingParams = CagingParams {
        obj_radius: 0.015,
        pad_success_thresh: 0.05,
        object_reach_radius: 0.01,
        xz_thresh: 0.005,
        desired_gripper_effort: 1.0,
        density: CagingDensity::Plain,
    };

    #[test]
    fn caging_params_new_fills_the_common_constants_and_the_builders_override_them() {
        let p = CagingParams::new(0.02, 0.05, 0.01, CagingDensity::Medium)
            .with_reach(0.04)
            .with_effort(0.7);
        let want = CagingParams {
            obj_radius: 0.02,
            pad_success_thresh: 0.05,
            object_reach_radius: 0.04,
            xz_thresh: 0.01,
            desired_gripper_effort: 0.7,
            density: CagingDensity::Medium,
        };
        assert_eq!(p, want);
        let q = CagingParams::new(0.015, 0.02, 0.03, CagingDensity::Plain);
        assert_eq!(
            (q.object_reach_radius, q.desired_gripper_effort),
            (0.01, 1.0)
        );
    }

    #[test]
    fn caging_pays_the_grip_once_the_pads_surround_the_object() {
        // Pads 0.03 either side (inside (0.015, 0.05)), TCP on the object: caging 1,
        // gripping = 0.5, H(1, 0.5) = 0.5.
        let s = caging_state();
        let v = gripper_caging_reward(&PUSH, &s);
        assert!((v - 0.5).abs() < TOL, "{v}");
        let high = CagingParams {
            density: CagingDensity::High,
            ..PUSH
        };
        let v = gripper_caging_reward(&high, &s);
        assert!((v - 0.75).abs() < TOL, "{v}");
        // Medium: reach is 1 at the object → (0.5 + 1)/2.
        let medium = CagingParams {
            density: CagingDensity::Medium,
            ..PUSH
        };
        let v = gripper_caging_reward(&medium, &s);
        assert!((v - 0.75).abs() < TOL, "{v}");
        // A larger effort than desired saturates; an opening command pays nothing.
        let v = gripper_caging_reward(&PUSH, &CagingState { grip: 3.0, ..s });
        assert!((v - 1.0).abs() < TOL, "{v}");
        let v = gripper_caging_reward(&PUSH, &CagingState { grip: -1.0, ..s });
        assert_eq!(v, 0.0);
    }

    #[test]
    fn caging_xz_term_matches_the_hand_value() {
        // Pads caged (y term 1); TCP 0.1 above the object in z. xz margin = 0.18 − 0.005,
        // d = (0.1 − 0.005)/0.175, long tail; caging < 0.97 so no gripping (plain → 0);
        // high density → caging / 2.
        let s = CagingState {
            tcp: [0.0, 0.6, 0.12],
            ..caging_state()
        };
        let d: f64 = (0.1 - 0.005) / 0.175;
        let xz = 1.0 / (9.0 * d * d + 1.0);
        let high = CagingParams {
            density: CagingDensity::High,
            ..PUSH
        };
        assert_eq!(gripper_caging_reward(&PUSH, &s), 0.0);
        let v = gripper_caging_reward(&high, &s);
        assert!((v - xz / 2.0).abs() < 1e-12, "{v} vs {}", xz / 2.0);
    }

    #[test]
    fn caging_y_term_matches_the_hand_value() {
        // Left pad 0.1 from the object, right pad caged; obj at its initial place, so the
        // left margin is |0.1 − 0.05| = 0.05 and d = (0.1 − 0.05)/0.05 = 1 → 0.1.
        let s = CagingState {
            left_pad: [0.0, 0.7, 0.02],
            ..caging_state()
        };
        let high = CagingParams {
            density: CagingDensity::High,
            ..PUSH
        };
        // caging = H(H(0.1, 1), 1) = 0.1; no gripping; high → 0.05.
        let v = gripper_caging_reward(&high, &s);
        assert!((v - 0.05).abs() < TOL, "{v}");
    }

    #[test]
    fn pick_place_caging_uses_signed_pad_offsets() {
        let s = caging_state();
        // Pads caged on the right sides → as the shared one with high density: 0.75.
        let v = pick_place_caging_reward(&s, 0.63, 0.57);
        assert!((v - 0.75).abs() < TOL, "{v}");
        // Swapped pads: the signed offsets are negative, below obj_radius → small y term.
        let swapped = CagingState {
            left_pad: s.right_pad,
            right_pad: s.left_pad,
            ..s
        };
        let v = pick_place_caging_reward(&swapped, 0.63, 0.57);
        assert!(v < 0.1, "{v}");
    }

    #[test]
    fn push_caging_pays_the_gripping_bound_not_the_command() {
        // Pads 0.03 on either side of the block, TCP on it: caging 1.
        let s = caging_state();
        let v = push_caging_reward(&s, 0.63, 0.57, 0.02, 0.03, 0.01);
        assert!((v - 1.0).abs() < TOL, "{v}");
        // The command does not enter.
        let open = CagingState { grip: -1.0, ..s };
        assert_eq!(push_caging_reward(&open, 0.63, 0.57, 0.02, 0.03, 0.01), v);
        // Gripping bound 0.025: each pad 0.005 beyond it with margin |0.03 − 0.05| = 0.02,
        // d = 0.25 → 1/(9/16 + 1) = 0.64 each; gripping = H(0.64, 0.64).
        let g = 0.64f64;
        let h = g * g / (2.0 * g - g * g);
        let v = push_caging_reward(&s, 0.63, 0.57, 0.02, 0.025, 0.01);
        assert!(
            (v - (1.0 + h) / 2.0).abs() < TOL,
            "{v} vs {}",
            (1.0 + h) / 2.0
        );
        // TCP 0.1 above the block: caging < 0.95, no gripping term; the xz term is the
        // long tail at d = (0.1 − 0.01)/(0.18 − 0.01).
        let high = CagingState {
            tcp: [0.0, 0.6, 0.12],
            ..s
        };
        let d = 0.09 / 0.17;
        let want = 1.0 / (9.0 * d * d + 1.0) / 2.0;
        let v = push_caging_reward(&high, 0.63, 0.57, 0.02, 0.03, 0.01);
        assert!((v - want).abs() < TOL, "{v} vs {want}");
    }
}
