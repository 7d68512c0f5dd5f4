//! The `raycheck` binary: the command line lives in the library ([`raycheck::cli`]).

fn main() -> std::process::ExitCode {
    raycheck::cli::main()
}
