//! Criterion microbenchmarks of reflet: see `benches/` and `docs/benchmarks.md`.
