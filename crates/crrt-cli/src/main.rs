//! The `crrt` binary.

fn main() {
    let mut stdout = std::io::stdout();
    let mut stderr = std::io::stderr();
    let code = crrt_cli::run_cli(std::env::args_os(), &mut stdout, &mut stderr);
    std::process::exit(code);
}
