//! The peer benchmark's check (benches/peers/check.py): the numba Dormand-Prince (and
//! numbalsoda's DOP853 where it is installed) integrate the seed's equations, plain and under
//! two load-torque histories, to the same spectrum lines as gearsweep. CI installs the peers'
//! requirements and sets GEARSWEEP_REQUIRE_PEERS, so there the check cannot skip itself.

use crate::common;

use std::process::Command;

fn required() -> bool {
    std::env::var_os("GEARSWEEP_REQUIRE_PEERS").is_some()
}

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
            assert!(!required(), "python3 is not available: {e}");
            eprintln!("skipped: python3 is not available ({e})");
            return;
        }
    };
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    match out.status.code() {
        Some(3) => {
            assert!(!required(), "the peers are not installed: {stderr}");
            eprintln!("skipped: {stderr}");
        }
        Some(0) => {
            assert!(stdout.contains("numba Dormand-Prince"), "{stdout}");
            assert!(stdout.contains("with the load torque"), "{stdout}");
            eprintln!("{stdout}");
        }
        _ => panic!("the peers disagree with gearsweep:\n{stdout}\n{stderr}"),
    }
}
