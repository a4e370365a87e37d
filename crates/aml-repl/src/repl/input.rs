//! How the REPL reads its entries: from a terminal through rustyline (completion of names
//! and `:` commands, a continuation line while the entry is not yet whole, history), or
//! piped, a line at a time, each entry at most 16 MiB.

use super::{COMMANDS, lang};
use rustyline::completion::{Completer, Pair};
use rustyline::error::ReadlineError;
use rustyline::highlight::Highlighter;
use rustyline::hint::Hinter;
use rustyline::history::DefaultHistory;
use rustyline::validate::{ValidationContext, ValidationResult, Validator};
use rustyline::{Context, Editor, Helper};
use std::io::{BufRead, Read as _};
use std::path::PathBuf;
use std::sync::{Arc, Mutex};

/// What reading the next entry gave.
pub(super) enum Read {
    Entry(String),
    /// Ctrl-C at the prompt.
    Interrupted,
    Eof,
    /// Input that cannot be read on (too long a line, not text): why.
    Refused(String),
}

/// Completion and multi-line input for rustyline.
pub(super) struct AmlHelper {
    /// Every name completion offers (refreshed before each prompt).
    names: Arc<Mutex<Vec<String>>>,
}

impl Completer for AmlHelper {
    type Candidate = Pair;

    fn complete(&self, line: &str, pos: usize, _ctx: &Context<'_>) -> rustyline::Result<(usize, Vec<Pair>)> {
        let before = &line[..pos];
        let start = before
            .rfind(|c: char| !(c.is_ascii_alphanumeric() || c == '_' || c == ':' || c == '$'))
            .map_or(0, |i| i + 1);
        let word = &before[start..];
        if word.is_empty() {
            return Ok((pos, Vec::new()));
        }
        let word_start = if word.starts_with('$') { start + 1 } else { start };
        let prefix = word.trim_start_matches('$').to_ascii_uppercase();
        let mut candidates: Vec<Pair> = if prefix.starts_with(':') {
            COMMANDS
                .iter()
                .filter(|(c, _)| c.starts_with(&prefix.to_ascii_lowercase()))
                .map(|(c, _)| Pair { display: (*c).to_string(), replacement: (*c).to_string() })
                .collect()
        } else {
            let names = self.names.lock().unwrap_or_else(|p| p.into_inner());
            names
                .iter()
                .filter(|n| n.starts_with(&prefix))
                .map(|n| Pair { display: n.clone(), replacement: n.clone() })
                .collect()
        };
        candidates.sort_by(|a, b| a.display.cmp(&b.display));
        candidates.dedup_by(|a, b| a.display == b.display);
        Ok((word_start, candidates))
    }
}

impl Hinter for AmlHelper {
    type Hint = String;
}

impl Highlighter for AmlHelper {}

impl Validator for AmlHelper {
    fn validate(&self, ctx: &mut ValidationContext<'_>) -> rustyline::Result<ValidationResult> {
        let input = ctx.input();
        if input.trim_start().starts_with(':') || input.trim().is_empty() || !lang().is_incomplete(input) {
            Ok(ValidationResult::Valid(None))
        } else {
            Ok(ValidationResult::Incomplete)
        }
    }
}

impl Helper for AmlHelper {}

/// Where entries come from.
pub(super) enum Input {
    Terminal {
        editor: Box<Editor<AmlHelper, DefaultHistory>>,
        history: Option<PathBuf>,
        names: Arc<Mutex<Vec<String>>>,
    },
    Piped {
        reader: std::io::BufReader<std::io::Stdin>,
        line_no: usize,
    },
}

/// The longest entry piped input may hold (as a program file may: 16 MiB).
const MAX_PIPED_ENTRY: u64 = 16 << 20;

