//! A minimal POSIX ustar writer for the admin's data download: regular files only, names that fit
//! ustar's 100 + 155 bytes (study paths are short and ASCII by construction).

use std::io::{self, Write};

/// Appends one regular file to `out`.
pub fn append(out: &mut impl Write, path: &str, data: &[u8], mtime: u64) -> io::Result<()> {
    let mut h = [0u8; 512];
    let (prefix, name) = if path.len() > 100 {
        match path[..path.len().min(156)].rfind('/') {
            Some(i) if path.len() - i - 1 <= 100 => (&path[..i], &path[i + 1..]),
            _ => ("", &path[path.len() - 100..]),
        }
    } else {
        ("", path)
    };
    put(&mut h[0..100], name.as_bytes());
    put(&mut h[100..108], b"0000644\0");
    put(&mut h[108..116], b"0000000\0");
    put(&mut h[116..124], b"0000000\0");
    put(
        &mut h[124..136],
        format!("{:011o}\0", data.len()).as_bytes(),
    );
    put(&mut h[136..148], format!("{mtime:011o}\0").as_bytes());
    h[148..156].fill(b' ');
    h[156] = b'0';
    put(&mut h[257..263], b"ustar\0");
    put(&mut h[263..265], b"00");
    put(&mut h[345..500], prefix.as_bytes());
    let sum: u32 = h.iter().map(|&b| u32::from(b)).sum();
    put(&mut h[148..156], format!("{sum:06o}\0 ").as_bytes());
    out.write_all(&h)?;
    out.write_all(data)?;
    let pad = (512 - data.len() % 512) % 512;
    out.write_all(&[0u8; 512][..pad])
}

/// Ends the archive (two zero blocks).
pub fn finish(out: &mut impl Write) -> io::Result<()> {
    out.write_all(&[0u8; 1024])
}

fn put(field: &mut [u8], bytes: &[u8]) {
    let n = bytes.len().min(field.len());
    field[..n].copy_from_slice(&bytes[..n]);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn headers_checksum_and_pad() {
        let mut out = Vec::new();
        append(&mut out, "a/b.txt", b"hello", 0).unwrap();
        finish(&mut out).unwrap();
        assert_eq!(out.len(), 512 + 512 + 1024);
        assert_eq!(&out[0..7], b"a/b.txt");
        assert_eq!(&out[124..135], b"00000000005");
        let mut h = out[..512].to_vec();
        let stored = u32::from_str_radix(std::str::from_utf8(&h[148..154]).unwrap(), 8).unwrap();
        h[148..156].fill(b' ');
        assert_eq!(stored, h.iter().map(|&b| u32::from(b)).sum::<u32>());
        assert_eq!(&out[512..517], b"hello");
    }

    #[test]
    fn long_paths_use_the_prefix() {
        let dir = "d".repeat(120);
        let mut out = Vec::new();
        append(&mut out, &format!("{dir}/file.jsonl"), b"x", 0).unwrap();
        assert_eq!(&out[0..10], b"file.jsonl");
        assert_eq!(&out[345..465], dir.as_bytes());
    }
}
