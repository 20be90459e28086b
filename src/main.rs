//! The `deorbit` command-line tool: every verb prints one clear line and exits non-zero on error.

mod cli;

fn main() {
    if let Err(e) = cli::run() {
        let msg = format!("{e:#}").replace('\n', " ");
        let msg = cli::terminal_safe(&msg);
        eprintln!("error: {}", cli::excerpt(&msg, cli::MAX_ERROR));
        std::process::exit(1);
    }
}
