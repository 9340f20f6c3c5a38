fn main() -> std::process::ExitCode {
    copac::cli::main()
}
