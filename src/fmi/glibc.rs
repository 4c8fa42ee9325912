//! Which glibc a Linux FMU library needs: the newest `GLIBC_x.y` symbol
//! version its ELF file requires (the `.gnu.version_r` section, what
//! `objdump -T` shows per symbol). An FMI tool on an older Linux cannot load
//! a library that needs a newer glibc than its own (RHEL 8 has 2.28,
//! Ubuntu 20.04 2.31), so the FMUs' linux64 binary is built for
//! [`PORTABLE`] wherever zig is at hand (`scripts/dist`, `scripts/test-all`,
//! the CLI's one-time build for `cargo install`).
//!
//! Only the parts of ELF64 little-endian (System V gABI, and the GNU symbol
//! versioning of the LSB) that lead to the version names are read; every
//! offset is checked against the file's length.

use std::path::{Path, PathBuf};

/// A glibc version `(major, minor)`.
pub type Version = (u32, u32);

/// What every FMU's linux64 binary needs at most: glibc 2.17 (RHEL 7, the
/// manylinux2014 baseline).
pub const PORTABLE: Version = (2, 17);

/// A file that is not a readable ELF64 little-endian shared library.
#[derive(Debug, thiserror::Error)]
pub enum ElfError {
    #[error("{0}: {1}")]
    Io(PathBuf, std::io::Error),
    #[error("{0} is not an ELF64 little-endian file ({1})")]
    Format(PathBuf, &'static str),
}

/// SHT_GNU_verneed: the versions the file needs from other objects.
const SHT_GNU_VERNEED: u32 = 0x6fff_fffe;

fn u16_at(b: &[u8], at: usize) -> Option<u16> {
    Some(u16::from_le_bytes(b.get(at..at.checked_add(2)?)?.try_into().ok()?))
}

fn u32_at(b: &[u8], at: usize) -> Option<u32> {
    Some(u32::from_le_bytes(b.get(at..at.checked_add(4)?)?.try_into().ok()?))
}

fn u64_at(b: &[u8], at: usize) -> Option<usize> {
    usize::try_from(u64::from_le_bytes(b.get(at..at.checked_add(8)?)?.try_into().ok()?)).ok()
}

/// The NUL-terminated string at `at`.
fn str_at(b: &[u8], at: usize) -> Option<&str> {
    let rest = b.get(at..)?;
    let end = rest.iter().position(|&c| c == 0)?;
    std::str::from_utf8(&rest[..end]).ok()
}

/// The version names an ELF image needs (`GLIBC_2.2.5`, `GCC_3.0`, ...), in
/// file order; empty for a file without versioned references.
pub fn needed_versions(elf: &[u8]) -> Result<Vec<String>, &'static str> {
    if elf.get(..4) != Some(b"\x7fELF".as_slice()) {
        return Err("no ELF magic");
    }
    if elf.get(4) != Some(&2) || elf.get(5) != Some(&1) {
        return Err("not 64-bit little-endian");
    }
    let bad = "a section header lies outside the file";
    let shoff = u64_at(elf, 0x28).ok_or(bad)?;
    let shentsize = usize::from(u16_at(elf, 0x3a).ok_or(bad)?);
    let shnum = usize::from(u16_at(elf, 0x3c).ok_or(bad)?);
    if shentsize < 64 {
        return Err("section headers shorter than 64 bytes");
    }
    // (offset, size) of section `i`, and its type, link and info fields
    let section = |i: usize| -> Option<(u32, usize, usize, u32, u32)> {
        let h = shoff.checked_add(i.checked_mul(shentsize)?)?;
        h.checked_add(64)?; // so that the field offsets below cannot overflow
        Some((
            u32_at(elf, h + 4)?,
            u64_at(elf, h + 24)?,
            u64_at(elf, h + 32)?,
            u32_at(elf, h + 40)?,
            u32_at(elf, h + 44)?,
        ))
    };
    let mut names = Vec::new();
    for i in 0..shnum {
        let (kind, offset, size, link, count) = section(i).ok_or(bad)?;
        if kind != SHT_GNU_VERNEED {
            continue;
        }
        let (_, strings, strings_size, _, _) = section(link as usize).ok_or(bad)?;
        let string = |at: u32| -> Result<String, &'static str> {
            let at = at as usize;
            if at >= strings_size {
                return Err("a version name lies outside its string table");
            }
            str_at(elf, strings.checked_add(at).ok_or(bad)?).map(str::to_string).ok_or("a version name is not text")
        };
        let bad_entry = "a version entry lies outside its section";
        let end = offset.checked_add(size).ok_or(bad_entry)?;
        // Elf64_Verneed: vn_version u16, vn_cnt u16, vn_file u32, vn_aux u32, vn_next u32
        let mut need = offset;
        for _ in 0..count {
            if need.checked_add(16).is_none_or(|e| e > end) {
                return Err(bad_entry);
            }
            let n_aux = u16_at(elf, need + 2).ok_or(bad_entry)?;
            // Elf64_Vernaux: vna_hash u32, vna_flags u16, vna_other u16, vna_name u32, vna_next u32
            let mut aux = need.checked_add(u32_at(elf, need + 8).ok_or(bad_entry)? as usize).ok_or(bad_entry)?;
            for _ in 0..n_aux {
                if aux.checked_add(16).is_none_or(|e| e > end) {
                    return Err(bad_entry);
                }
                names.push(string(u32_at(elf, aux + 8).ok_or(bad_entry)?)?);
                // a next of 0 ends the list (and bounds the loop in a corrupted file)
                match u32_at(elf, aux + 12).ok_or(bad_entry)? {
                    0 => break,
                    next => aux = aux.checked_add(next as usize).ok_or(bad_entry)?,
                }
            }
            match u32_at(elf, need + 12).ok_or(bad_entry)? {
                0 => break,
                next => need = need.checked_add(next as usize).ok_or(bad_entry)?,
            }
        }
    }
    Ok(names)
}

