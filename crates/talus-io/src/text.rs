//! Text input files (scene TOML, particle CSV, end states) as UTF-8: a byte-order mark is
//! dropped; any other encoding is an error that names the line and the byte.

use crate::error::InputError;
use std::path::Path;

/// Reads the file at `path` as UTF-8 text (see [`decode`]); `what` names it in the message
/// when it cannot be read ("the scene file"), `hint` says how to fix that.
pub fn read(path: &Path, what: &str, hint: &str) -> Result<String, InputError> {
    let bytes = std::fs::read(path).map_err(|e| InputError::new(path, "", format!("cannot read {what}: {e}"), hint))?;
    decode(bytes, path)
}

/// The bytes of a text file as UTF-8, without a leading byte-order mark. UTF-16 (by its
/// byte-order mark) and bytes that are not UTF-8 (Latin-1, Windows-1252, ...) are errors
/// naming the line and the byte. Line ends may be LF, CRLF or CR alone.
pub fn decode(mut bytes: Vec<u8>, path: &Path) -> Result<String, InputError> {
    const FIX: &str = "save the file as UTF-8 (in most editors: Save As, encoding UTF-8)";
    if bytes.starts_with(b"\xEF\xBB\xBF") {
        bytes.drain(..3);
    }
    if bytes.starts_with(b"\xFF\xFE") || bytes.starts_with(b"\xFE\xFF") {
        return Err(InputError::new(
            path,
            "line 1",
            "the file is UTF-16 encoded, not UTF-8",
            FIX,
        ));
    }
    let text = String::from_utf8(bytes).map_err(|e| {
        let bytes = e.as_bytes();
        let at = e.utf8_error().valid_up_to();
        let line = 1 + bytes[..at].iter().filter(|&&b| b == b'\n').count();
        let start = bytes[..at].iter().rposition(|&b| b == b'\n').map_or(0, |p| p + 1);
        let b = bytes[at];
        let guess = if b >= 0xA0 {
            format!(" (in Latin-1 it would be '{}')", char::from(b))
        } else {
            String::new()
        };
        InputError::new(
            path,
            format!("line {line}, byte {}", at - start + 1),
            format!("byte 0x{b:02X} is not valid UTF-8{guess}"),
            FIX,
        )
    })?;
    // old Mac line ends (CR alone): as LF, so that lines are numbered and split as shown
    if text.contains('\r') && !text.contains('\n') {
        return Ok(text.replace('\r', "\n"));
    }
    Ok(text)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bom_is_dropped_and_other_encodings_are_named() {
        let p = Path::new("f.csv");
        assert_eq!(decode(b"\xEF\xBB\xBFid,x\n".to_vec(), p).unwrap(), "id,x\n");
        let e = decode(b"id,x\n1,caf\xE9\n".to_vec(), p).unwrap_err();
        assert_eq!(e.location, "line 2, byte 6");
        assert!(e.message.contains("0xE9") && e.message.contains("'é'"), "{e}");
        assert!(e.to_string().contains("f.csv") && e.hint.contains("UTF-8"), "{e}");
        assert_eq!(decode(b"id,x\r1,2\r".to_vec(), p).unwrap(), "id,x\n1,2\n");
        let e = decode(b"\xFF\xFEi\0d\0".to_vec(), p).unwrap_err();
        assert!(e.message.contains("UTF-16"), "{e}");
    }
}
