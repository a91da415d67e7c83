//! A seeded byte mutator: the engine for stable Rust and CI. Not coverage-guided (that is
//! libFuzzer's job, `cargo xtask fuzz --engine libfuzzer`), but every input is reproducible
//! from (seed, iteration), and the mutations are the classic ones: bit flips, interesting
//! values at random offsets, insertions and deletions of byte ranges, duplication, splices of
//! two corpus entries, truncation, and the target's dictionary tokens.

/// SplitMix64.
#[derive(Clone, Debug)]
pub struct Rng(u64);

impl Rng {
    /// A generator from a seed.
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }
    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    /// Uniform in `0..n` (`n` > 0).
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n.max(1) as u64) as usize
    }
}

/// Byte values that break parsers more often than random ones.
const INTERESTING: [u64; 12] = [
    0,
    1,
    0x7f,
    0x80,
    0xff,
    0x7fff,
    0x8000,
    0xffff,
    0x7fff_ffff,
    0x8000_0000,
    0xffff_ffff,
    u64::MAX,
];

/// Largest input the mutator makes (inputs grow by insertion).
pub const MAX_LEN: usize = 1 << 20;

/// Mutates `input` in place with 1–8 stacked mutations; `corpus` gives splice partners.
pub fn mutate(rng: &mut Rng, input: &mut Vec<u8>, corpus: &[Vec<u8>], dictionary: &[&[u8]]) {
    let rounds = 1 + rng.below(8);
    for _ in 0..rounds {
        let len = input.len();
        match rng.below(10) {
            0 | 1 if len > 0 => {
                let i = rng.below(len);
                input[i] ^= 1 << rng.below(8);
            }
            2 if len > 0 => {
                let i = rng.below(len);
                input[i] = rng.next_u64() as u8;
            }
            3 if len > 0 => {
                // An interesting value of 1, 2, 4 or 8 bytes, little-endian.
                let width = 1 << rng.below(4);
                let v = INTERESTING[rng.below(INTERESTING.len())].to_le_bytes();
                let at = rng.below(len);
                let end = (at + width).min(len);
                input[at..end].copy_from_slice(&v[..end - at]);
            }
            4 if len > 1 => {
                let at = rng.below(len);
                let n = 1 + rng.below((len - at).min(64));
                input.drain(at..at + n);
            }
            5 if len > 0 && len < MAX_LEN => {
                // Duplicate a range in place.
                let at = rng.below(len);
                let n = 1 + rng.below((len - at).min(256));
                let piece = input[at..at + n].to_vec();
                let to = rng.below(len + 1);
                input.splice(to..to, piece);
            }
            6 if !dictionary.is_empty() && len < MAX_LEN => {
                let token = dictionary[rng.below(dictionary.len())];
                let to = rng.below(len + 1);
                if rng.below(2) == 0 || to + token.len() > len {
                    input.splice(to..to, token.iter().copied());
                } else {
                    input[to..to + token.len()].copy_from_slice(token);
                }
            }
            7 if !corpus.is_empty() => {
                // Splice: our head, another entry's tail.
                let other = &corpus[rng.below(corpus.len())];
                let cut = rng.below(len + 1);
                let from = rng.below(other.len() + 1);
                input.truncate(cut);
                input.extend_from_slice(&other[from..]);
                input.truncate(MAX_LEN);
            }
            8 if len > 0 => input.truncate(rng.below(len)),
            _ if len < MAX_LEN => input.push(rng.next_u64() as u8),
            _ => {}
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_seed_fixes_every_mutation() {
        let corpus = vec![b"t,angle,torque\n0,1,2\n".to_vec()];
        let run = |seed| {
            let mut rng = Rng::new(seed);
            let mut x = corpus[0].clone();
            for _ in 0..100 {
                mutate(&mut rng, &mut x, &corpus, &[b"NaN"]);
            }
            x
        };
        assert_eq!(run(7), run(7));
        assert_ne!(run(7), run(8));
    }
}
