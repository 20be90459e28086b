//! The `deorbit` command-line tool: every verb prints one clear line and exits non-zero on error.

mod cli;

fn main() {
    // An interrupted run leaves its output folder as it was (no staging folder behind).
    if let Err(e) = deorbit::files::remove_staging_on_signal() {
        eprintln!("warning: cannot watch for SIGINT and SIGTERM: {e}");
    }
    if let Err(e) = cli::run() {
        let msg = format!("{e:#}").replace('\n', " ");
        let msg = cli::terminal_safe(&msg);
        eprintln!("error: {}", cli::excerpt(&msg, cli::MAX_ERROR));
        std::process::exit(1);
    }
}
