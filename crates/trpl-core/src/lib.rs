//! Differentiable trust-region projection layers (KL, W2, Frobenius) for Gaussian policies.
