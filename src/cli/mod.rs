//! The command line of the `sonarwall` binary: its options ([`args`]) and one handler per
//! subcommand ([`commands`]). `main` parses, dispatches and maps a [`Failure`] to an exit code.

pub mod args;
pub mod calibrate;
pub mod commands;
pub mod values;

/// Why a command failed, which decides the exit status.
pub enum Failure {
    /// Bad usage (exit 2).
    Usage(String),
    /// Unreadable input or failed output (exit 1).
    Input(String),
}
