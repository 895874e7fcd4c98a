//! SIGINT (Ctrl-C) and SIGTERM.
//!
//! By default a signal ends the process at once, with the status a shell expects (128 +
//! signal), after removing the temporary files of the outputs being written (an interrupted
//! run leaves the previous outputs untouched and no hidden `.NAME.PID.N.tmp` behind). A command
//! that can stop cleanly on its own (`device read`: the rows received so far are a complete
//! recording) calls [`stop_gracefully`] and polls [`stop_requested`]; a second signal then
//! ends the process as above.

use std::sync::atomic::{AtomicBool, AtomicI32, Ordering};

static GRACEFUL: AtomicBool = AtomicBool::new(false);
static STOP: AtomicI32 = AtomicI32::new(0);

/// Starts the thread that handles SIGINT and SIGTERM (call once, first thing in `main`).
pub fn install() {
    use signal_hook::consts::{SIGINT, SIGTERM};
    let Ok(mut signals) = signal_hook::iterator::Signals::new([SIGINT, SIGTERM]) else {
        // The default actions stay: the process still ends, only the cleanup is lost.
        return;
    };
    let spawned = std::thread::Builder::new()
        .name("signals".into())
        .spawn(move || {
            for sig in signals.forever() {
                if GRACEFUL.load(Ordering::SeqCst) && STOP.load(Ordering::SeqCst) == 0 {
                    STOP.store(sig, Ordering::SeqCst);
                    continue;
                }
                let _guard = orient_io::atomic::discard_temporaries();
                eprintln!("orient: stopped by {}", name(sig));
                std::process::exit(128 + sig);
            }
        });
    if spawned.is_err() {
        eprintln!("warning: cannot watch for Ctrl-C; an interrupted run may leave temporary files");
    }
}

/// From now on the first SIGINT/SIGTERM only sets [`stop_requested`].
pub fn stop_gracefully() {
    GRACEFUL.store(true, Ordering::SeqCst);
}

/// The signal received since [`stop_gracefully`], if any: `Some("SIGINT")`.
pub fn stop_requested() -> Option<&'static str> {
    match STOP.load(Ordering::SeqCst) {
        0 => None,
        s => Some(name(s)),
    }
}

fn name(sig: i32) -> &'static str {
    match sig {
        signal_hook::consts::SIGINT => "SIGINT",
        signal_hook::consts::SIGTERM => "SIGTERM",
        _ => "a signal",
    }
}
