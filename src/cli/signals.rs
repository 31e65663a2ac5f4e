//! SIGINT and SIGTERM stop a run at the end of its tick, with a finished log.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

/// What the signal handler shares with the run.
pub(super) struct StopSignal {
    /// Polled by the run between ticks.
    pub flag: Arc<AtomicBool>,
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
        reason: Arc::new(Mutex::new(String::new())),
        code: Arc::new(Mutex::new(0)),
    };
    if let Ok(mut signals) = signal_hook::iterator::Signals::new([SIGINT, SIGTERM]) {
        let (flag, reason, code) = (stop.flag.clone(), stop.reason.clone(), stop.code.clone());
        std::thread::spawn(move || {
            if let Some(sig) = signals.forever().next() {
                let name = if sig == SIGINT { "SIGINT" } else { "SIGTERM" };
                *reason.lock().expect("not poisoned") = format!("{name} received");
                *code.lock().expect("not poisoned") = 128 + sig;
                flag.store(true, Ordering::SeqCst);
            }
        });
    }
    stop
}
