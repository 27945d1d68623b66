fn main() -> std::process::ExitCode {
    // Exit quietly when stdout is closed early (`kilobots inspect BAG | head`),
    // as command-line tools do, instead of panicking on the broken pipe.
    #[cfg(unix)]
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    kilobots::cli::main()
}
