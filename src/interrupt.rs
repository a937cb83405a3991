//! Ctrl-C and SIGTERM as a flag that long loops (render, teach, hand, evaluations) check, so an
//! interrupted command returns an error and its staged outputs are cleaned up.

use std::sync::atomic::{AtomicBool, Ordering};

static REQUESTED: AtomicBool = AtomicBool::new(false);

/// Installs the handler (once; later calls do nothing). Without it the flag never rises.
pub fn install() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let _ = ctrlc::set_handler(|| {
            if REQUESTED.swap(true, Ordering::SeqCst) {
                // A second Ctrl-C: the user insists.
                std::process::exit(130);
            }
        });
    });
}

/// True once an interrupt arrived.
pub fn requested() -> bool {
    REQUESTED.load(Ordering::SeqCst)
}

/// `Err` with a message once an interrupt arrived.
pub fn check() -> Result<(), Interrupted> {
    if requested() {
        Err(Interrupted)
    } else {
        Ok(())
    }
}

/// The error of an interrupted command.
#[derive(Debug, thiserror::Error, Clone, Copy, PartialEq, Eq)]
#[error("interrupted")]
pub struct Interrupted;
