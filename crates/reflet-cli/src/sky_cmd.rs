//! `reflet sky`: a procedural daylight sky (Preetham et al. 1999 and a sun disk) as an equirectangular
//! OpenEXR image for an `environment` light (see `reflet::sky`).

use crate::Failure;
use clap::Args;
use reflet::sky::{SkyParams, generate};
use std::path::{Path, PathBuf};

/// Arguments of `reflet sky`.
#[derive(Args)]
pub struct SkyArgs {
    /// The image to write: an .exr file (linear float, luminance in kcd/m²).
    #[arg(short, long)]
    out: PathBuf,
    /// The sun's height above the horizon, degrees (0 … 90).
    #[arg(long, default_value_t = 30.0, allow_hyphen_values = true)]
    sun_elevation: f64,
    /// The sun's azimuth, degrees from −z toward +x (0 is the centre of the map).
    #[arg(long, default_value_t = 30.0, allow_hyphen_values = true)]
    sun_azimuth: f64,
    /// Atmospheric turbidity (2: very clear … 10: hazy).
    #[arg(long, default_value_t = 3.0, allow_hyphen_values = true)]
    turbidity: f64,
    /// Width in texels (the height is half of it); even, 16 … 16384.
    #[arg(long, default_value_t = 1024)]
    width: u32,
    /// Albedo of the grey ground below the horizon (0 … 1).
    #[arg(long, default_value_t = 0.2, allow_hyphen_values = true)]
    ground_albedo: f64,
    /// Leave the sun's disk out (the sky alone).
    #[arg(long)]
    no_sun: bool,
    /// Print nothing but errors.
    #[arg(short, long)]
    quiet: bool,
}

pub fn run(args: SkyArgs) -> Result<(), Failure> {
    check_output(&args.out)?;
    let params = SkyParams {
        sun_elevation: args.sun_elevation,
        sun_azimuth: args.sun_azimuth,
        turbidity: args.turbidity,
        width: args.width,
        ground_albedo: args.ground_albedo,
        sun: !args.no_sun,
    };
    let image = generate(&params).map_err(|e| {
        let flag = match e.name {
            "sun elevation" => "--sun-elevation",
            "sun azimuth" => "--sun-azimuth",
            "turbidity" => "--turbidity",
            "width" => "--width",
            _ => "--ground-albedo",
        };
        Failure::Input(format!("{flag} {}: out of range (help: give {})", e.value, e.range))
    })?;
    image.write_exr(&args.out).map_err(|e| Failure::Runtime(e.to_string()))?;
    if !args.quiet {
        crate::say(&format!(
            "{}: {}×{} sky, sun at elevation {}° azimuth {}°, turbidity {}",
            args.out.display(),
            image.width,
            image.height,
            args.sun_elevation,
            args.sun_azimuth,
            args.turbidity
        ));
    }
    Ok(())
}

/// Refuses an output that is not .exr or whose folder does not exist, before any work.
fn check_output(path: &Path) -> Result<(), Failure> {
    if !path.extension().and_then(|e| e.to_str()).is_some_and(|e| e.eq_ignore_ascii_case("exr")) {
        return Err(Failure::Input(format!(
            "{}: the sky is written as OpenEXR (help: give a file name ending in .exr)",
            path.display()
        )));
    }
    crate::check_folder(path)
}
