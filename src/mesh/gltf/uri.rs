//! Where a glTF's URIs may lead: the folder rule (RELIABILITY.md, *glTF URIs*).
//!
//! A glTF names its external buffers and images by URI. Joined to the file's folder as they
//! stand, an absolute path or a `../..` would let a hostile file make axdeform read any file the
//! process can read, and the GLB writer would embed that file in its output: a service that
//! deforms uploaded assets would hand its own files to whoever uploads one. So a URI is one of
//!
//! - a `data:` URI (its bytes inside the document), or
//! - a relative path that, percent-decoded, stays inside the file's own folder: its `.` and `..`
//!   segments are walked and may never climb above the folder, and the file it names, once its
//!   links are followed, must still lie inside the folder.
//!
//! Everything else is refused, naming the URI: an absolute path (`/etc/passwd`, `//host/share`),
//! any scheme but `data:` (`file:`, `http:`), a backslash or a drive (`C:`), a NUL, bytes that are
//! not UTF-8 once decoded. A query or fragment (`?…`, `#…`) is not part of the file's name and
//! is dropped, as a browser would.

use std::path::{Path, PathBuf};

/// What a URI names, once it passed the rule.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Resolved {
    /// A `data:` URI's bytes and the media type it states (`None` where it states none).
    Data {
        /// The stated media type (`image/png`), if any.
        mime: Option<String>,
        /// The decoded bytes.
        bytes: Vec<u8>,
    },
    /// A file inside the folder (not yet known to exist: [`read_inside`] opens it).
    File(PathBuf),
}

/// Applies the rule to `uri`, found in a file whose folder is `folder`. The error says why the
/// URI is refused (the caller names the file and the JSON path).
pub fn resolve(folder: &Path, uri: &str) -> Result<Resolved, String> {
    if let Some(scheme) = scheme(uri) {
        if scheme.eq_ignore_ascii_case("data") {
            return data(&uri[scheme.len() + 1..]);
        }
        return Err(format!(
            "{uri:?}: the scheme {scheme:?} is not allowed (only data: URIs and relative paths inside the file's folder)"
        ));
    }
    // The file's name ends where a query or a fragment starts.
    let path = uri.split(['?', '#']).next().unwrap_or("");
    if path.is_empty() {
        return Err(format!("{uri:?}: an empty path names no file"));
    }
    if path.starts_with('/') {
        return Err(format!("{uri:?}: an absolute path is not allowed (only paths inside the file's folder)"));
    }
    let decoded = percent_decode(path).map_err(|e| format!("{uri:?}: {e}"))?;
    let decoded = String::from_utf8(decoded).map_err(|_| format!("{uri:?}: not UTF-8 once percent-decoded"))?;
    if decoded.contains('\0') {
        return Err(format!("{uri:?}: holds a NUL byte"));
    }
    if decoded.contains('\\') {
        return Err(format!("{uri:?}: a backslash is not a URI's separator (write /)"));
    }
    if decoded.starts_with('/') {
        return Err(format!("{uri:?}: an absolute path is not allowed (only paths inside the file's folder)"));
    }
    let mut parts: Vec<&str> = Vec::new();
    for segment in decoded.split('/') {
        match segment {
            "" | "." => {}
            ".." => {
                if parts.pop().is_none() {
                    return Err(format!("{uri:?}: climbs out of the file's folder"));
                }
            }
            s if s.contains(':') => {
                return Err(format!("{uri:?}: a drive or a colon in a name is not allowed ({s:?})"));
            }
            s => parts.push(s),
        }
    }
    if parts.is_empty() {
        return Err(format!("{uri:?}: names the folder itself, not a file"));
    }
    let mut file = folder_or_here(folder).to_path_buf();
    file.extend(parts);
    Ok(Resolved::File(file))
}

/// Reads `file` (from [`resolve`]), refusing it where its links lead it out of `folder`. The
/// error is the system's, or why the file is refused.
pub fn read_inside(folder: &Path, file: &Path) -> Result<Vec<u8>, String> {
    let real = real_inside(folder, file)?;
    std::fs::read(&real).map_err(|e| format!("{}: {e}", file.display()))
}

