//! `kilobots`: evolve look-up-table controllers for a simulated Kilobot
//! swarm, embedded or over the ROS 2 graph; reproduce the paper, plot,
//! evaluate, compare, inspect and replay. One module per command in `cli/`.

mod cli;

fn main() -> std::process::ExitCode {
    // Exit quietly when stdout is closed early (`kilobots inspect BAG | head`),
    // as command-line tools do, instead of panicking on the broken pipe.
    #[cfg(unix)]
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    fixed_mmap_threshold();
    // DDS's own log lines (rustdds, ros2-client) only when RUST_LOG asks for them.
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("off")).init();
    cli::main()
}

/// Blocks of 256 KiB and more are always mapped on their own, and so given
/// back when freed. glibc's default threshold grows to the size of the
/// biggest block freed (up to 32 MiB), after which such blocks come from the
/// heap and stay resident: with it, rapier2d at 5000 robots with a bag
/// peaked at 103 MB, with this 95 MB (BENCHMARKS.md, "Allocation and
/// memory"). Nothing of that size is allocated per tick. A
/// `MALLOC_MMAP_THRESHOLD_` in the environment still wins.
fn fixed_mmap_threshold() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    if std::env::var_os("MALLOC_MMAP_THRESHOLD_").is_none() {
        // SAFETY: mallopt only sets a parameter of the allocator, before any
        // other thread exists.
        unsafe {
            libc::mallopt(libc::M_MMAP_THRESHOLD, 256 * 1024);
        }
    }
}