/// The next line of piped input without its line break (`None` at the end), refused past
/// `MAX_PIPED_ENTRY` bytes: `/dev/zero` has no line breaks.
fn piped_line(reader: &mut std::io::BufReader<std::io::Stdin>) -> Option<Result<String, String>> {
    let mut bytes = Vec::new();
    match reader.by_ref().take(MAX_PIPED_ENTRY + 1).read_until(b'\n', &mut bytes) {
        Ok(0) => None,
        Ok(_) if bytes.len() as u64 > MAX_PIPED_ENTRY => {
            Some(Err(format!("a line of the input is longer than {} MiB; nothing more is read", MAX_PIPED_ENTRY >> 20)))
        }
        Ok(_) => {
            if bytes.last() == Some(&b'\n') {
                bytes.pop();
                if bytes.last() == Some(&b'\r') {
                    bytes.pop();
                }
            }
            Some(String::from_utf8(bytes).map_err(|_| "the input is not UTF-8 text; nothing more is read".to_string()))
        }
        Err(e) => Some(Err(format!("cannot read the input: {e}"))),
    }
}

impl Input {
    /// Piped input: standard input, read a line at a time.
    pub(super) fn piped() -> Input {
        Input::Piped { reader: std::io::BufReader::new(std::io::stdin()), line_no: 0 }
    }

    pub(super) fn read(&mut self, prompt: &str, names: &[String]) -> Read {
        match self {
            Input::Terminal { editor, history, names: shared } => {
                *shared.lock().unwrap_or_else(|p| p.into_inner()) = names.to_vec();
                match editor.readline(prompt) {
                    Ok(line) => {
                        if !line.trim().is_empty() {
                            let _ = editor.add_history_entry(line.as_str());
                            if let Some(path) = history {
                                let _ = editor.save_history(path);
                            }
                        }
                        Read::Entry(line + "\n")
                    }
                    Err(ReadlineError::Interrupted) => Read::Interrupted,
                    Err(_) => Read::Eof,
                }
            }
            Input::Piped { reader, line_no } => {
                let mut pending = String::new();
                loop {
                    let line = match piped_line(reader) {
                        Some(Ok(line)) => line,
                        Some(Err(why)) => return Read::Refused(why),
                        None => return if pending.trim().is_empty() { Read::Eof } else { Read::Entry(pending) },
                    };
                    *line_no += 1;
                    if (pending.len() + line.len()) as u64 > MAX_PIPED_ENTRY {
                        let cap = MAX_PIPED_ENTRY >> 20;
                        return Read::Refused(format!(
                            "an entry of the input is longer than {cap} MiB; nothing more is read"
                        ));
                    }
                    if pending.is_empty() && line.trim_start().starts_with(':') {
                        return Read::Entry(line + "\n");
                    }
                    pending.push_str(&line);
                    pending.push('\n');
                    if !lang().is_incomplete(&pending) {
                        return Read::Entry(pending);
                    }
                }
            }
        }
    }

    pub(super) fn interactive(&self) -> bool {
        matches!(self, Input::Terminal { .. })
    }

    /// Lines read so far (piped input), for source names that keep the stream's numbering.
    pub(super) fn line_no(&self) -> usize {
        match self {
            Input::Piped { line_no, .. } => *line_no,
            Input::Terminal { .. } => 0,
        }
    }
}

/// Terminal input: the line editor, with its history file loaded.
pub(super) fn terminal_input() -> Result<Input, String> {
    let config = rustyline::Config::builder().max_history_size(5000).map_err(|e| e.to_string())?.build();
    let names = Arc::new(Mutex::new(Vec::new()));
    let mut editor: Editor<AmlHelper, DefaultHistory> = Editor::with_config(config).map_err(|e| e.to_string())?;
    editor.set_helper(Some(AmlHelper { names: names.clone() }));
    let history = std::env::var_os("AML_HISTORY")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|home| PathBuf::from(home).join(".aml_history")));
    if let Some(path) = &history {
        let _ = editor.load_history(path);
    }
    Ok(Input::Terminal { editor: Box::new(editor), history, names })
}