/// Where `file` really is, its links followed: refused unless that is inside `folder`.
pub fn real_inside(folder: &Path, file: &Path) -> Result<PathBuf, String> {
    let real_folder = std::fs::canonicalize(folder_or_here(folder)).map_err(|e| format!("its folder: {e}"))?;
    let real_file = std::fs::canonicalize(file).map_err(|e| format!("{}: {e}", file.display()))?;
    if !real_file.starts_with(&real_folder) {
        return Err(format!("{}: a link leads out of the file's folder (to {})", file.display(), real_file.display()));
    }
    Ok(real_file)
}

/// The media type an image's bytes are (PNG, JPEG, WebP, KTX2), read from their signature:
/// a file's name says nothing certain, and a wrong `mimeType` makes viewers refuse the image.
#[must_use]
pub fn image_mime(bytes: &[u8]) -> Option<&'static str> {
    const KTX2: [u8; 12] = [0xAB, b'K', b'T', b'X', b' ', b'2', b'0', 0xBB, b'\r', b'\n', 0x1A, b'\n'];
    if bytes.starts_with(&[0x89, b'P', b'N', b'G', b'\r', b'\n', 0x1A, b'\n']) {
        Some("image/png")
    } else if bytes.starts_with(&[0xFF, 0xD8, 0xFF]) {
        Some("image/jpeg")
    } else if bytes.len() >= 12 && &bytes[..4] == b"RIFF" && &bytes[8..12] == b"WEBP" {
        Some("image/webp")
    } else if bytes.starts_with(&KTX2) {
        Some("image/ktx2")
    } else {
        None
    }
}

fn folder_or_here(folder: &Path) -> &Path {
    if folder.as_os_str().is_empty() { Path::new(".") } else { folder }
}

/// The URI's scheme (RFC 3986: a letter, then letters, digits, `+`, `-`, `.`, ending in the
/// first `:`, which comes before any `/`, `?` or `#`), if it has one.
fn scheme(uri: &str) -> Option<&str> {
    let end = uri.find([':', '/', '?', '#'])?;
    if uri.as_bytes()[end] != b':' {
        return None;
    }
    let s = &uri[..end];
    let mut chars = s.chars();
    let first = chars.next()?;
    (first.is_ascii_alphabetic() && chars.all(|c| c.is_ascii_alphanumeric() || "+-.".contains(c))).then_some(s)
}

/// A `data:` URI's body (after `data:`): `[media type][;base64],payload`.
fn data(body: &str) -> Result<Resolved, String> {
    use base64::Engine as _;
    let (head, payload) = body.split_once(',').ok_or("a data URI needs a ',' before its payload")?;
    let (mime, base64) = match head.strip_suffix(";base64") {
        Some(m) => (m, true),
        None => (head, false),
    };
    let mime = mime.split(';').next().filter(|m| !m.is_empty()).map(str::to_owned);
    let bytes = if base64 {
        base64::engine::general_purpose::STANDARD.decode(payload).map_err(|e| format!("a data URI's base64: {e}"))?
    } else {
        percent_decode(payload).map_err(|e| format!("a data URI: {e}"))?
    };
    Ok(Resolved::Data { mime, bytes })
}

