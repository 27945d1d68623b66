//! The instruction set the hot loops run with, chosen at run time: on an
//! x86-64 CPU with AVX2 and FMA (x86-64-v3: most x86 CPUs made since
//! 2015), a copy of each hot loop compiled for it; the
//! x86-64 baseline (SSE2) otherwise, and on every other architecture.
//!
//! Both copies come from the same source and give the same results bit for
//! bit: Rust never fuses a multiply and an add into an FMA nor reorders
//! floating-point arithmetic, so a wider instruction set changes how many
//! lanes an operation fills, not what it computes; the calls into libm are
//! the same calls. `sim::tests::the_x86_64_v3_loops_equal_the_baseline_s`
//! checks it on whole evaluations. The copies run 1.09x (50 robots) to
//! 1.14x (a clonal generation) as fast (BENCHMARKS.md, "Core throughput").
//!
//! Three functions have copies, each through [`v3_copy!`] and
//! [`fastest!`]: the sensing of a tick (`Simulation::compute_sensors`, the
//! light pass inlined in it), the neighbour-list builds (called from both
//! of the others) and the kinematic step; rapier2d runs as it is.

#[cfg(test)]
thread_local! {
    /// Tests set it to run the baseline copies on a CPU that has the features.
    static BASELINE_ONLY: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// Runs the rest of this thread's simulation with the baseline loops only
/// (`true`) or with the fastest the CPU has (`false`, the default).
#[cfg(test)]
pub(crate) fn baseline_only(yes: bool) {
    BASELINE_ONLY.with(|b| b.set(yes));
}

/// Whether this CPU runs the x86-64-v3 copies (the detection is cached by std).
#[inline]
#[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
pub(crate) fn has_v3() -> bool {
    #[cfg(test)]
    if BASELINE_ONLY.with(|b| b.get()) {
        return false;
    }
    #[cfg(target_arch = "x86_64")]
    {
        std::is_x86_feature_detected!("avx2")
            && std::is_x86_feature_detected!("fma")
            && std::is_x86_feature_detected!("bmi1")
            && std::is_x86_feature_detected!("bmi2")
            && std::is_x86_feature_detected!("lzcnt")
            && std::is_x86_feature_detected!("popcnt")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// `v3_copy!(fn NAME(ARG: TYPE, ...) -> RET = BODY)` defines `NAME`, an
/// unsafe copy of the function `BODY` compiled for x86-64-v3 (`BODY` must be
/// `#[inline(always)]`, so that all of it is in the copy; what it calls
/// without inlining runs as that is compiled). Only x86-64 has it. Call it
/// through [`fastest!`].
macro_rules! v3_copy {
    (fn $v3:ident($($arg:ident: $ty:ty),*) $(-> $ret:ty)? = $body:path) => {
        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = "avx,avx2,fma,bmi1,bmi2,lzcnt,popcnt")]
        unsafe fn $v3($($arg: $ty),*) $(-> $ret)? {
            $body($($arg),*)
        }
    };
}

/// `fastest!(V3_COPY(ARGS) else BASELINE)`, the whole body of a function:
/// returns the copy's result where the CPU has x86-64-v3, else evaluates
/// `BASELINE` (the same `#[inline(always)]` function called as it is).
macro_rules! fastest {
    ($v3:ident($($arg:expr),*) else $base:expr) => {{
        #[cfg(target_arch = "x86_64")]
        if $crate::isa::has_v3() {
            // SAFETY: the CPU has every feature the copy is compiled with
            // (`has_v3` checks exactly those).
            return unsafe { $v3($($arg),*) };
        }
        $base
    }};
}

pub(crate) use {fastest, v3_copy};
