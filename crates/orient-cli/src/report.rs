//! Where messages go: standard output, unless a command writes its data there (`-o -`,
//! `-o /dev/stdout`, or an output file that stdout is redirected to); then to standard error,
//! so that the data stays clean.

use std::sync::atomic::{AtomicBool, Ordering};

static TO_STDERR: AtomicBool = AtomicBool::new(false);

/// Sends every later message to stderr.
pub fn messages_to_stderr() {
    TO_STDERR.store(true, Ordering::SeqCst);
}

/// Whether messages go to stderr.
pub fn to_stderr() -> bool {
    TO_STDERR.load(Ordering::SeqCst)
}

/// `println!` for messages (summaries, results): stdout, or stderr when the data goes to stdout.
macro_rules! say {
    ($($t:tt)*) => {
        if $crate::report::to_stderr() {
            eprintln!($($t)*)
        } else {
            println!($($t)*)
        }
    };
}
