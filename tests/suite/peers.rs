//! The peer benchmark's scripts (benches/peers/) integrate the same equations as gearsweep:
//! one short run of each peer against gearsweep on the spectrum lines f_m1, f_m2, 2 f_m2.
//! Skipped, with a message, where Python or numba is not installed (CI has neither).

use crate::common;

use std::process::Command;

#[test]
fn the_peer_scripts_reproduce_gearsweeps_spectrum_lines() {
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/benches/peers/check.py");
    let binary = common::bin();
    let out = match Command::new("python3")
        .args([script, "--gearsweep", &binary, "--t-end", "1.5"])
        .output()
    {
        Ok(out) => out,
        Err(e) => {
            eprintln!("skipped: python3 is not available ({e})");
            return;
        }
    };
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    match out.status.code() {
        Some(3) => eprintln!("skipped: {stderr}"),
        Some(0) => {
            assert!(stdout.contains("numba Dormand-Prince"), "{stdout}");
            eprintln!("{stdout}");
        }
        _ => panic!("the peers disagree with gearsweep:\n{stdout}\n{stderr}"),
    }
}
