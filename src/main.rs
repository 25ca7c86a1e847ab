//! The `gearsweep` command line; everything numerical lives in the library.

mod cli;

fn main() {
    restore_sigpipe();
    std::process::exit(cli::main());
}

/// Rust ignores SIGPIPE, so writing to a closed pipe (`gearsweep keys | head -1`) makes
/// `println!` panic; restoring the default makes gearsweep end quietly, as Unix tools do.
fn restore_sigpipe() {
    extern "C" {
        fn signal(signum: i32, handler: usize) -> usize;
    }
    /// SIGPIPE and SIG_DFL on Linux.
    const SIGPIPE: i32 = 13;
    const SIG_DFL: usize = 0;
    // SAFETY: signal(2) with the default disposition, before any thread is started.
    unsafe {
        signal(SIGPIPE, SIG_DFL);
    }
}
