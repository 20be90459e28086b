//! The `deorbit` command-line tool: every verb prints one clear line and exits non-zero on error.

mod cli;

fn main() {
    if let Err(e) = cli::run() {
        let msg = format!("{e:#}").replace('\n', " ");
        eprintln!("error: {msg}");
        std::process::exit(1);
    }
}
