//! A bounds check of MCAP records before the `mcap` crate parses them.
//!
//! The `mcap` crate reads a string field by reserving its declared length (a u32) before it
//! reads the bytes, so one damaged length in a 30 KB file asked for a 3.2 GB allocation
//! (found by `cargo xtask fuzz`, target `mcap_reader`; docs/reliability.md): on a machine
//! without overcommit, or under a memory limit, the process aborts. Every string, map and
//! length-prefixed field of each record is checked here to lie inside its record first; the
//! first record that fails ends the readable part, and the reader reports it like any other
//! damage. Field layouts: the MCAP specification's record table (opcodes 0x01–0x0F).

/// One field of a record's layout.
#[derive(Clone, Copy)]
enum F {
    /// `n` fixed bytes.
    Fixed(usize),
    /// A u32 length, then that many bytes (strings, schema data).
    Str,
    /// A u32 byte length, then string pairs filling exactly that many bytes.
    StrMap,
    /// A u32 byte length, then fixed-size entries.
    Block,
    /// A u64 length, then that many bytes (chunk records, attachment data).
    Bytes64,
}

fn layout(opcode: u8) -> &'static [F] {
    use F::*;
    match opcode {
        0x01 => &[Str, Str],                                   // Header
        0x03 => &[Fixed(2), Str, Str, Str],                    // Schema (data: u32 length)
        0x04 => &[Fixed(4), Str, Str, StrMap],                 // Channel
        0x06 => &[Fixed(28), Str, Bytes64],                    // Chunk
        0x07 => &[Fixed(2), Block],                            // Message Index
        0x08 => &[Fixed(32), Block, Fixed(8), Str, Fixed(16)], // Chunk Index
        0x09 => &[Fixed(16), Str, Str, Bytes64, Fixed(4)],     // Attachment
        0x0A => &[Fixed(40), Str, Str],                        // Attachment Index
        0x0B => &[Fixed(42), Block],                           // Statistics
        0x0C => &[Str, StrMap],                                // Metadata
        0x0D => &[Fixed(16), Str],                             // Metadata Index
        _ => &[], // fixed-size records (the crate checks their size) and unknown opcodes
    }
}

fn take<'a>(body: &mut &'a [u8], n: usize) -> Option<&'a [u8]> {
    if body.len() < n {
        return None;
    }
    let (head, rest) = body.split_at(n);
    *body = rest;
    Some(head)
}

fn u32_len(body: &mut &[u8]) -> Option<usize> {
    take(body, 4).map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize)
}

fn fits(mut body: &[u8], fields: &[F]) -> bool {
    for f in fields {
        let ok = match f {
            F::Fixed(n) => take(&mut body, *n).is_some(),
            F::Str | F::Block => u32_len(&mut body)
                .and_then(|n| take(&mut body, n))
                .is_some(),
            F::StrMap => match u32_len(&mut body).and_then(|n| take(&mut body, n)) {
                Some(mut map) => {
                    while !map.is_empty() {
                        for _ in 0..2 {
                            if u32_len(&mut map).and_then(|n| take(&mut map, n)).is_none() {
                                return false;
                            }
                        }
                    }
                    true
                }
                None => false,
            },
            F::Bytes64 => match take(&mut body, 8) {
                Some(b) => {
                    let mut n = [0u8; 8];
                    n.copy_from_slice(b);
                    usize::try_from(u64::from_le_bytes(n))
                        .ok()
                        .and_then(|n| take(&mut body, n))
                        .is_some()
                }
                None => false,
            },
        };
        if !ok {
            return false;
        }
    }
    true
}

/// True if every length field of one record's `body` lies inside it.
pub(crate) fn record_fits(opcode: u8, body: &[u8]) -> bool {
    fits(body, layout(opcode))
}

/// The length of the prefix of `records` (a sequence of MCAP records without magic) whose
/// records are all in bounds, and why the next one is not (`None` when all are, or when the
/// data merely ends inside a record: the `mcap` crate reports that itself without allocating).
pub(crate) fn checked_prefix(records: &[u8]) -> (usize, Option<String>) {
    let mut at = 0usize;
    while records.len() - at >= 9 {
        let opcode = records[at];
        let mut len = [0u8; 8];
        len.copy_from_slice(&records[at + 1..at + 9]);
        let len = u64::from_le_bytes(len);
        let Some(end) = usize::try_from(len)
            .ok()
            .and_then(|l| (at + 9).checked_add(l))
            .filter(|&e| e <= records.len())
        else {
            return (records.len(), None);
        };
        if !fits(&records[at + 9..end], layout(opcode)) {
            return (
                at,
                Some(format!(
                    "record {opcode:#04x} at byte {at} has a field longer than the record \
                     (a damaged length); reading stopped there"
                )),
            );
        }
        at = end;
    }
    (records.len(), None)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn record(opcode: u8, body: &[u8]) -> Vec<u8> {
        let mut r = vec![opcode];
        r.extend_from_slice(&(body.len() as u64).to_le_bytes());
        r.extend_from_slice(body);
        r
    }

    #[test]
    fn issue_11_a_string_length_beyond_its_record_is_caught_before_parsing() {
        // Metadata "ab" with an empty map: in bounds.
        let good = record(0x0C, b"\x02\0\0\0ab\0\0\0\0");
        assert_eq!(checked_prefix(&good), (good.len(), None));
        // The name claims 3.2 GB (the fuzzer's finding was this, in a chunk's compression).
        let mut chunk = vec![0u8; 28];
        chunk.extend_from_slice(&0xbe9a_0000u32.to_le_bytes());
        chunk.extend_from_slice(b"zstd");
        let bad = [good.clone(), record(0x06, &chunk)].concat();
        let (len, why) = checked_prefix(&bad);
        assert_eq!(len, good.len());
        assert!(why.expect("damage").contains("0x06"));
        // A map whose pair overruns it.
        let bad_map = record(0x0C, b"\x01\0\0\0a\x06\0\0\0\x01\0\0\0k\x09\0\0\0v");
        assert_eq!(checked_prefix(&bad_map).0, 0);
    }
}
