//! Summary statistics over seeds.

/// Two-sided 97.5 % quantiles of Student's t distribution for 1–30 degrees of freedom.
const T_975: [f64; 30] = [
    12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160,
    2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056,
    2.052, 2.048, 2.045, 2.042,
];

/// Mean and the half-width of its 95 % confidence interval (Student's t).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeanCi {
    /// Sample mean.
    pub mean: f64,
    /// Half-width of the 95 % interval; `None` with fewer than two samples.
    pub half_width: Option<f64>,
    /// Number of samples.
    pub n: usize,
}

/// The mean of `xs` with its 95 % interval; `None` for an empty slice.
pub fn mean_ci(xs: &[f64]) -> Option<MeanCi> {
    let n = xs.len();
    if n == 0 {
        return None;
    }
    let mean = xs.iter().sum::<f64>() / n as f64;
    let half_width = (n >= 2).then(|| {
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
        let t = T_975.get(n - 2).copied().unwrap_or(1.960);
        t * (var / n as f64).sqrt()
    });
    Some(MeanCi {
        mean,
        half_width,
        n,
    })
}

impl std::fmt::Display for MeanCi {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.half_width {
            Some(h) => write!(f, "{:.3} ± {:.3}", self.mean, h),
            None => write!(f, "{:.3} (1 seed)", self.mean),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interval_matches_a_hand_computed_case() {
        // xs = 1, 2, 3: mean 2, sample sd 1, t(2) = 4.303 → 4.303 / sqrt(3).
        let ci = mean_ci(&[1.0, 2.0, 3.0]).unwrap();
        assert!((ci.mean - 2.0).abs() < 1e-12);
        assert!((ci.half_width.unwrap() - 4.303 / 3f64.sqrt()).abs() < 1e-12);
        assert_eq!(ci.n, 3);
    }

    #[test]
    fn one_sample_has_no_interval_and_none_has_no_mean() {
        assert_eq!(mean_ci(&[0.5]).unwrap().half_width, None);
        assert!(mean_ci(&[]).is_none());
        assert_eq!(format!("{}", mean_ci(&[0.5]).unwrap()), "0.500 (1 seed)");
    }

    #[test]
    fn identical_samples_have_zero_width() {
        let ci = mean_ci(&[0.25; 40]).unwrap();
        assert_eq!(ci.half_width, Some(0.0));
    }
}
