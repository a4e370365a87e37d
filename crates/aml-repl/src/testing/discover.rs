//! Finding test files: the files named, and every `*.aml` below a directory that defines a
//! `TEST_` subroutine (and every `*.al` with a `TEST_` procedure).

use aml_core::eval::Lang;
use std::path::{Path, PathBuf};

/// Test files under `path`: the file itself, or every `*.aml` below a directory that
/// defines a `TEST_` subroutine, or looks as if it meant to and does not parse (hidden
/// directories and `target` are skipped).
pub(super) fn discover(path: &Path, found: &mut Vec<PathBuf>) -> Result<(), String> {
    let meta = std::fs::metadata(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    if meta.is_file() {
        found.push(path.to_path_buf());
        return Ok(());
    }
    let mut entries: Vec<PathBuf> = std::fs::read_dir(path)
        .map_err(|e| format!("cannot read {}: {e}", path.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .collect();
    entries.sort();
    for entry in entries {
        let name = entry.file_name().map(|n| n.to_string_lossy().to_string()).unwrap_or_default();
        if entry.is_dir() {
            if !name.starts_with('.') && name != "target" {
                discover(&entry, found)?;
            }
        } else if (name.ends_with(".aml") || name.ends_with(".al"))
            && let Ok(text) = aml_sim::files::read_text(&entry, aml_sim::files::FileKind::Text)
            && is_test_file(&text, Lang::of_path(&entry))
        {
            found.push(entry);
        }
    }
    Ok(())
}

/// Whether a file's text defines a `TEST_` subroutine; one that does not parse, when a line
/// starts like one (`TEST_NAME:`), so that its syntax errors are reported rather than the
/// file passed over.
fn is_test_file(text: &str, lang: Lang) -> bool {
    let outline = super::directives::outline(text, lang);
    !outline.tests.is_empty()
        || (!outline.errors.is_empty()
            && text.lines().any(|line| {
                let line = line.trim_start();
                match lang {
                    Lang::Aml => {
                        line.starts_with("TEST_")
                            && line
                                .split_once(':')
                                .is_some_and(|(name, _)| name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_'))
                    }
                    Lang::Al => line.to_ascii_uppercase().starts_with("PROCEDURE TEST_"),
                }
            }))
}
