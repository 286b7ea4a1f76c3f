//! The admin's data download as a POSIX ustar archive, written by the `tar` crate: regular files
//! only, each read-only for others (0644) with the download's time. A name longer than ustar's
//! 100 + 155 bytes gets the crate's GNU long-name entry (study paths are short and ASCII by
//! construction, so this does not happen in practice). This module only fixes those header fields,
//! so every file of the download is archived the same way.

use std::io::{self, Write};

/// The archive being written (the `tar` crate's builder over the download's file).
pub type Archive<W> = ::tar::Builder<W>;

/// Appends one regular file to `out`.
pub fn append<W: Write>(
    out: &mut Archive<W>,
    path: &str,
    data: &[u8],
    mtime: u64,
) -> io::Result<()> {
    let mut header = ::tar::Header::new_ustar();
    header.set_entry_type(::tar::EntryType::Regular);
    header.set_size(data.len() as u64);
    header.set_mode(0o644);
    header.set_uid(0);
    header.set_gid(0);
    header.set_mtime(mtime);
    out.append_data(&mut header, path, data)
}

/// Ends the archive (two zero blocks).
pub fn finish<W: Write>(out: &mut Archive<W>) -> io::Result<()> {
    out.finish()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Read;

    fn archive(files: &[(&str, &[u8])]) -> Vec<u8> {
        let mut out = Archive::new(Vec::new());
        for (path, data) in files {
            append(&mut out, path, data, 0).unwrap();
        }
        finish(&mut out).unwrap();
        out.into_inner().unwrap()
    }

    /// An octal header field, without its NUL or space terminators.
    fn octal(field: &[u8]) -> u64 {
        let text = std::str::from_utf8(field).unwrap();
        u64::from_str_radix(text.trim_matches(['\0', ' ']), 8).unwrap()
    }

    #[test]
    fn headers_checksum_and_pad() {
        let out = archive(&[("a/b.txt", b"hello")]);
        assert_eq!(out.len(), 512 + 512 + 1024);
        assert_eq!(&out[0..7], b"a/b.txt");
        assert_eq!(&out[124..135], b"00000000005");
        assert_eq!(octal(&out[100..108]), 0o644);
        assert_eq!(out[156], b'0', "a regular file");
        assert_eq!(&out[257..263], b"ustar\0");
        let mut h = out[..512].to_vec();
        let stored = octal(&h[148..156]);
        h[148..156].fill(b' ');
        assert_eq!(stored, h.iter().map(|&b| u64::from(b)).sum::<u64>());
        assert_eq!(&out[512..517], b"hello");
        assert!(out[517..].iter().all(|&b| b == 0), "padding and the end");
    }

    #[test]
    fn long_paths_use_the_prefix() {
        let dir = "d".repeat(120);
        let mut out = Archive::new(Vec::new());
        append(&mut out, &format!("{dir}/file.jsonl"), b"x", 0).unwrap();
        let out = out.into_inner().unwrap();
        assert_eq!(&out[0..10], b"file.jsonl");
        assert_eq!(&out[345..465], dir.as_bytes());
    }

    #[test]
    fn a_reader_gets_every_file_back_even_a_name_too_long_for_ustar() {
        let long = format!("study-data/{}.jsonl", "x".repeat(200));
        let out = archive(&[
            ("study-data/assignments.jsonl", b"{}\n"),
            (&long, b"line\n"),
        ]);
        let mut got = Vec::new();
        for entry in ::tar::Archive::new(&out[..]).entries().unwrap() {
            let mut entry = entry.unwrap();
            let path = entry.path().unwrap().to_string_lossy().into_owned();
            let mut data = String::new();
            entry.read_to_string(&mut data).unwrap();
            got.push((path, data));
        }
        assert_eq!(
            got,
            [
                (
                    "study-data/assignments.jsonl".to_string(),
                    "{}\n".to_string()
                ),
                (long, "line\n".to_string())
            ]
        );
    }
}
