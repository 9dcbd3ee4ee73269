//! Nothing to see: this crate only enables features of shared dependencies (Cargo.toml says why).
