//! The `delaycert` binary: everything lives in the library's `cli` module.
fn main() -> std::process::ExitCode {
    delaycert::cli::main()
}
