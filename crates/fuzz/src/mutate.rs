//! The mutations: byte flips and inserts, deletions, truncation, splicing two inputs, numbers
//! replaced by hostile values (NaN, inf, 1e308, -0, 2^63, negative and huge counts),
//! repeated blocks and lines, and deep nesting. Seeded: the same seed gives the same inputs.

use rand::{Rng as _, SeedableRng as _};
use rand_pcg::Pcg64Mcg;

/// Number tokens put in place of a number: non-finite and extreme floats, signed zero,
/// integers at and past the 64-bit limits, negative counts, and counts that claim a billion.
pub const HOSTILE_NUMBERS: &[&str] = &[
    "NaN",
    "nan",
    "inf",
    "-inf",
    "Infinity",
    "1e308",
    "-1e308",
    "1e309",
    "1e-320",
    "-0",
    "-0.0",
    "0",
    "-1",
    "-2147483648",
    "4294967296",
    "1000000",
    "1000000000",
    "9223372036854775807",
    "9223372036854775808",
    "18446744073709551615",
    "18446744073709551616",
    "0.0000001",
    "1e6",
    "3.4e38",
];

/// Bytes worth inserting into text formats: their syntax, and what breaks it.
const SYNTAX: &[u8] = b"{}[]\",:=.-+e\n\t #\\'0123456789";

/// The largest input a mutation makes (bytes); repeats stop there.
pub const MAX_LEN: usize = 4 << 20;

/// A seeded mutator. `binary` inputs (checkpoints) get most of their edits in the first 4 KiB,
/// where the header is, and 8-byte little-endian integers in place of the header length.
pub struct Mutator {
    rng: Pcg64Mcg,
    binary: bool,
}

impl Mutator {
    /// A mutator for text (`binary` false) or binary inputs.
    pub fn new(seed: u64, binary: bool) -> Self {
        Self {
            rng: Pcg64Mcg::seed_from_u64(seed),
            binary,
        }
    }

    /// A random index below `n` (`n` > 0).
    pub fn below(&mut self, n: usize) -> usize {
        self.rng.random_range(0..n.max(1))
    }

    fn offset(&mut self, len: usize) -> usize {
        if self.binary && len > 4096 && self.rng.random_bool(0.8) {
            self.below(4096)
        } else {
            self.below(len + 1).min(len)
        }
    }

    /// One to four stacked mutations of `input`; `other` is a second input for splicing.
    pub fn mutate(&mut self, input: &[u8], other: &[u8]) -> Vec<u8> {
        let mut out = input.to_vec();
        let n = 1 + self.below(4);
        for _ in 0..n {
            self.one(&mut out, other);
            out.truncate(MAX_LEN);
        }
        out
    }

    fn one(&mut self, out: &mut Vec<u8>, other: &[u8]) {
        match self.below(11) {
            0 => {
                // Flip one to three bits of a byte.
                if !out.is_empty() {
                    let i = self.offset(out.len() - 1);
                    let bits = 1 + self.below(3);
                    for _ in 0..bits {
                        out[i] ^= 1 << self.below(8);
                    }
                }
            }
            1 => {
                // Insert one to eight bytes: syntax characters or any byte.
                let i = self.offset(out.len());
                let k = 1 + self.below(8);
                let bytes: Vec<u8> = (0..k)
                    .map(|_| {
                        if self.rng.random_bool(0.7) {
                            SYNTAX[self.below(SYNTAX.len())]
                        } else {
                            self.rng.random()
                        }
                    })
                    .collect();
                out.splice(i..i, bytes);
            }
            2 => {
                // Delete a range of up to 64 bytes.
                if !out.is_empty() {
                    let i = self.offset(out.len() - 1);
                    let k = (1 + self.below(64)).min(out.len() - i);
                    out.drain(i..i + k);
                }
            }
            3 => {
                // Truncate.
                let i = self.offset(out.len());
                out.truncate(i);
            }
            4 => {
                // Splice: this input's head, the other's tail.
                let i = self.offset(out.len());
                let j = self.below(other.len() + 1).min(other.len());
                out.truncate(i);
                out.extend_from_slice(&other[j..]);
            }
            5 | 6 => self.replace_number(out),
            7 => {
                // Repeat a block of up to 256 bytes up to 10^4 times.
                if !out.is_empty() {
                    let i = self.offset(out.len() - 1);
                    let k = (1 + self.below(256)).min(out.len() - i);
                    let block = out[i..i + k].to_vec();
                    let times = [2, 10, 100, 1000, 10_000][self.below(5)];
                    out.splice(i..i, repeated(&block, times));
                }
            }
            8 => {
                // Repeat one line many times (a million frames or joints, in effect).
                let lines: Vec<usize> = std::iter::once(0)
                    .chain(
                        out.iter()
                            .enumerate()
                            .filter(|(_, b)| **b == b'\n')
                            .map(|(i, _)| i + 1),
                    )
                    .filter(|i| *i < out.len())
                    .collect();
                if let Some(&start) = lines.get(self.below(lines.len())) {
                    let end = out[start..]
                        .iter()
                        .position(|b| *b == b'\n')
                        .map_or(out.len(), |p| start + p + 1);
                    let line = out[start..end].to_vec();
                    let times = [10, 1000, 100_000][self.below(3)];
                    out.splice(start..start, repeated(&line, times));
                }
            }
            9 => {
                // Deep nesting: up to 10^5 opening brackets (or TOML table headers).
                let i = self.offset(out.len());
                let depth = [10, 200, 5000, 100_000][self.below(4)];
                let unit: &[u8] = [b"[".as_slice(), b"{\"a\":", b"a.", b"[[", b"{"][self.below(5)];
                out.splice(i..i, repeated(unit, depth));
            }
            _ => {
                // Binary: an 8-byte little-endian integer (a length, a count) at an offset,
                // the header length (offset 0) most often.
                let v: u64 = [
                    0,
                    1,
                    7,
                    1 << 20,
                    1 << 30,
                    1_000_000_000,
                    u64::from(u32::MAX),
                    1 << 63,
                    u64::MAX,
                ][self.below(9)];
                let i = if self.rng.random_bool(0.5) {
                    0
                } else {
                    self.offset(out.len())
                };
                if out.len() < i + 8 {
                    out.resize(i + 8, 0);
                }
                out[i..i + 8].copy_from_slice(&v.to_le_bytes());
            }
        }
    }

