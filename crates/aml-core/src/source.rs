//! Source text and positions in it.
//!
//! Every node of the syntax tree and every compiled instruction carries a [`Span`] of byte
//! offsets into one source; a [`FileId`] says which source. Offsets are turned into a line
//! and column only when something is shown to a user ([`SourceMap::line_col`]), so the hot
//! paths of the lexer, parser and evaluator never count lines.

use std::sync::Arc;

/// A half-open range of byte offsets `[start, end)` into one source text.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct Span {
    /// Byte offset of the first character.
    pub start: u32,
    /// Byte offset one past the last character.
    pub end: u32,
}

impl Span {
    /// A span from `start` to `end` (byte offsets).
    pub fn new(start: u32, end: u32) -> Span {
        Span { start, end }
    }

    /// The smallest span covering both `self` and `other`.
    pub fn to(self, other: Span) -> Span {
        Span { start: self.start.min(other.start), end: self.end.max(other.end) }
    }

    /// The byte range, for slicing the source text.
    pub fn range(self) -> std::ops::Range<usize> {
        self.start as usize..self.end as usize
    }
}

/// Identifies one source held by a [`SourceMap`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct FileId(pub u32);

/// A source position resolved for display: 1-based line and column (in characters).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LineCol {
    /// 1-based line number.
    pub line: u32,
    /// 1-based column, counted in characters.
    pub column: u32,
}

/// One source text with its display name (a file path, `<repl>`, `<prelude>`, ...).
#[derive(Debug)]
pub struct Source {
    /// The name shown in error messages.
    pub name: String,
    /// The full text.
    pub text: Arc<str>,
    /// Byte offset of the start of each line, for line/column lookups.
    line_starts: Vec<u32>,
}

impl Source {
    fn new(name: String, text: Arc<str>) -> Source {
        let mut line_starts = vec![0];
        for (idx, byte) in text.bytes().enumerate() {
            if byte == b'\n' {
                line_starts.push(idx as u32 + 1);
            }
        }
        Source { name, text, line_starts }
    }

    /// The 1-based line and column of a byte offset (clamped to the text).
    pub fn line_col(&self, offset: u32) -> LineCol {
        let offset = offset.min(self.text.len() as u32);
        let line_idx = match self.line_starts.binary_search(&offset) {
            Ok(idx) => idx,
            Err(idx) => idx - 1,
        };
        let line_start = self.line_starts[line_idx] as usize;
        let column = self.text.get(line_start..offset as usize).map_or(0, |s| s.chars().count());
        LineCol { line: line_idx as u32 + 1, column: column as u32 + 1 }
    }

    /// The text of the 1-based `line`, without its newline.
    pub fn line_text(&self, line: u32) -> &str {
        let idx = (line as usize).saturating_sub(1);
        let Some(&start) = self.line_starts.get(idx) else {
            return "";
        };
        let end = self.line_starts.get(idx + 1).map_or(self.text.len(), |&e| e as usize);
        self.text.get(start as usize..end).unwrap_or("").trim_end_matches(['\n', '\r'])
    }
}

/// All sources an interpreter has loaded, so errors can point into any of them.
#[derive(Debug, Default)]
pub struct SourceMap {
    sources: Vec<Source>,
}

impl SourceMap {
    /// Adds a source and returns its id.
    pub fn add(&mut self, name: impl Into<String>, text: impl Into<Arc<str>>) -> FileId {
        self.sources.push(Source::new(name.into(), text.into()));
        FileId(self.sources.len() as u32 - 1)
    }

    /// The source with this id, if there is one.
    pub fn get(&self, file: FileId) -> Option<&Source> {
        self.sources.get(file.0 as usize)
    }

    /// The display name of a source (`?` for an unknown id).
    pub fn name(&self, file: FileId) -> &str {
        self.get(file).map_or("?", |s| s.name.as_str())
    }

    /// The line and column of a byte offset in a source.
    pub fn line_col(&self, file: FileId, offset: u32) -> LineCol {
        self.get(file).map_or(LineCol { line: 0, column: 0 }, |s| s.line_col(offset))
    }

    /// The source text a span covers (empty for an unknown id or a bad span).
    pub fn snippet(&self, file: FileId, span: Span) -> &str {
        self.get(file).and_then(|s| s.text.get(span.range())).unwrap_or("")
    }

    /// Iterates over every source with its id.
    pub fn iter(&self) -> impl Iterator<Item = (FileId, &Source)> {
        self.sources.iter().enumerate().map(|(idx, s)| (FileId(idx as u32), s))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_col_counts_characters_from_one() {
        let mut map = SourceMap::default();
        let file = map.add("t", "ab\ncdé\nf");
        assert_eq!(map.line_col(file, 0), LineCol { line: 1, column: 1 });
        assert_eq!(map.line_col(file, 3), LineCol { line: 2, column: 1 });
        // 'é' is two bytes; 'f' follows the newline after it.
        assert_eq!(map.line_col(file, 8), LineCol { line: 3, column: 1 });
        assert_eq!(map.line_col(file, 7), LineCol { line: 2, column: 4 });
        assert_eq!(map.get(file).map(|s| s.line_text(2)), Some("cdé"));
    }
}
