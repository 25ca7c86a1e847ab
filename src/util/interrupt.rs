//! The user's request to stop long computations early: a frontend's Ctrl-C (the Python
//! package turns SIGINT's KeyboardInterrupt into one). The request is process-wide, as the
//! signal is, and lasts while any [`Session`] is open, so that every computation running
//! when it came sees it until all of them have returned.
//!
//! What polls it, and what it does there:
//! - the integrators' driving loops, once a step: the run ends with
//!   `Termination::Interrupted` (run status `interrupted`);
//! - the study runner: a variant whose run overlapped the request is dropped, never
//!   written, so that a resumed run computes it afresh;
//! - the Kriging loop: it ends before telling a round run during the request, so that the
//!   saved state stays the last full round's.
//!
//! Anything else a computation returns while the request is up is incomplete: the frontend
//! that holds the session discards it ([`Session::interrupted`]). A request made with no
//! session open does nothing, so a stray one cannot stop later work. (Tested in
//! `tests/interrupt`, a test binary of its own: the request would stop its neighbours.)

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;

static REQUESTED: AtomicBool = AtomicBool::new(false);
/// Open sessions; the request is cleared when the last one ends.
static SESSIONS: Mutex<usize> = Mutex::new(0);

/// Whether the user asked the running computations to stop. One relaxed load: cheap enough
/// for an integrator to poll every step.
#[inline]
pub fn requested() -> bool {
    REQUESTED.load(Ordering::Relaxed)
}

/// Asks every computation running under an open [`Session`] to stop soon. Does nothing when
/// no session is open.
pub fn request() {
    let open = SESSIONS.lock().unwrap_or_else(|e| e.into_inner());
    if *open > 0 {
        REQUESTED.store(true, Ordering::Relaxed);
    }
}

/// A frontend's call that may be interrupted, from its start to its end.
#[derive(Debug)]
pub struct Session {
    _open: (),
}

impl Session {
    /// Opens a session (a request made before it and still up applies to it too).
    pub fn begin() -> Session {
        *SESSIONS.lock().unwrap_or_else(|e| e.into_inner()) += 1;
        Session { _open: () }
    }

    /// Whether a request came while this session was open: what the call computed is then
    /// incomplete and must be discarded.
    pub fn interrupted(&self) -> bool {
        requested()
    }
}

impl Drop for Session {
    fn drop(&mut self) {
        let mut open = SESSIONS.lock().unwrap_or_else(|e| e.into_inner());
        *open -= 1;
        if *open == 0 {
            REQUESTED.store(false, Ordering::Relaxed);
        }
    }
}
