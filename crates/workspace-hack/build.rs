//! Empty: a build script makes Cargo resolve this crate's build-dependencies (Cargo.toml says why).
fn main() {}
