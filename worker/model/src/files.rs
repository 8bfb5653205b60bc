//! Reading the files a case names (the case file itself, coupling matrices, HOA and MONA
//! automata): only regular files, and at most [`MAX_FILE_BYTES`], so that a case naming a
//! device (`/dev/zero`), a FIFO or a huge file is an input error instead of exhausted memory.
//! Errors are `std::io::Error`s whose message names the limit; callers add the path and the
//! location in the case file.

use std::io::{self, Read};
use std::path::Path;

/// The largest file a case may name (64 MiB: a dense 2 000 × 2 000 coupling matrix in text is
/// about 40 MiB).
pub const MAX_FILE_BYTES: u64 = 64 << 20;

/// The bytes of the regular file at `path`, if it has at most `cap` bytes.
pub fn read_capped(path: &Path, cap: u64) -> io::Result<Vec<u8>> {
    let meta = std::fs::metadata(path)?;
    if !meta.is_file() {
        return Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            "not a regular file",
        ));
    }
    let too_large = || {
        io::Error::new(
            io::ErrorKind::InvalidData,
            format!("larger than the limit of {cap} bytes for a file a case names"),
        )
    };
    if meta.len() > cap {
        return Err(too_large());
    }
    let mut bytes = Vec::new();
    // The file may grow between the metadata and the read: never read past the cap.
    std::fs::File::open(path)?
        .take(cap.saturating_add(1))
        .read_to_end(&mut bytes)?;
    if bytes.len() as u64 > cap {
        return Err(too_large());
    }
    Ok(bytes)
}

/// The UTF-8 text of the regular file at `path`, at most [`MAX_FILE_BYTES`] long.
pub fn read_text(path: &Path) -> io::Result<String> {
    String::from_utf8(read_capped(path, MAX_FILE_BYTES)?).map_err(|_| {
        io::Error::new(
            io::ErrorKind::InvalidData,
            "stream did not contain valid UTF-8",
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn devices_and_directories_are_not_read() {
        for p in ["/dev/zero", "/dev/null", "/"] {
            let e = read_text(Path::new(p)).expect_err(p);
            assert_eq!(e.to_string(), "not a regular file", "{p}");
        }
    }

    #[test]
    fn a_file_over_the_cap_is_refused_and_one_at_the_cap_is_read() {
        let dir = std::env::temp_dir().join(format!("smallgain-files-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("dir");
        let f = dir.join("ten.txt");
        std::fs::write(&f, "0123456789").expect("write");
        assert_eq!(read_capped(&f, 10).expect("at the cap").len(), 10);
        let e = read_capped(&f, 9).expect_err("over the cap");
        assert!(e.to_string().contains("limit of 9 bytes"), "{e}");
        std::fs::write(&f, [0xff, 0xfe]).expect("write");
        assert!(read_text(&f).is_err(), "not UTF-8");
        std::fs::remove_dir_all(&dir).expect("cleanup");
    }
}
