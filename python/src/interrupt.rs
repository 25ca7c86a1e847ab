//! Long calls that Ctrl-C stops: the work runs on a thread of its own with the GIL released,
//! while the calling thread looks for a signal. On one, the library's computations are asked
//! to stop (`gearsweep::util::interrupt`), and once they have returned, what they computed is
//! discarded and the KeyboardInterrupt is raised.

use std::time::Duration;

use pyo3::exceptions::PyKeyboardInterrupt;
use pyo3::prelude::*;

use gearsweep::util::interrupt::{self, Session};

use crate::error::other;

/// How often a running call looks for Ctrl-C: short beside a person's patience, long beside
/// the cost of taking the GIL to look.
const SIGNAL_POLL: Duration = Duration::from_millis(50);

/// Runs `work` with the GIL released, stopped by Ctrl-C (KeyboardInterrupt).
pub fn interruptible<T: Send>(py: Python<'_>, work: impl FnOnce() -> T + Send) -> PyResult<T> {
    let session = Session::begin();
    let (done, signal) = py.detach(|| {
        std::thread::scope(|s| {
            let worker = s.spawn(work);
            let mut signal = None;
            while !worker.is_finished() {
                std::thread::sleep(SIGNAL_POLL);
                if signal.is_none() {
                    if let Err(e) = Python::attach(|py| py.check_signals()) {
                        interrupt::request();
                        signal = Some(e);
                    }
                }
            }
            // A signal that came after the last look is still the user's: raised here, not
            // at whatever Python runs next.
            if signal.is_none() {
                signal = Python::attach(|py| py.check_signals()).err();
            }
            (worker.join(), signal)
        })
    });
    let done = done.map_err(|_| other("gearsweep's worker thread panicked"))?;
    if session.interrupted() || signal.is_some() {
        // A request seen by another thread's call stops this one too: the signal is the
        // process's.
        return Err(signal.unwrap_or_else(|| PyKeyboardInterrupt::new_err("interrupted")));
    }
    Ok(done)
}
