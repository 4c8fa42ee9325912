//! The `fmuResourceLocation` of `fmi2Instantiate`: a `file:` URI (FMI 2.0,
//! section 2.1.6) decoded into a path of the platform the library runs on.
//!
//! RFC 8089 (The "file" URI Scheme), section 2 and appendix E:
//! - POSIX: `file:///path`, `file:/path`, `file://localhost/path` name `/path`.
//! - Windows: the drive letter follows the third slash, `file:///C:/dir` names
//!   `C:\dir` (also `file:/C:/dir`, `file://localhost/C:/dir`, the legacy
//!   `C|`, and `file://C:/dir` as some importers write it); a host names a UNC
//!   share, `file://host/share/dir` and `file:////host/share/dir` name
//!   `\\host\share\dir`.
//!
//! Percent-escapes are decoded in both (`%20` is a space); the decoded path
//! must be UTF-8. The rules of both platforms are plain functions of the text,
//! so both are tested on either platform.

use std::path::PathBuf;

/// Whose path rules apply.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Platform {
    Posix,
    Windows,
}

impl Platform {
    /// The platform this library was compiled for.
    pub const HOST: Platform = if cfg!(windows) { Platform::Windows } else { Platform::Posix };
}

/// The directory a resource URI names, by the rules of the running platform.
pub fn resource_path(uri: &str) -> Result<PathBuf, String> {
    decode(uri, Platform::HOST).map(PathBuf::from)
}

/// The path a `file:` URI names on `platform`, as text.
pub fn decode(uri: &str, platform: Platform) -> Result<String, String> {
    let scheme = uri.get(..5).filter(|s| s.eq_ignore_ascii_case("file:"));
    let rest = scheme.map(|_| &uri[5..]).ok_or_else(|| format!("resourceLocation `{uri}` is not a file: URI"))?;
    let unescaped = unescape(rest).map_err(|why| format!("resourceLocation `{uri}` {why}"))?;
    match platform {
        Platform::Posix => posix(&unescaped),
        Platform::Windows => windows(&unescaped),
    }
    .map_err(|why| format!("resourceLocation `{uri}` {why}"))
}

/// `rest` (after `file:`) as (authority, path): `//host/path` or `/path`.
fn split_authority(rest: &str) -> (Option<&str>, &str) {
    match rest.strip_prefix("//") {
        Some(r) => match r.find('/') {
            Some(slash) => (Some(&r[..slash]), &r[slash..]),
            None => (Some(r), ""),
        },
        None => (None, rest),
    }
}

fn posix(rest: &str) -> Result<String, String> {
    let (host, path) = split_authority(rest);
    if let Some(h) = host.filter(|h| !h.is_empty() && !h.eq_ignore_ascii_case("localhost")) {
        return Err(format!("names a remote host `{h}`"));
    }
    if path.is_empty() {
        return Err("has no path".into());
    }
    if !path.starts_with('/') {
        return Err("is not an absolute path".into());
    }
    Ok(path.to_string())
}

/// `C:` or the legacy `C|` at the start of `s`.
fn drive(s: &str) -> Option<char> {
    let b = s.as_bytes();
    let letter = *b.first()?;
    (letter.is_ascii_alphabetic() && matches!(b.get(1), Some(b':' | b'|')) && matches!(b.get(2), None | Some(b'/')))
        .then_some(letter as char)
}

fn windows(rest: &str) -> Result<String, String> {
    let (host, path) = split_authority(rest);
    let local = match host {
        None => true,
        Some(h) => h.is_empty() || h.eq_ignore_ascii_case("localhost"),
    };
    // file://C:/dir: the drive where the host should be
    if let Some(d) = host.and_then(drive) {
        return Ok(format!("{d}:{}", backslashes(path_or_root(path))));
    }
    if local {
        let p = path.strip_prefix('/').ok_or("has no path")?;
        if let Some(d) = drive(p) {
            return Ok(format!("{d}:{}", backslashes(path_or_root(&p[2..]))));
        }
        // file:////host/share: a UNC path in the path part
        if let Some(unc) = p.strip_prefix('/') {
            return unc_path(unc);
        }
        return Err("has no drive letter (a Windows path is file:///C:/dir or file://host/share/dir)".into());
    }
    let h = host.unwrap_or_default();
    unc_path(&format!("{h}{path}"))
}