/// `%XX` escapes turned into their bytes.
fn percent_decode(s: &str) -> Result<Vec<u8>, String> {
    let bytes = s.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = bytes.get(i + 1..i + 3).and_then(|h| std::str::from_utf8(h).ok());
            let byte =
                hex.and_then(|h| u8::from_str_radix(h, 16).ok()).ok_or("a '%' not followed by two hex digits")?;
            out.push(byte);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn file(folder: &str, uri: &str) -> PathBuf {
        match resolve(Path::new(folder), uri) {
            Ok(Resolved::File(p)) => p,
            other => panic!("{uri}: {other:?}"),
        }
    }

    #[test]
    fn relative_paths_inside_the_folder_resolve_after_percent_decoding() {
        assert_eq!(file("/a/b", "mesh.bin"), Path::new("/a/b/mesh.bin"));
        assert_eq!(file("/a/b", "my%20mesh.bin"), Path::new("/a/b/my mesh.bin"));
        assert_eq!(file("/a/b", "./tex/../tex/c%C3%A9.png"), Path::new("/a/b/tex/cé.png"));
        assert_eq!(file("/a/b", "tex//wood.png?v=2#top"), Path::new("/a/b/tex/wood.png"));
        assert_eq!(file("", "mesh.bin"), Path::new("./mesh.bin"));
    }

    #[test]
    fn what_leaves_the_folder_is_refused_naming_the_uri() {
        for (uri, why) in [
            ("../secret.bin", "climbs out"),
            ("tex/../../secret.bin", "climbs out"),
            ("%2E%2E/secret.bin", "climbs out"),
            ("tex%2F..%2F..%2Fsecret.bin", "climbs out"),
            ("/etc/passwd", "absolute"),
            ("%2Fetc%2Fpasswd", "absolute"),
            ("//host/share/x.bin", "absolute"),
            ("file:///etc/passwd", "scheme \"file\""),
            ("https://example.com/x.bin", "scheme \"https\""),
            ("C:/Windows/x.bin", "scheme \"C\""),
            ("..\\secret.bin", "backslash"),
            ("a/C%3A/x.bin", "colon"),
            ("x%00.bin", "NUL"),
            ("x%ff.bin", "UTF-8"),
            ("x%2.bin", "hex digits"),
            ("", "empty"),
            ("tex/..", "folder itself"),
        ] {
            let e = resolve(Path::new("/a/b"), uri).expect_err(uri);
            assert!(e.contains(why), "{uri}: {e}");
            assert!(e.contains(&format!("{uri:?}")), "{uri}: {e}");
        }
    }

    #[test]
    fn data_uris_decode_base64_and_percent_payloads() {
        let r = resolve(Path::new("."), "data:application/octet-stream;base64,AAEC").unwrap();
        assert_eq!(r, Resolved::Data { mime: Some("application/octet-stream".into()), bytes: vec![0, 1, 2] });
        let r = resolve(Path::new("."), "DATA:,a%20b").unwrap();
        assert_eq!(r, Resolved::Data { mime: None, bytes: b"a b".to_vec() });
        assert!(resolve(Path::new("."), "data:;base64,@@").unwrap_err().contains("base64"));
        assert!(resolve(Path::new("."), "data:nocomma").unwrap_err().contains("','"));
    }

    #[test]
    fn image_types_are_read_from_their_bytes() {
        assert_eq!(image_mime(b"\x89PNG\r\n\x1a\n...."), Some("image/png"));
        assert_eq!(image_mime(&[0xFF, 0xD8, 0xFF, 0xE0]), Some("image/jpeg"));
        assert_eq!(image_mime(b"RIFF\0\0\0\0WEBPVP8 "), Some("image/webp"));
        assert_eq!(image_mime(b"\xABKTX 20\xBB\r\n\x1a\n...."), Some("image/ktx2"));
        assert_eq!(image_mime(b"GIF89a"), None);
    }

    #[test]
    fn a_link_out_of_the_folder_is_refused() {
        let dir = std::env::temp_dir().join(format!("axdeform-uri-{}", std::process::id()));
        let inside = dir.join("asset");
        std::fs::create_dir_all(&inside).unwrap();
        std::fs::write(dir.join("secret.bin"), b"secret").unwrap();
        std::fs::write(inside.join("mesh.bin"), b"mesh").unwrap();
        assert_eq!(read_inside(&inside, &inside.join("mesh.bin")).unwrap(), b"mesh");
        #[cfg(unix)]
        {
            let link = inside.join("link.bin");
            let _ = std::fs::remove_file(&link);
            std::os::unix::fs::symlink(dir.join("secret.bin"), &link).unwrap();
            let e = read_inside(&inside, &link).unwrap_err();
            assert!(e.contains("leads out of the file's folder"), "{e}");
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
}
