//! The byte format of a parameter set: `path = value` pairs, as the run-time tuning sends
//! them. Applying them is the controller's business; this module only carries them.
//!
//! ```text
//! count:u8, then `count` entries of
//!   path_len:u8 (1..=MAX_PATH) | path: ASCII [a-z0-9_.[]] | tag:u8 | value: 4 bytes LE
//! tag 1 = f32 (IEEE bits), 2 = bool (0 or 1), 3 = u32
//! ```
//!
//! The path is the profile's TOML path, e.g. `compensation.left_hip.impedance.virtual_inertia`,
//! with `[i]` for an element of an array (`walk_support.c[1]`).
//! A set is checked whole before any entry is read ([`entries`]): a malformed set is rejected
//! as a unit, never half-applied.

/// Longest path, bytes.
pub const MAX_PATH: usize = 96;
/// Most entries in one set.
pub const MAX_ENTRIES: usize = 32;

pub use exo_frames::ParamValue;

/// The tag byte of a value's type.
const fn tag(value: ParamValue) -> u8 {
    match value {
        ParamValue::F32(_) => 1,
        ParamValue::Bool(_) => 2,
        ParamValue::U32(_) => 3,
    }
}

/// The value's four bytes, as a `u32`.
fn bits(value: ParamValue) -> u32 {
    match value {
        ParamValue::F32(x) => x.to_bits(),
        ParamValue::Bool(b) => u32::from(b),
        ParamValue::U32(n) => n,
    }
}

/// Why a parameter set is malformed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum ParamError {
    /// The set ends inside an entry (or has no count byte).
    Truncated = 1,
    /// Bytes follow the last entry.
    TrailingBytes = 2,
    /// A path is empty, longer than [`MAX_PATH`], or has a byte outside `[a-z0-9_.[]]`.
    BadPath = 3,
    /// A value tag names no type, or a bool is neither 0 nor 1.
    BadValue = 4,
    /// More than [`MAX_ENTRIES`] entries.
    TooMany = 5,
    /// The output buffer is too small (encoding).
    BufferTooSmall = 6,
}

impl core::fmt::Display for ParamError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            ParamError::Truncated => "the parameter set ends inside an entry",
            ParamError::TrailingBytes => "bytes follow the last parameter",
            ParamError::BadPath => "a parameter path is empty, too long or not [a-z0-9_.[]]",
            ParamError::BadValue => "a parameter value has an unknown type or a bad bool",
            ParamError::TooMany => "more than 32 parameters in one set",
            ParamError::BufferTooSmall => "the parameter set does not fit the buffer",
        })
    }
}

fn path_ok(p: &[u8]) -> bool {
    !p.is_empty()
        && p.len() <= MAX_PATH
        && p.iter()
            .all(|b| b.is_ascii_lowercase() || b.is_ascii_digit() || b"_.[]".contains(b))
}

/// Reads one entry at the start of `b`: (path, value, bytes used).
fn entry(b: &[u8]) -> Result<(&str, ParamValue, usize), ParamError> {
    let (&len, rest) = b.split_first().ok_or(ParamError::Truncated)?;
    let len = usize::from(len);
    let path = rest.get(..len).ok_or(ParamError::Truncated)?;
    if !path_ok(path) {
        return Err(ParamError::BadPath);
    }
    let v = rest.get(len..len + 5).ok_or(ParamError::Truncated)?;
    let bits = u32::from_le_bytes([v[1], v[2], v[3], v[4]]);
    let value = match v[0] {
        1 => ParamValue::F32(f32::from_bits(bits)),
        2 if bits <= 1 => ParamValue::Bool(bits == 1),
        3 => ParamValue::U32(bits),
        _ => return Err(ParamError::BadValue),
    };
    // The path is ASCII, checked above.
    let path = core::str::from_utf8(path).map_err(|_| ParamError::BadPath)?;
    Ok((path, value, 1 + len + 5))
}

