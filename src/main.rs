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
    // DDS's own log lines (rustdds, ros2-client) only when RUST_LOG asks for them.
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("off")).init();
    cli::main()
}
