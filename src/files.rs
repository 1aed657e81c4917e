//! File output that never leaves a half-written file behind.

use std::path::Path;

use crate::error::{Error, Result};

/// Write `text` to `out` through a temporary file in the same directory, then rename, so a
/// reader sees either the old file or the whole new one.
pub fn write_atomically(out: &Path, text: &str) -> Result<()> {
    let io = |e: std::io::Error| Error::Io {
        path: out.display().to_string(),
        reason: e.to_string(),
    };
    if let Some(dir) = out.parent() {
        if !dir.as_os_str().is_empty() {
            std::fs::create_dir_all(dir).map_err(io)?;
        }
    }
    let mut tmp = out.as_os_str().to_owned();
    tmp.push(format!(".tmp{}", std::process::id()));
    let tmp = std::path::PathBuf::from(tmp);
    std::fs::write(&tmp, text).map_err(io)?;
    std::fs::rename(&tmp, out).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        io(e)
    })
}

/// Read a text file; `hint` (what to do when it is missing) is appended to the I/O error.
pub fn read_to_string(path: &Path, hint: &str) -> Result<String> {
    std::fs::read_to_string(path).map_err(|e| Error::Io {
        path: path.display().to_string(),
        reason: if hint.is_empty() {
            e.to_string()
        } else {
            format!("{e} ({hint})")
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn atomic_write_replaces_and_leaves_no_temporary() {
        let dir = std::env::temp_dir().join(format!("hyperlpv-files-{}", std::process::id()));
        let out = dir.join("sub").join("f.txt");
        write_atomically(&out, "one").unwrap();
        write_atomically(&out, "two").unwrap();
        assert_eq!(read_to_string(&out, "").unwrap(), "two");
        let names: Vec<_> = std::fs::read_dir(out.parent().unwrap())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names.len(), 1, "{names:?}");
        let e = read_to_string(&dir.join("missing"), "run X first").unwrap_err();
        assert!(e.to_string().contains("run X first"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
