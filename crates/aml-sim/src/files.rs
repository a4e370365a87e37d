//! Reading the files a user names, bounded: every read refuses what is not a regular file
//! (`/dev/zero`, a pipe, a directory) and what is larger than its kind allows, so a wrong
//! path is a clear error, never a read that does not end or eats the memory.

use std::io::Read;
use std::path::Path;

/// What a file holds, and so how large it may be.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FileKind {
    /// An AML program, world file, URDF or companion file: 16 MiB.
    Text,
    /// A collision mesh (STL or OBJ): 256 MiB.
    Mesh,
    /// A trace: 8 GiB (it is read whole; an hour of the palletizing task is under 100 MB).
    Trace,
}

impl FileKind {
    /// The most bytes a file of this kind may hold.
    pub fn cap(self) -> u64 {
        match self {
            FileKind::Text => 16 << 20,
            FileKind::Mesh => 256 << 20,
            FileKind::Trace => 8 << 30,
        }
    }

    fn what(self) -> &'static str {
        match self {
            FileKind::Text => "a program, world or robot file",
            FileKind::Mesh => "a mesh",
            FileKind::Trace => "a trace",
        }
    }
}

/// A size for people: `16 MiB`.
fn size(bytes: u64) -> String {
    match bytes {
        b if b >= 1 << 30 && b.is_multiple_of(1 << 30) => format!("{} GiB", b >> 30),
        b if b >= 1 << 20 && b.is_multiple_of(1 << 20) => format!("{} MiB", b >> 20),
        b => format!("{b} bytes"),
    }
}

/// The bytes of a file of `kind`, or why not (a sentence, without the path).
pub fn read_bytes(path: &Path, kind: FileKind) -> Result<Vec<u8>, String> {
    let meta = std::fs::metadata(path).map_err(|e| e.to_string())?;
    if !meta.is_file() {
        let what = if meta.is_dir() { "a folder" } else { "not a regular file" };
        return Err(format!("it is {what}"));
    }
    let cap = kind.cap();
    if meta.len() > cap {
        return Err(format!("it holds {} bytes, more than the {} {} may", meta.len(), size(cap), kind.what()));
    }
    let file = std::fs::File::open(path).map_err(|e| e.to_string())?;
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    // A file that grows while it is read stops at the cap too.
    file.take(cap + 1).read_to_end(&mut bytes).map_err(|e| e.to_string())?;
    if bytes.len() as u64 > cap {
        return Err(format!("it grew past the {} {} may hold while it was read", size(cap), kind.what()));
    }
    Ok(bytes)
}

/// The text of a file of `kind` (UTF-8), or why not.
pub fn read_text(path: &Path, kind: FileKind) -> Result<String, String> {
    String::from_utf8(read_bytes(path, kind)?).map_err(|_| "it is not UTF-8 text".to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn what_is_not_a_regular_file_or_too_large_is_refused() {
        assert_eq!(read_text(Path::new("/dev/zero"), FileKind::Text), Err("it is not a regular file".to_string()));
        assert_eq!(read_text(Path::new("/"), FileKind::Text), Err("it is a folder".to_string()));
        let dir = std::env::temp_dir().join(format!("aml-files-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("{e}"));
        let big = dir.join("big.aml");
        let file = std::fs::File::create(&big).unwrap_or_else(|e| panic!("{e}"));
        file.set_len((16 << 20) + 1).unwrap_or_else(|e| panic!("{e}"));
        let refused = read_text(&big, FileKind::Text);
        assert_eq!(
            refused,
            Err("it holds 16777217 bytes, more than the 16 MiB a program, world or robot file may".to_string())
        );
        std::fs::write(&big, b"X = 1;").unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(read_text(&big, FileKind::Text), Ok("X = 1;".to_string()));
        std::fs::write(&big, [0xff, 0xfe]).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(read_text(&big, FileKind::Text), Err("it is not UTF-8 text".to_string()));
        assert!(read_text(&dir.join("missing"), FileKind::Text).is_err());
        let _ = std::fs::remove_dir_all(&dir);
    }
}