fn path_or_root(p: &str) -> &str {
    if p.is_empty() {
        "/"
    } else {
        p
    }
}

/// `host/share/dir` as `\\host\share\dir`.
fn unc_path(s: &str) -> Result<String, String> {
    let mut parts = s.splitn(3, '/');
    let host = parts.next().unwrap_or_default();
    let share = parts.next().unwrap_or_default();
    if host.is_empty() || share.is_empty() {
        return Err("names a UNC path without a host and a share".into());
    }
    Ok(format!("\\\\{}", backslashes(s)))
}

fn backslashes(p: &str) -> String {
    p.replace('/', "\\")
}

/// Percent-decoding (RFC 3986, section 2.1); the result must be UTF-8.
fn unescape(s: &str) -> Result<String, String> {
    let bytes = s.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = s.get(i + 1..i + 3).ok_or("has a broken %-escape")?;
            let v = u8::from_str_radix(hex, 16).map_err(|_| format!("has a broken %-escape `%{hex}`"))?;
            out.push(v);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    let text = String::from_utf8(out).map_err(|_| "is not UTF-8 after decoding")?;
    if text.contains('\0') {
        return Err("contains a NUL character".into());
    }
    Ok(text)
}

#[cfg(test)]
mod tests {
    use super::{decode, Platform::*};

    #[test]
    fn posix_uris() {
        assert_eq!(decode("file:///tmp/a%20b/res", Posix).unwrap(), "/tmp/a b/res");
        assert_eq!(decode("file:/tmp/x", Posix).unwrap(), "/tmp/x");
        assert_eq!(decode("file://localhost/tmp/x", Posix).unwrap(), "/tmp/x");
        assert_eq!(decode("FILE:///tmp/x", Posix).unwrap(), "/tmp/x");
        for bad in
            ["http://x/y", "file://server/share", "file:///tmp/%zz", "file:///tmp/%4", "file:tmp", "file://", "x"]
        {
            assert!(decode(bad, Posix).is_err(), "{bad}");
        }
    }

    #[test]
    fn windows_uris() {
        let ok = [
            ("file:///C:/Users/a%20b/fmu/resources", r"C:\Users\a b\fmu\resources"),
            ("file:/C:/x", r"C:\x"),
            ("file://localhost/D:/x/y", r"D:\x\y"),
            ("file:///c|/x", r"c:\x"),
            ("file://C:/x", r"C:\x"),
            ("file:///Z:/", r"Z:\"),
            ("file:///Z:", r"Z:\"),
            ("file://server/share/dir", r"\\server\share\dir"),
            ("file:////server/share/dir", r"\\server\share\dir"),
            ("file:///C:/%E2%82%AC", "C:\\\u{20ac}"),
        ];
        for (uri, path) in ok {
            assert_eq!(decode(uri, Windows).as_deref(), Ok(path), "{uri}");
        }
        for bad in ["file:///tmp/x", "file://server", "file://server/", "file:///C:/%ff", "file:///C:/%00", "file:"] {
            assert!(decode(bad, Windows).is_err(), "{bad}");
        }
    }

    /// No text makes either decoder panic, and what decodes is a path of its platform.
    #[test]
    fn any_text_decodes_or_errs() {
        let pieces = ["file:", "/", "//", "C:", "c|", "%", "%2", "%20", "%ff", "localhost", "host", "\\", "é", ":", ""];
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        for _ in 0..20_000 {
            let mut uri = String::new();
            for _ in 0..6 {
                seed ^= seed << 13;
                seed ^= seed >> 7;
                seed ^= seed << 17;
                uri.push_str(pieces[(seed % pieces.len() as u64) as usize]);
            }
            if let Ok(p) = decode(&uri, Posix) {
                assert!(p.starts_with('/'), "{uri} -> {p}");
            }
            if let Ok(p) = decode(&uri, Windows) {
                let b = p.as_bytes();
                assert!(p.starts_with(r"\\") || (b[0].is_ascii_alphabetic() && b[1] == b':'), "{uri} -> {p}");
            }
        }
    }
}
