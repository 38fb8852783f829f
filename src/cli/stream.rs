//! The JSON-lines loop of `wmr eval` and `wmr odometry` (docs/model.md §9, §11): exactly one
//! output line per input line, in order, each flushed at once; a line that is not UTF-8,
//! blank, or refused by the command is answered with `{"line": k, "error": "..."}`.

use std::io::{self, BufRead, Write};

use serde::Serialize;

/// An error line.
#[derive(Serialize)]
struct ErrorLine<'a> {
    line: usize,
    error: &'a str,
}

/// `{"line": number, "error": message}`.
fn error_line(number: usize, message: &str) -> String {
    serde_json::to_string(&ErrorLine {
        line: number,
        error: message,
    })
    .unwrap_or_else(|_| format!("{{\"line\": {number}, \"error\": \"cannot write the error\"}}"))
}

/// Answers every line of standard input on standard output: `answer(number, text)` gives
/// the JSON of a trimmed, non-blank line or why it has none; `message(number, text)` words
/// an error (e.g. with the line number in front). A read or write error ends the stream
/// with an error, so a closed pipe is a non-zero exit.
pub fn json_lines(
    mut answer: impl FnMut(usize, &str) -> Result<String, String>,
    message: impl Fn(usize, &str) -> String,
) -> Result<(), String> {
    let stdin = io::stdin();
    let mut input = stdin.lock();
    let stdout = io::stdout();
    let mut output = io::BufWriter::new(stdout.lock());
    let mut buf = Vec::new();
    let mut number = 0usize;
    loop {
        buf.clear();
        let read = input
            .read_until(b'\n', &mut buf)
            .map_err(|e| format!("cannot read standard input: {e}"))?;
        if read == 0 {
            return Ok(());
        }
        number += 1;
        let result = match std::str::from_utf8(&buf) {
            Err(e) => Err(format!("not UTF-8 text: {e}")),
            Ok(t) if t.trim().is_empty() => Err("blank line".to_string()),
            Ok(t) => answer(number, t.trim()),
        };
        let line = result.unwrap_or_else(|e| error_line(number, &message(number, &e)));
        writeln!(output, "{line}")
            .and_then(|()| output.flush())
            .map_err(|e| format!("cannot write standard output: {e}"))?;
    }
}
