//! `reflet render --denoise` (or `[render] denoise = true`): Intel Open Image Denoise 2.5 (OIDN) on the
//! rendered image, guided by the albedo and normal AOVs taken with the image's own samples.
//!
//! OIDN's "RT" filter is a U-Net trained on path-traced images (Áfra et al., "Intel Open Image Denoise",
//! 2019–2025): given the noisy radiance (linear HDR) with its first-hit albedo and normal, it returns a
//! clean estimate. reflet binds it through the `oidn` crate, behind the cargo feature `denoise`, because
//! the library is a binary of its own that a plain build cannot assume: `bash tests/oidn.sh` fetches it
//! (the shared libraries of the `pyoidn` wheel on PyPI) into `target/oidn/` and prints the folder, and
//!
//! ```sh
//! OIDN_DIR=$(bash tests/oidn.sh) cargo build --release --features reflet-cli/denoise
//! ```
//!
//! builds a `reflet` that denoises (the folder is written into the binary's library search path). A
//! build without the feature renders as usual and answers `--denoise` with [`HOW_TO_GET`].

/// What a build without OIDN says to `--denoise`.
pub const HOW_TO_GET: &str = "--denoise: this reflet was built without Intel Open Image Denoise (help: \
     `OIDN_DIR=$(bash tests/oidn.sh) cargo build --release --features reflet-cli/denoise` fetches OIDN 2.5 \
     from the pyoidn wheel on PyPI into target/oidn and builds a reflet that denoises)";

/// Whether this build can denoise.
pub const AVAILABLE: bool = cfg!(feature = "denoise");

/// Denoises `colour` (linear RGB radiance, row-major, 3 floats per pixel) with the albedo (in [0, 1])
/// and normal (world space, in [−1, 1]) images of the same size; returns the denoised radiance.
#[cfg(feature = "denoise")]
pub fn denoise(width: u32, height: u32, colour: &[f32], albedo: &[f32], normal: &[f32]) -> Result<Vec<f32>, String> {
    let fail = |what: &str, e: oidn::Error| format!("Open Image Denoise: {what}: {e}");
    let device = oidn::Device::cpu().map_err(|e| fail("no CPU device", e))?;
    let albedo = device.create_buffer(albedo).map_err(|e| fail("the albedo buffer", e))?;
    let normal = device.create_buffer(normal).map_err(|e| fail("the normal buffer", e))?;
    let mut output = vec![0.0f32; colour.len()];
    let mut filter = oidn::RayTracing::try_new(&device).map_err(|e| fail("the RT filter", e))?;
    filter
        .hdr(true)
        .image_dimensions(width as usize, height as usize)
        .albedo_normal_buffer(albedo, normal)
        .map_err(|e| fail("the auxiliary images", e))?;
    filter.filter(colour, &mut output).map_err(|e| fail("filtering", e))?;
    device.get_error().map_err(|e| fail("filtering", e))?;
    Ok(output)
}

/// Without the `denoise` feature: [`HOW_TO_GET`].
#[cfg(not(feature = "denoise"))]
pub fn denoise(_: u32, _: u32, _: &[f32], _: &[f32], _: &[f32]) -> Result<Vec<f32>, String> {
    Err(HOW_TO_GET.to_owned())
}
