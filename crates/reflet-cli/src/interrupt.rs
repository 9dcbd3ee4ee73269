//! SIGINT and SIGTERM: the first stops the render (the flag the render checks before every sample), so
//! that the passes done are saved; a second exits at once, saving nothing and removing the half-written
//! temporary files.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use std::sync::atomic::{AtomicBool, AtomicI32, Ordering};

static CANCEL: AtomicBool = AtomicBool::new(false);
static SIGNAL: AtomicI32 = AtomicI32::new(0);
static TEMPORARIES: OnceLock<Vec<PathBuf>> = OnceLock::new();

/// The flag a signal raises.
pub fn flag() -> &'static AtomicBool {
    &CANCEL
}

/// The signal received, if any.
pub fn received() -> Option<i32> {
    match SIGNAL.load(Ordering::SeqCst) {
        0 => None,
        s => Some(s),
    }
}

/// The exit code for a render stopped by `signal`: 128 + its number.
pub fn exit_code(signal: i32) -> u8 {
    (128 + signal).clamp(0, 255) as u8
}

/// `SIGINT`, `SIGTERM`.
pub fn name(signal: i32) -> String {
    match signal {
        2 => "SIGINT".into(),
        15 => "SIGTERM".into(),
        s => format!("signal {s}"),
    }
}

/// Names the files that may be being written when a second signal comes: their temporary siblings
/// are removed before exiting.
pub fn clean_up_on_exit(outputs: &[&Path], checkpoint: Option<&Path>) {
    let files = outputs.iter().copied().chain(checkpoint).map(reflet::film::temporary_sibling).collect();
    let _ = TEMPORARIES.set(files);
}

/// Listens for SIGINT and SIGTERM for the rest of the process.
#[cfg(unix)]
pub fn listen() {
    use signal_hook::consts::{SIGINT, SIGTERM};
    let Ok(mut signals) = signal_hook::iterator::Signals::new([SIGINT, SIGTERM]) else { return };
    std::thread::spawn(move || {
        for signal in signals.forever() {
            if SIGNAL.compare_exchange(0, signal, Ordering::SeqCst, Ordering::SeqCst).is_ok() {
                CANCEL.store(true, Ordering::SeqCst);
            } else {
                for tmp in TEMPORARIES.get().into_iter().flatten() {
                    let _ = std::fs::remove_file(tmp);
                }
                std::process::exit(i32::from(exit_code(signal)));
            }
        }
    });
}

/// Elsewhere signals keep their default action.
#[cfg(not(unix))]
pub fn listen() {}