    /// Replaces one number token (a run of digits with its sign, point and exponent) with a
    /// hostile one.
    fn replace_number(&mut self, out: &mut Vec<u8>) {
        let spans = number_spans(out);
        if spans.is_empty() {
            let i = self.offset(out.len());
            let t = HOSTILE_NUMBERS[self.below(HOSTILE_NUMBERS.len())];
            out.splice(i..i, t.bytes());
            return;
        }
        let (a, b) = spans[self.below(spans.len())];
        let t = HOSTILE_NUMBERS[self.below(HOSTILE_NUMBERS.len())];
        out.splice(a..b, t.bytes());
    }
}

/// `block` `times` over, stopping before [`MAX_LEN`] bytes.
fn repeated(block: &[u8], times: usize) -> Vec<u8> {
    let n = times.min(MAX_LEN / block.len().max(1));
    block.repeat(n)
}

/// The byte spans of number tokens in `text`: an optional `-`, then digits, `.`, `e`, `E`,
/// `+`, `-`, starting with a digit.
pub fn number_spans(text: &[u8]) -> Vec<(usize, usize)> {
    let mut spans = Vec::new();
    let mut i = 0;
    while i < text.len() {
        let start = i;
        let neg = text[i] == b'-';
        let j = if neg { i + 1 } else { i };
        if j < text.len() && text[j].is_ascii_digit() && (start == 0 || !is_word(text[start - 1])) {
            let mut k = j;
            while k < text.len()
                && (text[k].is_ascii_digit() || matches!(text[k], b'.' | b'e' | b'E' | b'+' | b'-'))
            {
                k += 1;
            }
            spans.push((start, k));
            i = k;
        } else {
            i += 1;
        }
    }
    spans
}

fn is_word(b: u8) -> bool {
    b.is_ascii_alphanumeric() || b == b'_'
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn number_spans_find_signed_and_exponent_numbers_but_not_names() {
        let t = b"a1 = -0.5e3, b: [12, 3.25]\nx_2 7";
        let s: Vec<&[u8]> = number_spans(t).iter().map(|&(a, b)| &t[a..b]).collect();
        assert_eq!(
            s,
            [b"-0.5e3".as_slice(), b"12", b"3.25", b"7"],
            "a1 and x_2 are names"
        );
    }

    #[test]
    fn the_same_seed_gives_the_same_inputs_and_another_seed_others() {
        let seed = b"{\"Loop\": \"wrap\", \"Frames\": [[0.03, 1, 2, 3]]}\n".as_slice();
        let run = |s: u64| -> Vec<Vec<u8>> {
            let mut m = Mutator::new(s, false);
            (0..50).map(|_| m.mutate(seed, seed)).collect()
        };
        assert_eq!(run(7), run(7));
        assert_ne!(run(7), run(8));
        assert!(
            run(7).iter().any(|x| x != seed),
            "mutations change the input"
        );
        assert!(run(7).iter().all(|x| x.len() <= MAX_LEN));
    }
}
