//! Standard output of every command: written with errors returned, never a panic, so a
//! closed or full output ends the command with one line on standard error and exit 1.

use std::io::{self, Write};

/// The message for a failed write to standard output.
pub fn stdout_error(e: impl std::fmt::Display) -> String {
    format!("cannot write standard output: {e}")
}

/// Writes `text` to standard output and flushes it.
pub fn out(text: &str) -> anyhow::Result<()> {
    let mut stdout = io::stdout().lock();
    stdout
        .write_all(text.as_bytes())
        .and_then(|()| stdout.flush())
        .map_err(|e| anyhow::anyhow!(stdout_error(e)))
}

/// Writes `text` and a newline to standard output and flushes it.
pub fn line(text: impl std::fmt::Display) -> anyhow::Result<()> {
    out(&format!("{text}\n"))
}

/// Writes a line to standard error, ignoring failure (there is nowhere left to say it).
pub fn err_line(text: impl std::fmt::Display) {
    let _ = writeln!(io::stderr().lock(), "{text}");
}

/// The one-line message for a panic raised by `print!` on a failed standard output or
/// error, if `payload` is one: `Some(Some(line))` to print, `Some(None)` for standard error
/// (nothing can be printed), `None` for any other panic.
pub fn print_panic_message(payload: &str) -> Option<Option<String>> {
    if let Some(reason) = payload.strip_prefix("failed printing to stdout: ") {
        return Some(Some(format!("error: {}", stdout_error(reason))));
    }
    payload
        .starts_with("failed printing to stderr")
        .then_some(None)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn print_panics_become_one_line() {
        assert_eq!(
            print_panic_message("failed printing to stdout: Broken pipe (os error 32)"),
            Some(Some(
                "error: cannot write standard output: Broken pipe (os error 32)".into()
            ))
        );
        assert_eq!(
            print_panic_message("failed printing to stderr: Broken pipe (os error 32)"),
            Some(None)
        );
        assert_eq!(print_panic_message("index out of bounds"), None);
    }
}
