//! Which instructions the explicit driving loops run on, chosen at run time: the binary is
//! built for baseline x86-64 (SSE2) so that it runs on any x86-64, and where the CPU has
//! AVX2 the loops and the steppers inlined into them are compiled a second time for it
//! ([`run_loop`]), with 4-wide vectors for the stage sums, interpolants and error norms.
//!
//! Both paths give bit-identical results: AVX2 widens the same IEEE operations in the same
//! order, and FMA is deliberately not enabled (a fused multiply-add rounds once where the
//! baseline rounds twice, so results would depend on the machine).

use std::sync::atomic::{AtomicU8, Ordering};

crate::named_enum! {
/// The instruction set the driving loops run on.
pub enum CpuPath ("CPU path") {
    /// Baseline x86-64 (SSE2), or the only path of another architecture.
    Baseline = "baseline",
    /// AVX2 (x86-64 CPUs from about 2013 on).
    Avx2 = "avx2",
}
}

/// 0: not chosen yet; otherwise 1 + the index of the path in use.
static CHOSEN: AtomicU8 = AtomicU8::new(0);

/// The fastest path this CPU runs.
pub fn detected() -> CpuPath {
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") {
        return CpuPath::Avx2;
    }
    CpuPath::Baseline
}

/// The path the loops take: [`detected`] unless [`choose`] asked for the baseline.
#[inline]
pub(crate) fn in_use() -> CpuPath {
    match CHOSEN.load(Ordering::Relaxed) {
        1 => CpuPath::Baseline,
        2 => CpuPath::Avx2,
        _ => {
            let path = detected();
            CHOSEN.store(path as u8 + 1, Ordering::Relaxed);
            path
        }
    }
}

/// Takes `path` for every loop from now on, process-wide (a frontend's switch, e.g.
/// `GEARSWEEP_CPU=baseline`); a path the CPU lacks falls back to the baseline. Returns the
/// path taken. Results do not depend on it, only speed.
pub fn choose(path: CpuPath) -> CpuPath {
    let taken = match path {
        CpuPath::Avx2 if detected() == CpuPath::Avx2 => CpuPath::Avx2,
        _ => CpuPath::Baseline,
    };
    CHOSEN.store(taken as u8 + 1, Ordering::Relaxed);
    taken
}

/// Runs `body` compiled for the path in use. `body` must be an `#[inline(always)]` closure
/// calling an `#[inline(always)]` loop: a closure left out of line is compiled for the
/// baseline, whatever calls it.
#[inline(always)]
pub(crate) fn run_loop<R>(body: impl FnOnce() -> R) -> R {
    #[cfg(target_arch = "x86_64")]
    if in_use() == CpuPath::Avx2 {
        // SAFETY: AVX2 was detected on this CPU (`in_use` never gives it otherwise).
        return unsafe { on_avx2(body) };
    }
    body()
}

/// `body` inlined into a function compiled for AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn on_avx2<R>(body: impl FnOnce() -> R) -> R {
    body()
}

/// Runs `body`, an `#[inline(always)]` vector kernel, as a function of its own compiled for
/// the path in use. Inlined into a long loop, the kernel's vectorisation hung on the loop's
/// other inlining decisions, which unrelated changes flipped (the lanes fell from 1.6x to
/// 1.0x of single runs on a change to the spectrum analysis); out of line it is vectorised
/// on its own terms.
#[inline(always)]
pub(crate) fn run_kernel<R>(body: impl FnOnce() -> R) -> R {
    #[cfg(target_arch = "x86_64")]
    if in_use() == CpuPath::Avx2 {
        // SAFETY: AVX2 was detected on this CPU (`in_use` never gives it otherwise).
        return unsafe { kernel_on_avx2(body) };
    }
    kernel_on_baseline(body)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline(never)]
unsafe fn kernel_on_avx2<R>(body: impl FnOnce() -> R) -> R {
    body()
}

#[inline(never)]
fn kernel_on_baseline<R>(body: impl FnOnce() -> R) -> R {
    body()
}
