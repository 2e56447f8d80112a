//! The `crl` binary: the command line of [`crl_cli`] with the built-in learners.

fn main() -> std::process::ExitCode {
    crl_cli::main_with(crl::Registry::builtin())
}
