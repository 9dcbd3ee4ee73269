//! SIGINT, SIGTERM and SIGHUP (the terminal closed). While the scene loads there is nothing to save,
//! so the first signal exits at once (a load can take long, or hang on a slow disk). Once rendering,
//! the first raises the flag the render checks before every sample, so that the passes done are
//! saved; a second exits at once, saving nothing and removing the half-written temporary files.

use std::sync::atomic::{AtomicBool, AtomicI32, Ordering};
use std::sync::{Arc, LazyLock};

static CANCEL: LazyLock<Arc<AtomicBool>> = LazyLock::new(|| Arc::new(AtomicBool::new(false)));
static SIGNAL: AtomicI32 = AtomicI32::new(0);
/// Whether the render has started: before, a signal exits at once.
static RENDERING: AtomicBool = AtomicBool::new(false);
/// Whether to say why the process exits (not with `--quiet`).
static QUIET: AtomicBool = AtomicBool::new(false);

/// The flag a signal raises.
pub fn flag() -> &'static AtomicBool {
    CANCEL.as_ref()
}

/// The same flag, shared, for the scene loader.
pub fn shared_flag() -> Arc<AtomicBool> {
    CANCEL.clone()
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

/// `SIGINT`, `SIGTERM`, `SIGHUP`.
pub fn name(signal: i32) -> String {
    match signal {
        1 => "SIGHUP".into(),
        2 => "SIGINT".into(),
        15 => "SIGTERM".into(),
        s => format!("signal {s}"),
    }
}

/// From now on the first signal stops the render (whose passes are then saved) rather than the
/// process.
pub fn rendering() {
    RENDERING.store(true, Ordering::SeqCst);
}

/// Listens for SIGINT, SIGTERM and SIGHUP for the rest of the process; `quiet` silences the line said
/// when a signal ends loading.
#[cfg(unix)]
pub fn listen(quiet: bool) {
    use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
    QUIET.store(quiet, Ordering::SeqCst);
    let Ok(mut signals) = signal_hook::iterator::Signals::new([SIGINT, SIGTERM, SIGHUP]) else { return };
    std::thread::spawn(move || {
        for signal in signals.forever() {
            let first = SIGNAL.compare_exchange(0, signal, Ordering::SeqCst, Ordering::SeqCst).is_ok();
            if first && RENDERING.load(Ordering::SeqCst) {
                CANCEL.store(true, Ordering::SeqCst);
                continue;
            }
            if first && !QUIET.load(Ordering::SeqCst) {
                use std::io::Write;
                let _ = writeln!(
                    std::io::stderr(),
                    "interrupted by {} while loading the scene: nothing written",
                    name(signal)
                );
            }
            reflet::io::remove_temporaries();
            std::process::exit(i32::from(exit_code(signal)));
        }
    });
}

/// Elsewhere signals keep their default action.
#[cfg(not(unix))]
pub fn listen(_quiet: bool) {}
