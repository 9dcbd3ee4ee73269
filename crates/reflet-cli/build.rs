//! Embeds the seed's figure scenes (`scenes/seed/*.toml`) in the binary, so that `reflet figures` and
//! the default `reflet render` work from any directory.

use std::fmt::Write;
use std::path::Path;

fn main() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/seed");
    println!("cargo:rerun-if-changed={}", dir.display());
    let mut entries: Vec<_> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", dir.display()))
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    entries.sort();
    let mut code = String::from(
        "/// The seed's figure scenes, `(file stem, TOML text)`, in file-name order.\npub const SEED_SCENES: &[(&str, &str)] = &[\n",
    );
    for path in &entries {
        println!("cargo:rerun-if-changed={}", path.display());
        let stem = path.file_stem().unwrap().to_string_lossy();
        let abs = path.canonicalize().unwrap();
        writeln!(code, "    ({stem:?}, include_str!({:?})),", abs.display().to_string()).unwrap();
    }
    code.push_str("];\n");
    let out = Path::new(&std::env::var("OUT_DIR").unwrap()).join("seed_scenes.rs");
    std::fs::write(out, code).unwrap();

    // With the `denoise` feature, the `oidn` crate links Open Image Denoise from OIDN_DIR/lib: record
    // that folder in the binaries' search path so they find it at run time too.
    println!("cargo:rerun-if-env-changed=OIDN_DIR");
    if std::env::var_os("CARGO_FEATURE_DENOISE").is_some()
        && let Some(dir) = std::env::var_os("OIDN_DIR")
    {
        println!("cargo:rustc-link-arg=-Wl,-rpath,{}", Path::new(&dir).join("lib").display());
    }
}