/// The `(major, minor)` of a name `GLIBC_major.minor[.patch]`.
fn glibc_version(name: &str) -> Option<Version> {
    let mut parts = name.strip_prefix("GLIBC_")?.split('.');
    Some((parts.next()?.parse().ok()?, parts.next()?.parse().ok()?))
}

/// The newest glibc the library at `path` needs; None where it needs no
/// versioned glibc symbol.
pub fn newest_needed(path: &Path) -> Result<Option<Version>, ElfError> {
    let bytes = std::fs::read(path).map_err(|e| ElfError::Io(path.to_path_buf(), e))?;
    let names = needed_versions(&bytes).map_err(|why| ElfError::Format(path.to_path_buf(), why))?;
    Ok(names.iter().filter_map(|n| glibc_version(n)).max())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn version_names_are_read_as_numbers() {
        assert_eq!(glibc_version("GLIBC_2.2.5"), Some((2, 2)));
        assert_eq!(glibc_version("GLIBC_2.34"), Some((2, 34)));
        assert_eq!(glibc_version("GLIBC_PRIVATE"), None);
        assert_eq!(glibc_version("GCC_3.0"), None);
        // numbers, not text: 2.9 is older than 2.17
        assert!(glibc_version("GLIBC_2.9") < glibc_version("GLIBC_2.17"));
    }

    /// Every prefix and every one-byte change of a real library gives an
    /// answer or an error, never a panic (the reads are bounds-checked).
    #[test]
    fn truncated_and_corrupted_files_are_errors_not_panics() {
        let exe = std::env::current_exe().expect("the test binary");
        let bytes = std::fs::read(exe).expect("readable");
        let whole = needed_versions(&bytes).expect("the test binary is ELF64");
        assert!(whole.iter().any(|n| n.starts_with("GLIBC_")), "{whole:?}");
        for cut in (0..4096.min(bytes.len())).step_by(7) {
            let _ = needed_versions(&bytes[..cut]);
        }
        // the file header and the section headers, where a change redirects the reads
        let shoff = u64_at(&bytes, 0x28).expect("a header");
        let headers = usize::from(u16_at(&bytes, 0x3c).expect("a header")) * 64;
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut copy = bytes.clone();
        for i in 0..20000 {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let at = if i % 2 == 0 { (state as usize) % 64 } else { shoff + (state as usize) % headers };
            let old = copy[at];
            copy[at] = (state >> 32) as u8;
            let _ = needed_versions(&copy);
            copy[at] = old;
        }
        assert_eq!(needed_versions(b"#!/bin/sh\n"), Err("no ELF magic"));
    }
}