/// The entries of a set, after checking all of it.
pub fn entries(bytes: &[u8]) -> Result<Entries<'_>, ParamError> {
    let (&count, mut rest) = bytes.split_first().ok_or(ParamError::Truncated)?;
    if usize::from(count) > MAX_ENTRIES {
        return Err(ParamError::TooMany);
    }
    let body = rest;
    for _ in 0..count {
        let (_, _, used) = entry(rest)?;
        rest = &rest[used..];
    }
    if !rest.is_empty() {
        return Err(ParamError::TrailingBytes);
    }
    Ok(Entries {
        rest: body,
        left: count,
    })
}

/// The entries of a checked set, in order.
#[derive(Clone, Debug)]
pub struct Entries<'a> {
    rest: &'a [u8],
    left: u8,
}

impl Entries<'_> {
    /// Entries not yet read.
    pub fn remaining(&self) -> usize {
        usize::from(self.left)
    }
}

impl<'a> Iterator for Entries<'a> {
    type Item = (&'a str, ParamValue);

    fn next(&mut self) -> Option<Self::Item> {
        if self.left == 0 {
            return None;
        }
        let (path, value, used) = entry(self.rest).ok()?;
        self.rest = &self.rest[used..];
        self.left -= 1;
        Some((path, value))
    }
}

/// Writes a set into `out`; returns its length.
pub fn encode(set: &[(&str, ParamValue)], out: &mut [u8]) -> Result<usize, ParamError> {
    if set.len() > MAX_ENTRIES {
        return Err(ParamError::TooMany);
    }
    let mut n = 0;
    let mut put = |bytes: &[u8]| -> Result<(), ParamError> {
        let dst = out
            .get_mut(n..n + bytes.len())
            .ok_or(ParamError::BufferTooSmall)?;
        dst.copy_from_slice(bytes);
        n += bytes.len();
        Ok(())
    };
    put(&[set.len() as u8])?;
    for (path, value) in set {
        if !path_ok(path.as_bytes()) {
            return Err(ParamError::BadPath);
        }
        put(&[path.len() as u8])?;
        put(path.as_bytes())?;
        put(&[tag(*value)])?;
        put(&bits(*value).to_le_bytes())?;
    }
    Ok(n)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_set_round_trips() {
        let set = [
            (
                "compensation.left_hip.impedance.virtual_inertia",
                ParamValue::F32(0.05),
            ),
            (
                "compensation.left_hip.impedance.enabled",
                ParamValue::Bool(true),
            ),
            ("safety.stale_ticks", ParamValue::U32(5)),
        ];
        let mut buf = [0u8; 256];
        let n = encode(&set, &mut buf).expect("fits");
        let got: [(&str, ParamValue); 3] = {
            let mut it = entries(&buf[..n]).expect("valid");
            [it.next().unwrap(), it.next().unwrap(), it.next().unwrap()]
        };
        assert_eq!(got, set);
    }

    #[test]
    fn malformed_sets_are_rejected_whole() {
        let mut buf = [0u8; 64];
        let n = encode(&[("a.b", ParamValue::U32(1))], &mut buf).expect("fits");
        assert_eq!(entries(&buf[..n - 1]).err(), Some(ParamError::Truncated));
        let mut long = buf;
        long[n] = 7;
        assert_eq!(
            entries(&long[..n + 1]).err(),
            Some(ParamError::TrailingBytes)
        );
        let mut bad = buf;
        bad[2] = b'A';
        assert_eq!(entries(&bad[..n]).err(), Some(ParamError::BadPath));
        let mut tag = buf;
        tag[5] = 9;
        assert_eq!(entries(&tag[..n]).err(), Some(ParamError::BadValue));
        assert_eq!(entries(&[]).err(), Some(ParamError::Truncated));
        assert_eq!(
            encode(&[("", ParamValue::U32(1))], &mut buf),
            Err(ParamError::BadPath)
        );
    }

    proptest::proptest! {
        #[test]
        fn any_bytes_are_rejected_or_read_without_panic(bytes in proptest::collection::vec(proptest::num::u8::ANY, 0..200)) {
            if let Ok(it) = entries(&bytes) {
                let n = it.remaining();
                proptest::prop_assert_eq!(it.count(), n);
            }
        }
    }
}
