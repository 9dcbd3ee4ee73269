//! reflet: a physically based renderer and BRDF laboratory.
//!
//! The flow of data is one way (see `docs/architecture.md`):
//!
//! ```text
//! scene.toml ──parse──▶ SceneDesc ──build──▶ Scene + RenderSettings ──render──▶ Film ──develop──▶ PNG / EXR
//! ```
//!
//! * [`scene::desc`] holds the plain-data description read from a file;
//! * [`scene::build`] validates it once and makes the runtime [`Scene`] and the [`RenderSettings`]
//!   beside it;
//! * [`render::render`] takes samples in passes over the whole image into a [`Film`], the integrator
//!   ([`integrator::Renderer`]) rendering each band of each pass;
//! * [`film`] develops the film into an image and writes it atomically;
//! * [`checkpoint`] saves a film to resume it later; [`resources`] estimates a render's memory;
//! * [`io`] is how every input is opened (inside the scene's folder, regular files, bounded) and
//!   every output written (atomically, never over an input or a special file).
//!
//! The library never prints: progress and cancellation come in as a callback and a flag.

#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod accel;
pub mod bsdf;
pub mod camera;
pub mod checkpoint;
pub mod color;
pub mod distribution;
pub mod film;
pub mod fit;
pub mod geometry;
pub mod integrator;
pub mod io;
pub mod lab;
pub mod light;
pub mod material;
pub mod math;
pub mod pixel_filter;
pub mod real;
pub mod render;
pub mod resources;
pub mod sampling;
pub mod scene;
pub mod settings;
pub mod simd;
pub mod sky;
pub mod texture;
pub mod trace;

pub use film::Film;
pub use scene::{Scene, SceneError};
pub use settings::RenderSettings;
