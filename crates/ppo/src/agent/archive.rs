//! The training state's file (`state/agent.pt`, libtorch's archive format: a ZIP whose
//! tensors and pickles are stored uncompressed) checked before libtorch reads it. libtorch's reader trusts the file
//! and can abort the process inside its C++ code on a damaged one; this check reads the
//! ZIP's own structure (end-of-central-directory record, central directory, local headers)
//! and the CRC-32 of every entry's bytes, so that a truncated, overwritten or torn file is a
//! clear error instead.

/// An error naming what is wrong with the archive (the caller adds the file).
pub type Check = std::result::Result<(), String>;

const EOCD_SIG: u32 = 0x0605_4b50;
const CENTRAL_SIG: u32 = 0x0201_4b50;
const LOCAL_SIG: u32 = 0x0403_4b50;
const EOCD_LEN: usize = 22;
const CENTRAL_LEN: usize = 46;
const LOCAL_LEN: usize = 30;
/// The longest ZIP comment, the farthest the end record can be from the end of the file.
const MAX_COMMENT: usize = 0xffff;

fn u16_at(b: &[u8], at: usize) -> Option<usize> {
    let s = b.get(at..at + 2)?;
    Some(usize::from(u16::from_le_bytes([s[0], s[1]])))
}

fn u32_at(b: &[u8], at: usize) -> Option<u32> {
    let s = b.get(at..at + 4)?;
    Some(u32::from_le_bytes([s[0], s[1], s[2], s[3]]))
}

/// CRC-32 (IEEE 802.3, the ZIP format's), bitwise.
pub fn crc32(bytes: &[u8]) -> u32 {
    let mut crc = !0u32;
    for &b in bytes {
        crc ^= u32::from(b);
        for _ in 0..8 {
            crc = if crc & 1 == 1 {
                (crc >> 1) ^ 0xedb8_8320
            } else {
                crc >> 1
            };
        }
    }
    !crc
}

/// Checks that `bytes` is a whole libtorch archive: an end record, a central directory
/// inside the file, every entry under one top folder with its local header where the
/// directory says and its bytes inside the file, every stored entry (the tensors, the
/// pickles; all but the deflated TorchScript source in `code/`) matching its CRC-32, no two
/// entries overlapping, and the archive's `data.pkl` and `version` present.
pub fn check(bytes: &[u8]) -> Check {
    let n = bytes.len();
    let short = |what: &str| format!("not a whole libtorch archive: {what}");
    if n < EOCD_LEN {
        return Err(short(&format!("{n} bytes")));
    }
    let lowest = n.saturating_sub(EOCD_LEN + MAX_COMMENT);
    let eocd = (lowest..=n - EOCD_LEN)
        .rev()
        .find(|&i| u32_at(bytes, i) == Some(EOCD_SIG))
        .ok_or_else(|| short("no end-of-central-directory record"))?;
    let field = |off: usize| u16_at(bytes, eocd + off).ok_or_else(|| short("a cut end record"));
    let entries = field(10)?;
    let cd_size = u32_at(bytes, eocd + 12).ok_or_else(|| short("a cut end record"))? as usize;
    let cd_offset = u32_at(bytes, eocd + 16).ok_or_else(|| short("a cut end record"))? as usize;
    if field(4)? != 0 || field(6)? != 0 || field(8)? != entries {
        return Err(short("a multi-part archive"));
    }
    if entries == 0xffff || cd_size == 0xffff_ffff || cd_offset == 0xffff_ffff {
        return Err(short("a ZIP64 archive (larger than this state can be)"));
    }
    let cd_end = cd_offset
        .checked_add(cd_size)
        .filter(|&e| e <= eocd)
        .ok_or_else(|| short("the central directory lies outside the file"))?;
    let mut at = cd_offset;
    let mut top: Option<String> = None;
    let mut spans: Vec<(usize, usize)> = Vec::with_capacity(entries);
    let mut names: Vec<String> = Vec::with_capacity(entries);
    for k in 0..entries {
        let bad = |what: &str| format!("not a whole libtorch archive: entry {k}: {what}");
        if at + CENTRAL_LEN > cd_end || u32_at(bytes, at) != Some(CENTRAL_SIG) {
            return Err(bad("no central directory header where one should be"));
        }
        let g16 = |off| u16_at(bytes, at + off).ok_or_else(|| bad("cut header"));
        let g32 = |off| u32_at(bytes, at + off).ok_or_else(|| bad("cut header"));
        let (method, crc) = (g16(10)?, g32(16)?);
        let (packed, size) = (g32(20)? as usize, g32(24)? as usize);
        let (name_len, extra_len, comment_len) = (g16(28)?, g16(30)?, g16(32)?);
        let local = g32(42)? as usize;
        let name_bytes = bytes
            .get(at + CENTRAL_LEN..at + CENTRAL_LEN + name_len)
            .ok_or_else(|| bad("a cut name"))?;
        let name = std::str::from_utf8(name_bytes)
            .map_err(|_| bad("a name that is not UTF-8"))?
            .to_owned();
        at += CENTRAL_LEN + name_len + extra_len + comment_len;
        if at > cd_end {
            return Err(bad("the central directory runs past its end"));
        }
        // The tensors and the pickles are stored; only the archive's TorchScript source
        // (`code/`) may be deflated (its bounds are checked, its CRC is libtorch's to check).
        let stored = method == 0 && packed == size;
        if !(stored || (method == 8 && name.contains("/code/"))) {
            return Err(bad(&format!("{name}: compressed (method {method})")));
        }
        let folder = name.split('/').next().unwrap_or("").to_owned();
        if !name.contains('/') || top.as_ref().is_some_and(|t| *t != folder) {
            return Err(bad(&format!("{name}: not under the archive's one folder")));
        }
        top.get_or_insert(folder);
        if local + LOCAL_LEN > cd_offset || u32_at(bytes, local) != Some(LOCAL_SIG) {
            return Err(bad(&format!("{name}: no local header at {local}")));
        }
        let lname = u16_at(bytes, local + 26).ok_or_else(|| bad("cut local header"))?;
        let lextra = u16_at(bytes, local + 28).ok_or_else(|| bad("cut local header"))?;
        if bytes.get(local + LOCAL_LEN..local + LOCAL_LEN + lname) != Some(name_bytes) {
            return Err(bad(&format!(
                "{name}: the local header names another entry"
            )));
        }
        let start = local + LOCAL_LEN + lname + lextra;
        let end = start
            .checked_add(packed)
            .filter(|&e| e <= cd_offset)
            .ok_or_else(|| bad(&format!("{name}: its {packed} bytes run past the data")))?;
        if stored && crc32(&bytes[start..end]) != crc {
            return Err(bad(&format!("{name}: the bytes do not match their CRC-32")));
        }
        spans.push((local, end));
        names.push(name);
    }
    if at != cd_end {
        return Err(short("the central directory holds more than its entries"));
    }
    spans.sort_unstable();
    if spans.windows(2).any(|w| w[1].0 < w[0].1) {
        return Err(short("two entries overlap"));
    }
    for want in ["data.pkl", "version"] {
        if !names.iter().any(|n| n.rsplit('/').next() == Some(want)) {
            return Err(short(&format!("no {want}")));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crc32_of_the_standard_check_string() {
        // The CRC-32 check value of "123456789" (IEEE 802.3): 0xCBF43926.
        assert_eq!(crc32(b"123456789"), 0xcbf4_3926);
        assert_eq!(crc32(b""), 0);
    }
}
