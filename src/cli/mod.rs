//! The command line of the `sonarwall` binary: its options ([`args`]) and one handler per
//! subcommand ([`commands`]). `main` parses, dispatches and maps a [`Failure`] to an exit code.

pub mod args;
pub mod calibrate;
pub mod commands;
pub mod follow;
pub mod inputs;
pub mod values;

/// Why a command failed, which decides the exit status.
pub enum Failure {
    /// Bad usage (exit 2).
    Usage(String),
    /// Unreadable input or failed output (exit 1).
    Input(String),
}

/// `text` safe to print: every control character but the line break is written as its escape
/// (`\u{1b}`), so nothing a file or a network peer sent can drive the terminal (a TOML error
/// quotes the offending line; a sonar names itself in its discovery reply).
pub fn printable(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        if c.is_control() && c != '\n' {
            out.extend(c.escape_default());
        } else {
            out.push(c);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nothing_printed_can_drive_the_terminal() {
        let p = printable("a.toml: line 2\n\u{1b}]0;pwned\u{7}\u{1b}[31mred\r");
        assert!(!p.chars().any(|c| c.is_control() && c != '\n'), "{p:?}");
        assert!(p.contains("pwned") && p.contains('\n'));
    }
}
