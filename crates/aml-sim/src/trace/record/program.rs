//! What the program says in a trace: its events on `/program` (statements, calls, returns,
//! the error that ended it) and its output and errors on `/log`, each placed at the
//! statement running. The two a program sends at every statement are encoded by hand.

use super::Recorder;
use crate::trace::messages::{ErrorEventJson, LOG_ERROR, LOG_INFO, LogJson, Program, StackJson, time};
use crate::trace::writer::Event;
use crate::trace::{Channel, Encoding, proto};
use aml_core::eval::ProgramEvent;
use serde::Serialize;

/// The longest statement text a program event carries (characters).
const MAX_TEXT: usize = 400;

/// `text`'s first `n` characters (a text of at most `n` bytes is not walked: a statement
/// event's text was walked character by character twice a statement, a third of what a
/// traced program's thread did).
fn at_most(text: &str, n: usize) -> &str {
    if text.len() <= n {
        return text;
    }
    match text.char_indices().nth(n) {
        Some((cut, _)) => &text[..cut],
        None => text,
    }
}

impl Recorder {
    /// A program event, at the simulation's time now.
    pub(super) fn program_event(&mut self, event: &ProgramEvent<'_>) {
        if event.kind == aml_core::eval::ProgramEventKind::StatementStart {
            self.statement.0.clear();
            self.statement.0.push_str(event.file);
            self.statement.1 = event.at.line;
        }
        let text = at_most(event.text, MAX_TEXT);
        let message = Program {
            event: event.kind.name(),
            file: event.file,
            line: event.at.line,
            column: event.at.column,
            text,
            depth: event.depth,
            subr: event.subr,
            branch: event.branch,
        };
        // Two a statement, when a program computes: in protobuf, encoded here by hand, not
        // made JSON here and parsed into a dynamic message on the writer thread (which took
        // 7 us a message there, so that a traced loop waited for the writer).
        self.write_by_hand(Channel::Program, &message, proto::program_event);
    }

    /// Program output (`DISPLAY`): one `/log` line per line of text, at level INFO.
    pub(super) fn output(&mut self, text: &str) {
        self.partial_line.push_str(text);
        while let Some(end) = self.partial_line.find('\n') {
            let line: String = self.partial_line.drain(..=end).collect();
            self.log_line(LOG_INFO, line.trim_end_matches('\n'));
        }
    }

    /// A line of `/log` at `level` (2 INFO, 3 WARNING, 4 ERROR), placed at the statement
    /// running now.
    pub(super) fn log_line(&mut self, level: u8, message: &str) {
        let (file, line) = std::mem::take(&mut self.statement);
        let log = LogJson { timestamp: time(self.now_ns), level, message, name: "aml", file: &file, line };
        self.write_by_hand(Channel::Log, &log, proto::log_line);
        self.statement = (file, line);
    }

    /// An error that ended the run (or anything else worth an ERROR line).
    pub(super) fn error(&mut self, message: &str) {
        if !self.partial_line.is_empty() {
            let rest = std::mem::take(&mut self.partial_line);
            self.log_line(LOG_INFO, &rest);
        }
        self.log_line(LOG_ERROR, message);
    }

    /// An uncaught runtime error as a `/program` event of kind `error`, in its parts.
    pub(super) fn uncaught(
        &mut self,
        error: &aml_core::diagnostics::RuntimeError,
        sources: &aml_core::source::SourceMap,
    ) {
        let place = |location: &aml_core::diagnostics::Location| {
            let at = sources.line_col(location.file, location.span.start);
            (sources.name(location.file), at.line, at.column)
        };
        let (file, line, column) = error.location.as_ref().map_or(("", 0, 0), place);
        let text = error.location.as_ref().map_or("", |l| sources.snippet(l.file, l.span));
        let text = at_most(text, MAX_TEXT);
        let stack: Vec<StackJson<'_>> = error
            .stack
            .iter()
            .map(|entry| {
                let (file, line, column) = place(&entry.location);
                StackJson { subr: &entry.subr, file, line, column }
            })
            .collect();
        let message = ErrorEventJson {
            at: Program {
                event: "error",
                file,
                line: line.max(1),
                column: column.max(1),
                text,
                depth: stack.len().saturating_sub(1),
                subr: error.stack.first().map_or("<top level>", |e| e.subr.as_str()),
                branch: 0,
            },
            kind: error.kind.code(),
            message: &error.message,
            stack,
        };
        self.write(Channel::Program, &message);
    }

    /// Queues a message the run sends at every statement: in protobuf, encoded here by
    /// `encode` (`proto.rs`'s hand encoders, which tests hold to the descriptor's bytes),
    /// else in its JSON shape as every other message.
    fn write_by_hand<T: Serialize>(&mut self, channel: Channel, message: &T, encode: fn(&T) -> Vec<u8>) {
        match self.encoding {
            Encoding::Protobuf if self.sender.is_some() => {
                let data = encode(message);
                self.send(Event::Message { channel, ns: self.now_ns, data, encoded: true });
            }
            _ => self.write(channel, message),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::at_most;

    /// A text is cut at a character count, not a byte count, whether or not it is walked.
    #[test]
    fn a_text_is_cut_at_its_characters() {
        assert_eq!(at_most("abc", 3), "abc");
        assert_eq!(at_most("abcd", 3), "abc");
        assert_eq!(at_most("", 3), "");
        // Four characters in eight bytes: longer than 3 bytes, not than 4 characters.
        assert_eq!(at_most("éüöä", 4), "éüöä");
        assert_eq!(at_most("éüöä", 3), "éüö");
        assert_eq!(at_most("aé", 1), "a");
    }
}
