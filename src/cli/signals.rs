//! SIGINT and SIGTERM: during start-up (loading, validating and building the
//! world) they end the process at once; once the run ticks, the first stops it
//! at the end of its tick with a finished log, and a second ends the process
//! at once, leaving the log's `.partial` as a SIGKILL would (`nsbsim recover`
//! reads it).

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

/// What the signal handler shares with the run.
pub(super) struct StopSignal {
    /// Polled by the run between ticks.
    pub flag: Arc<AtomicBool>,
    /// Set by the run once start-up is over: from then on a first signal
    /// stops the run cleanly instead of ending the process.
    pub started: Arc<AtomicBool>,
    /// "SIGINT received", for the log.
    pub reason: Arc<Mutex<String>>,
    /// 128 + the signal's number, once one arrived.
    pub code: Arc<Mutex<i32>>,
}

/// Installs the handler (a thread waiting on the signals).
pub(super) fn install() -> StopSignal {
    use signal_hook::consts::{SIGINT, SIGTERM};
    let stop = StopSignal {
        flag: Arc::new(AtomicBool::new(false)),
        started: Arc::new(AtomicBool::new(false)),
        reason: Arc::new(Mutex::new(String::new())),
        code: Arc::new(Mutex::new(0)),
    };
    if let Ok(mut signals) = signal_hook::iterator::Signals::new([SIGINT, SIGTERM]) {
        let (flag, started) = (stop.flag.clone(), stop.started.clone());
        let (reason, code) = (stop.reason.clone(), stop.code.clone());
        std::thread::spawn(move || {
            for sig in signals.forever() {
                let name = if sig == SIGINT { "SIGINT" } else { "SIGTERM" };
                if !started.load(Ordering::SeqCst) {
                    eprintln!("{name} received during start-up: stopped before the run began");
                    std::process::exit(128 + sig);
                }
                if flag.load(Ordering::SeqCst) {
                    eprintln!(
                        "second {name} received: exiting at once; the log is left unfinished (its .partial), `nsbsim recover` reads it"
                    );
                    std::process::exit(128 + sig);
                }
                *reason.lock().expect("not poisoned") = format!("{name} received");
                *code.lock().expect("not poisoned") = 128 + sig;
                flag.store(true, Ordering::SeqCst);
            }
        });
    }
    stop
}
