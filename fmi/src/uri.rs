//! `fmuResourceLocation` as a file URI (RFC 8089): `file:///abs/path`, `file:/abs/path` and
//! `file://localhost/abs/path`, percent-decoded.

use std::path::PathBuf;

/// Parse a file URI into a local path, or say why not.
pub fn file_uri_to_path(uri: &str) -> Result<PathBuf, String> {
    let rest = uri
        .strip_prefix("file:")
        .ok_or_else(|| format!("'{uri}' is not a file URI (expected file:///...)"))?;
    let path = if let Some(after) = rest.strip_prefix("//") {
        // authority: empty or localhost
        let slash = after
            .find('/')
            .ok_or_else(|| format!("'{uri}' has no path"))?;
        let host = &after[..slash];
        if !(host.is_empty() || host.eq_ignore_ascii_case("localhost")) {
            return Err(format!("'{uri}' names a remote host '{host}'"));
        }
        &after[slash..]
    } else if rest.starts_with('/') {
        rest
    } else {
        return Err(format!("'{uri}' has a relative path"));
    };
    let decoded = percent_decode(path)?;
    Ok(PathBuf::from(drive_path(&decoded, cfg!(windows))))
}

/// RFC 8089 Appendix E.2: on Windows `file:///C:/dir` names `C:/dir`, so the slash before a
/// drive letter is dropped there (the only platform-dependent rule of this crate).
fn drive_path(path: &str, windows: bool) -> &str {
    let b = path.as_bytes();
    if windows && b.len() >= 3 && b[0] == b'/' && b[1].is_ascii_alphabetic() && b[2] == b':' {
        &path[1..]
    } else {
        path
    }
}

fn percent_decode(s: &str) -> Result<String, String> {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' {
            let hex = b
                .get(i + 1..i + 3)
                .and_then(|h| std::str::from_utf8(h).ok())
                .and_then(|h| u8::from_str_radix(h, 16).ok())
                .ok_or_else(|| format!("bad percent escape in '{s}'"))?;
            out.push(hex);
            i += 3;
        } else {
            out.push(b[i]);
            i += 1;
        }
    }
    String::from_utf8(out).map_err(|_| format!("'{s}' does not decode to UTF-8"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn forms() {
        assert_eq!(
            file_uri_to_path("file:///tmp/a%20b/resources/").unwrap(),
            PathBuf::from("/tmp/a b/resources/")
        );
        assert_eq!(
            file_uri_to_path("file:/tmp/x").unwrap(),
            PathBuf::from("/tmp/x")
        );
        assert_eq!(
            file_uri_to_path("file://localhost/tmp/x").unwrap(),
            PathBuf::from("/tmp/x")
        );
        assert!(file_uri_to_path("/tmp/x").is_err());
        assert!(file_uri_to_path("file://server/tmp/x").is_err());
        assert!(file_uri_to_path("file:///tmp/%zz").is_err());
        assert!(file_uri_to_path("http://x/y").is_err());
    }

    #[test]
    fn windows_drive_letters() {
        assert_eq!(drive_path("/C:/Users/r", true), "C:/Users/r");
        assert_eq!(drive_path("/C:/Users/r", false), "/C:/Users/r");
        assert_eq!(drive_path("/tmp/x", true), "/tmp/x");
        assert_eq!(drive_path("/1:/x", true), "/1:/x");
    }
}
