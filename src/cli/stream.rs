//! The JSON-lines loop of `wmr eval` and `wmr odometry` (docs/model.md §9, §11): exactly one
//! output line per input line, in order, flushed as soon as answered; a line that is not UTF-8,
//! blank, or refused by the command is answered with `{"line": k, "error": "..."}`.
//! Lines that arrive together are answered together, on several threads where the
//! answers are independent, and written in order. A line longer than [`MAX_LINE`] bytes
//! is answered with an error as soon as it passes the bound, and the rest of it is dropped
//! unread into memory (see [`read`]).

pub mod fields;
mod read;

use std::io::{self, Write};
use std::num::NonZeroUsize;

use read::{Line, Lines, MAX_LINE};

use wmr::parallel::map_in_order;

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

/// The most lines answered together: every complete line already read, up to this.
const BATCH: usize = 4096;

/// The answer to input line `number`: `answer(number, text)` for a trimmed, non-blank
/// UTF-8 line, else an error line worded by `message`.
fn answer_line(
    number: usize,
    line: &Line,
    answer: impl FnOnce(usize, &str) -> Result<String, String>,
    message: impl Fn(usize, &str) -> String,
) -> String {
    let result = match line {
        Line::TooLong => Err(format!(
            "line longer than {MAX_LINE} bytes (the most a line may hold); the rest of it is skipped"
        )),
        Line::Text(bytes) => match std::str::from_utf8(bytes) {
            Err(e) => Err(format!("not UTF-8 text: {e}")),
            Ok(t) if t.trim().is_empty() => Err("blank line".to_string()),
            Ok(t) => answer(number, t.trim()),
        },
    };
    result.unwrap_or_else(|e| error_line(number, &message(number, &e)))
}

/// Answers every line of standard input on standard output: `answer(number, text)` gives
/// the JSON of a trimmed, non-blank line or why it has none; `message(number, text)` words
/// an error (e.g. with the line number in front). A read or write error ends the stream
/// with an error, so a closed pipe is a non-zero exit.
pub fn json_lines(
    mut answer: impl FnMut(usize, &str) -> Result<String, String>,
    message: impl Fn(usize, &str) -> String,
) -> anyhow::Result<()> {
    batches(|first, lines| {
        let mut text = String::new();
        for (k, line) in lines.iter().enumerate() {
            text.push_str(&answer_line(first + k, line, &mut answer, &message));
            text.push('\n');
        }
        vec![text]
    })
}

/// [`json_lines`] for answers that depend on their line alone, on up to `threads` threads:
/// the lines already read are answered together (each thread with a state of its own from
/// `init`, e.g. evaluation buffers) and written in input order, so the output is the
/// serial one byte for byte. A line typed on its own is still answered at once.
pub fn json_lines_parallel<S>(
    threads: NonZeroUsize,
    init: impl Fn() -> S + Sync,
    answer: impl Fn(&mut S, usize, &str) -> Result<String, String> + Sync,
    message: impl Fn(usize, &str) -> String + Sync,
) -> anyhow::Result<()> {
    batches(|first, lines| {
        // One contiguous run of lines per thread, answered into one text.
        let per_thread = lines.len().div_ceil(threads.get());
        let runs: Vec<(usize, &[Line])> = lines
            .chunks(per_thread)
            .enumerate()
            .map(|(k, run)| (first + k * per_thread, run))
            .collect();
        map_in_order(&runs, threads, &init, |state, &(number, run)| {
            let mut text = String::new();
            for (k, line) in run.iter().enumerate() {
                let n = number + k;
                text.push_str(&answer_line(n, line, |n, t| answer(state, n, t), &message));
                text.push('\n');
            }
            text
        })
    })
}

/// The loop of both: reads one line (waiting for it), then every further complete line
/// already buffered (up to [`BATCH`]); `answer(first_number, lines)` gives the output of
/// those lines as texts of whole lines; writes them and flushes; until the end of the input.
/// A line over the bound ends its batch, so that its error is written at once. At most
/// [`MAX_LINE`] bytes of one line and the reader's buffer are held at a time (the lines
/// after the first of a batch all lie in that buffer).
fn batches(mut answer: impl FnMut(usize, &[Line]) -> Vec<String>) -> anyhow::Result<()> {
    let stdin = io::stdin();
    let mut input = Lines::new(
        io::BufReader::with_capacity(1 << 16, stdin.lock()),
        MAX_LINE,
    );
    let stdout = io::stdout();
    let mut output = io::BufWriter::new(stdout.lock());
    let mut lines: Vec<Line> = Vec::new();
    let mut number = 0usize;
    loop {
        lines.clear();
        while let Some(line) = input
            .next_line()
            .map_err(|e| anyhow::anyhow!("cannot read standard input: {e}"))?
        {
            let too_long = line == Line::TooLong;
            lines.push(line);
            // Only a complete line in the buffer can be read without waiting.
            if too_long || lines.len() == BATCH || !input.line_waiting() {
                break;
            }
        }
        if lines.is_empty() {
            return Ok(());
        }
        for text in answer(number + 1, &lines) {
            output
                .write_all(text.as_bytes())
                .map_err(|e| anyhow::anyhow!("cannot write standard output: {e}"))?;
        }
        output
            .flush()
            .map_err(|e| anyhow::anyhow!("cannot write standard output: {e}"))?;
        number += lines.len();
    }
}
