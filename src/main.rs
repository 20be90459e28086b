//! The `deorbit` command-line tool.
fn main() {}
