//! No code: this package exists for its dependency list (see its `Cargo.toml`).
