fn main() -> std::process::ExitCode {
    kilobots::cli::main()
}
