//! Measured materials' files: a MERL `.binary` file named by `type = "measured"`, read once per scene
//! with its size bounded before any byte is read.

use super::error::{BuildError, FieldPath};
use crate::bsdf::Measured;
use crate::bsdf::measured::merl::FILE_BYTES;
use crate::io::Inputs;
use std::path::Path;

/// Reads and checks the MERL file `full` (named `file` in the scene, under the folder `dir_name`)
/// through `inputs` (inside the scene's folder unless allowed outside) and builds its sampling tables.
pub(crate) fn read(
    path: &FieldPath,
    full: &Path,
    file: &str,
    dir_name: &str,
    inputs: &Inputs,
) -> Result<Measured, BuildError> {
    let at = path.at("file");
    let fail = |message: String, help: String| BuildError::new(at.clone(), format!("{file}: {message}"), help);
    let full = &inputs.locate(full).map_err(|e| {
        if e.is_not_found() {
            fail(
                "the file does not exist".into(),
                format!("put the MERL .binary file at {}, or change the path (relative to {dir_name})", full.display()),
            )
        } else {
            fail(e.to_string(), e.help())
        }
    })?;
    let meta = std::fs::metadata(full).map_err(|e| match e.kind() {
        std::io::ErrorKind::NotFound => fail(
            "the file does not exist".into(),
            format!("put the MERL .binary file at {}, or change the path (relative to {dir_name})", full.display()),
        ),
        _ => fail(format!("cannot read it: {e}"), "check the file's permissions".into()),
    })?;
    // A device or a pipe could be read forever; a file of the wrong size is not a MERL table.
    if !meta.is_file() {
        return Err(fail("it is not a regular file".into(), "give the path of a MERL .binary file".into()));
    }
    if meta.len() != FILE_BYTES as u64 {
        return Err(fail(
            format!(
                "{} bytes, where a MERL file has exactly {FILE_BYTES} (3 int32 dimensions 90 × 90 × 180, then 3 × 1 458 000 doubles){}",
                meta.len(),
                if meta.len() < FILE_BYTES as u64 { ": it is truncated" } else { "" }
            ),
            "give a file of the MERL BRDF database, whole (a download or copy cut short is refused)".into(),
        ));
    }
    let bytes = inputs.read(full).map_err(|e| fail(e.to_string(), e.help()))?;
    Measured::from_merl(file, &bytes).map_err(|e| fail(e.to_string_without_help(), e.help))
}
