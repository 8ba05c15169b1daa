//! Temporary files are removed when the run is stopped by SIGINT, SIGTERM or SIGHUP.
//!
//! Every temporary (and every backup made while committing, and a format's scratch
//! file) is listed in `meshmorph_core::scratch`
//! from its creation until it is renamed or removed. A thread started by
//! [`remove_temporaries_on_signals`] waits for the signals (signal-hook's iterator:
//! the handler itself only writes to a pipe, and the cleanup runs on an ordinary
//! thread), removes what is listed and exits with 128 + the signal's number, as a
//! shell reports a killed command. A commit holds the list's lock while it renames,
//! so a signal that lands mid-commit waits for the commit to end: the files are
//! then all old or all new, never a mix.

use std::sync::OnceLock;

pub(crate) use meshmorph_core::scratch::{live, track, untrack, untrack_in};

/// Install the cleanup (once per process; later calls do nothing). Commands that
/// write files call it first thing.
pub fn remove_temporaries_on_signals() -> std::io::Result<()> {
    static INSTALLED: OnceLock<()> = OnceLock::new();
    if INSTALLED.get().is_some() {
        return Ok(());
    }
    #[cfg(unix)]
    {
        use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
        let mut signals = signal_hook::iterator::Signals::new([SIGINT, SIGTERM, SIGHUP])?;
        std::thread::Builder::new()
            .name("meshmorph-signals".into())
            .spawn(move || {
                if let Some(signal) = signals.forever().next() {
                    let list = live();
                    for path in list.iter() {
                        let _ = std::fs::remove_file(path);
                    }
                    std::process::exit(128 + signal);
                }
            })?;
    }
    let _ = INSTALLED.set(());
    Ok(())
}
