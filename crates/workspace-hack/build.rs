// Cargo reads a package's `[build-dependencies]` only when it has a build script, and
// the feature sets of the build dependencies are part of what this package unifies.
fn main() {}
