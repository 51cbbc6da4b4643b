//! Small vector and quaternion helpers shared by the tasks (quaternions are `[w, x, y, z]`,
//! MuJoCo's order).

/// Euclidean norm of a 3-vector.
#[inline]
pub fn norm3(v: [f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

/// `a - b` for 3-vectors.
#[inline]
pub fn sub3(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// Euclidean distance between two points.
#[inline]
pub fn dist3(a: [f64; 3], b: [f64; 3]) -> f64 {
    norm3(sub3(a, b))
}

/// Cross product `a × b`.
#[inline]
pub fn cross3(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// Rotation angle between two unit quaternions, `2 arccos |p · q|` (radians, in [0, π]).
///
/// The dot product is clamped to 1 so that rounding cannot produce a NaN (the reference
/// computes `arccos` unclamped; for unit quaternions the two agree wherever the
/// reference is finite).
#[inline]
pub fn rotation_distance(p: [f64; 4], q: [f64; 4]) -> f64 {
    let dot = (p[0] * q[0] + p[1] * q[1] + p[2] * q[2] + p[3] * q[3]).abs();
    2.0 * dot.min(1.0).acos()
}

/// Orientation error between a current and a desired quaternion (Siciliano et al.,
/// eq. 3.91): `η_c ε_d − η_d ε_c − ε_d × ε_c`, the vector part of `q_d q_c⁻¹`.
#[inline]
pub fn quaternion_error(current: [f64; 4], desired: [f64; 4]) -> [f64; 3] {
    let ec = [current[1], current[2], current[3]];
    let ed = [desired[1], desired[2], desired[3]];
    let c = cross3(ed, ec);
    [
        current[0] * ed[0] - desired[0] * ec[0] - c[0],
        current[0] * ed[1] - desired[0] * ec[1] - c[1],
        current[0] * ed[2] - desired[0] * ec[2] - c[2],
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    const TOL: f64 = 1e-12;

    #[test]
    fn rotation_distance_of_a_yaw_is_the_angle() {
        for &angle in &[0.0, 0.3, 1.0, 2.5, std::f64::consts::PI] {
            let q = [(angle / 2.0f64).cos(), 0.0, 0.0, (angle / 2.0f64).sin()];
            let d = rotation_distance([1.0, 0.0, 0.0, 0.0], q);
            assert!((d - angle).abs() < 1e-7, "angle {angle}: got {d}");
            // q and -q are the same rotation.
            let neg = [-q[0], -q[1], -q[2], -q[3]];
            assert!((rotation_distance(q, neg)).abs() < 1e-7);
        }
    }

    #[test]
    fn quaternion_error_is_the_vector_part_of_the_relative_rotation() {
        // desired = a rotation of 0.4 rad about z; current = identity. The relative rotation
        // q_d q_c^-1 = q_d, whose vector part is (0, 0, sin 0.2).
        let qd = [0.2f64.cos(), 0.0, 0.0, 0.2f64.sin()];
        let e = quaternion_error([1.0, 0.0, 0.0, 0.0], qd);
        assert!(e[0].abs() < TOL && e[1].abs() < TOL);
        assert!((e[2] - 0.2f64.sin()).abs() < TOL, "{e:?}");
        // Zero when current equals desired.
        let e = quaternion_error(qd, qd);
        assert!(norm3(e) < TOL, "{e:?}");
    }
}
