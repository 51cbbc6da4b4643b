//! Movement primitives: ProMP, DMP and ProDMP trajectory generators.
