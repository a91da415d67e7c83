//! The part of the protobuf wire format the log schemas use, written out by hand so that every
//! frame has exactly one field table (see [`crate::schema`]) from which its encoder, its decoder
//! and the schema Foxglove reads are all generated, and cannot drift apart.
//!
//! Floats travel as protobuf `float` (little-endian IEEE 754 bits), so every value, NaN payloads
//! and the sign of zero included, comes back bit-exact.

/// Wire types (protobuf encoding spec).
pub(crate) const WT_VARINT: u8 = 0;
pub(crate) const WT_I64: u8 = 1;
pub(crate) const WT_LEN: u8 = 2;
pub(crate) const WT_I32: u8 = 5;

/// A message that is not valid protobuf, or not a valid exo frame.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum DecodeError {
    /// The message ended inside a field.
    #[error("message ends inside a field")]
    Truncated,
    /// A varint longer than 10 bytes.
    #[error("varint longer than 64 bits")]
    VarintOverflow,
    /// A field number of zero or a wire type protobuf does not define.
    #[error("invalid field tag {0}")]
    BadTag(u64),
    /// A known field arrived with the wrong wire type.
    #[error("field `{field}`: wire type {wire_type} where {expected} was expected")]
    WireType {
        /// Field name.
        field: &'static str,
        /// Wire type found.
        wire_type: u8,
        /// What the schema says.
        expected: &'static str,
    },
    /// A fixed-size array field with the wrong number of elements.
    #[error("field `{field}`: {got} values where the frame holds {expected}")]
    ArrayLength {
        /// Field name.
        field: &'static str,
        /// Elements in the frame.
        expected: usize,
        /// Elements found.
        got: usize,
    },
    /// A value that does not fit the frame's field (for example a code above 255).
    #[error("field `{field}`: value {value} out of range")]
    OutOfRange {
        /// Field name.
        field: &'static str,
        /// The value found.
        value: u64,
    },
    /// A string field that is not UTF-8.
    #[error("field `{0}`: not UTF-8")]
    Utf8(&'static str),
}

/// Appends a base-128 varint.
pub(crate) fn put_varint(out: &mut Vec<u8>, mut v: u64) {
    while v >= 0x80 {
        out.push((v as u8) | 0x80);
        v >>= 7;
    }
    out.push(v as u8);
}

/// Appends a field tag.
pub(crate) fn put_tag(out: &mut Vec<u8>, field: u32, wire_type: u8) {
    put_varint(out, (u64::from(field) << 3) | u64::from(wire_type));
}

/// Bytes a varint of `v` takes.
pub(crate) fn varint_len(v: u64) -> usize {
    let bits = 64 - (v | 1).leading_zeros() as usize;
    bits.div_ceil(7)
}

/// A cursor over one message's bytes. Every read is bounds-checked: bad input is an error,
/// never a panic.
#[derive(Debug)]
pub(crate) struct Reader<'a> {
    buf: &'a [u8],
}

impl<'a> Reader<'a> {
    pub(crate) fn new(buf: &'a [u8]) -> Self {
        Reader { buf }
    }

    pub(crate) fn is_empty(&self) -> bool {
        self.buf.is_empty()
    }

    pub(crate) fn varint(&mut self) -> Result<u64, DecodeError> {
        let mut v: u64 = 0;
        for i in 0..10 {
            let (&b, rest) = self.buf.split_first().ok_or(DecodeError::Truncated)?;
            self.buf = rest;
            v |= u64::from(b & 0x7f) << (7 * i);
            if b & 0x80 == 0 {
                return Ok(v);
            }
        }
        Err(DecodeError::VarintOverflow)
    }

    /// The next field's number and wire type, or `None` at the end of the message.
    pub(crate) fn tag(&mut self) -> Result<Option<(u32, u8)>, DecodeError> {
        if self.buf.is_empty() {
            return Ok(None);
        }
        let t = self.varint()?;
        let wire_type = (t & 7) as u8;
        let field = t >> 3;
        if field == 0 || field > u64::from(u32::MAX >> 3) || !matches!(wire_type, 0 | 1 | 2 | 5) {
            return Err(DecodeError::BadTag(t));
        }
        Ok(Some((field as u32, wire_type)))
    }

    pub(crate) fn take(&mut self, n: usize) -> Result<&'a [u8], DecodeError> {
        if n > self.buf.len() {
            return Err(DecodeError::Truncated);
        }
        let (head, rest) = self.buf.split_at(n);
        self.buf = rest;
        Ok(head)
    }

    pub(crate) fn len_delimited(&mut self) -> Result<&'a [u8], DecodeError> {
        let n = self.varint()?;
        let n = usize::try_from(n).map_err(|_| DecodeError::Truncated)?;
        self.take(n)
    }

    pub(crate) fn fixed32(&mut self) -> Result<u32, DecodeError> {
        let b = self.take(4)?;
        Ok(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }

    pub(crate) fn fixed64(&mut self) -> Result<u64, DecodeError> {
        let b = self.take(8)?;
        let mut w = [0u8; 8];
        w.copy_from_slice(b);
        Ok(u64::from_le_bytes(w))
    }

    /// Skips a field this schema version does not know (forward compatibility).
    pub(crate) fn skip(&mut self, wire_type: u8) -> Result<(), DecodeError> {
        match wire_type {
            WT_VARINT => self.varint().map(drop),
            WT_I64 => self.take(8).map(drop),
            WT_LEN => self.len_delimited().map(drop),
            WT_I32 => self.take(4).map(drop),
            other => Err(DecodeError::BadTag(u64::from(other))),
        }
    }
}

/// `FieldDescriptorProto.Type` values (google/protobuf/descriptor.proto).
pub(crate) mod ty {
    pub(crate) const DOUBLE: i32 = 1;
    pub(crate) const FLOAT: i32 = 2;
    pub(crate) const UINT64: i32 = 4;
    pub(crate) const BOOL: i32 = 8;
    pub(crate) const STRING: i32 = 9;
    pub(crate) const BYTES: i32 = 12;
    pub(crate) const UINT32: i32 = 13;
    pub(crate) const ENUM: i32 = 14;
}

/// One field of a message schema, as the descriptor needs it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FieldSpec {
    /// Field name (the Rust field name).
    pub name: &'static str,
    /// Protobuf field number.
    pub number: u32,
    /// `FieldDescriptorProto.Type`.
    pub proto_type: i32,
    /// Repeated (a fixed-size array in the frame).
    pub repeated: bool,
    /// Fully qualified enum name (`exo.Phase`) for code fields that name an enum.
    pub enum_name: Option<&'static str>,
    /// Elements of a fixed-size array field (1 for scalars).
    pub len: usize,
}

/// The per-kind encoders and decoders the message tables use. Each module has `TYPE`,
/// `REPEATED`, `len`, `encode`, `merge` (one occurrence of the field on the wire; `count`
/// counts array elements) and `check` (after the whole message).
pub(crate) mod codec {
    use super::*;

    fn wire(field: &'static str, wire_type: u8, expected: &'static str) -> DecodeError {
        DecodeError::WireType {
            field,
            wire_type,
            expected,
        }
    }

    fn check_len(field: &'static str, count: usize, n: usize) -> Result<(), DecodeError> {
        // An absent array reads as zeros (proto3 default); a partial one is corrupt.
        if count == 0 || count == n {
            Ok(())
        } else {
            Err(DecodeError::ArrayLength {
                field,
                expected: n,
                got: count,
            })
        }
    }

    /// A value that does not fit the frame's field is corrupt, never silently truncated.
    fn narrow<T: TryFrom<u64>>(x: u64, field: &'static str) -> Result<T, DecodeError> {
        T::try_from(x).map_err(|_| DecodeError::OutOfRange { field, value: x })
    }

    /// A scalar integer carried as a protobuf varint (`uint64`, `uint32`, or a `u8` code,
    /// which has the same wire form as an enum).
    macro_rules! varint_scalar {
        ($(#[$doc:meta])* $name:ident, $t:ty, $proto:ident) => {
            $(#[$doc])*
            pub(crate) mod $name {
                use super::*;
                pub(crate) const TYPE: i32 = ty::$proto;
                pub(crate) const REPEATED: bool = false;
                pub(crate) const fn len(_: &$t) -> usize {
                    1
                }
                pub(crate) fn encode(v: &$t, field: u32, out: &mut Vec<u8>) {
                    put_tag(out, field, WT_VARINT);
                    put_varint(out, u64::from(*v));
                }
                pub(crate) fn merge(
                    v: &mut $t,
                    _count: &mut usize,
                    wt: u8,
                    r: &mut Reader<'_>,
                    name: &'static str,
                ) -> Result<(), DecodeError> {
                    if wt != WT_VARINT {
                        return Err(wire(name, wt, "varint"));
                    }
                    *v = narrow(r.varint()?, name)?;
                    Ok(())
                }
                pub(crate) fn check(_: &$t, _: usize, _: &'static str) -> Result<(), DecodeError> {
                    Ok(())
                }
            }
        };
    }

    /// A fixed-size integer array carried as a packed `repeated uint32` (or repeated enum).
    macro_rules! varint_array {
        ($(#[$doc:meta])* $name:ident, $t:ty) => {
            $(#[$doc])*
            pub(crate) mod $name {
                use super::*;
                pub(crate) const TYPE: i32 = ty::UINT32;
                pub(crate) const REPEATED: bool = true;
                pub(crate) const fn len<const N: usize>(_: &[$t; N]) -> usize {
                    N
                }
                pub(crate) fn encode<const N: usize>(v: &[$t; N], field: u32, out: &mut Vec<u8>) {
                    put_packed(out, field, v.iter().map(|&x| u64::from(x)));
                }
                pub(crate) fn merge<const N: usize>(
                    v: &mut [$t; N],
                    count: &mut usize,
                    wt: u8,
                    r: &mut Reader<'_>,
                    name: &'static str,
                ) -> Result<(), DecodeError> {
                    merge_varints(count, wt, r, name, |i, x| {
                        let x: $t = narrow(x, name)?;
                        if let Some(slot) = v.get_mut(i) {
                            *slot = x;
                        }
                        Ok(())
                    })
                }
                pub(crate) fn check<const N: usize>(
                    _: &[$t; N],
                    count: usize,
                    name: &'static str,
                ) -> Result<(), DecodeError> {
                    check_len(name, count, N)
                }
            }
        };
    }

    varint_scalar!(
        /// `uint64`.
        uint64, u64, UINT64
    );
    varint_scalar!(
        /// `uint32`.
        uint32, u32, UINT32
    );
    varint_scalar!(
        /// A `u8` code as `uint32` (or an enum, which has the same wire form).
        code, u8, UINT32
    );

    /// `bool`.
    pub(crate) mod boolean {
        use super::*;
        pub(crate) const TYPE: i32 = ty::BOOL;
        pub(crate) const REPEATED: bool = false;
        pub(crate) const fn len(_: &bool) -> usize {
            1
        }
        pub(crate) fn encode(v: &bool, field: u32, out: &mut Vec<u8>) {
            put_tag(out, field, WT_VARINT);
            put_varint(out, u64::from(*v));
        }
        pub(crate) fn merge(
            v: &mut bool,
            _count: &mut usize,
            wt: u8,
            r: &mut Reader<'_>,
            name: &'static str,
        ) -> Result<(), DecodeError> {
            if wt != WT_VARINT {
                return Err(wire(name, wt, "varint"));
            }
            *v = r.varint()? != 0;
            Ok(())
        }
        pub(crate) fn check(_: &bool, _: usize, _: &'static str) -> Result<(), DecodeError> {
            Ok(())
        }
    }

    /// `string`.
    pub(crate) mod string {
        use super::*;
        pub(crate) const TYPE: i32 = ty::STRING;
        pub(crate) const REPEATED: bool = false;
        pub(crate) fn len(_: &str) -> usize {
            1
        }
        pub(crate) fn encode(v: &str, field: u32, out: &mut Vec<u8>) {
            put_tag(out, field, WT_LEN);
            put_varint(out, v.len() as u64);
            out.extend_from_slice(v.as_bytes());
        }
        pub(crate) fn merge(
            v: &mut String,
            _count: &mut usize,
            wt: u8,
            r: &mut Reader<'_>,
            name: &'static str,
        ) -> Result<(), DecodeError> {
            if wt != WT_LEN {
                return Err(wire(name, wt, "length-delimited"));
            }
            let b = r.len_delimited()?;
            *v = String::from_utf8(b.to_vec()).map_err(|_| DecodeError::Utf8(name))?;
            Ok(())
        }
        pub(crate) fn check(_: &str, _: usize, _: &'static str) -> Result<(), DecodeError> {
            Ok(())
        }
    }

    /// `float` for a scalar `f32`.
    pub(crate) mod float {
        use super::*;
        pub(crate) const TYPE: i32 = ty::FLOAT;
        pub(crate) const REPEATED: bool = false;
        pub(crate) const fn len(_: &f32) -> usize {
            1
        }
        pub(crate) fn encode(v: &f32, field: u32, out: &mut Vec<u8>) {
            put_tag(out, field, WT_I32);
            out.extend_from_slice(&v.to_bits().to_le_bytes());
        }
        pub(crate) fn merge(
            v: &mut f32,
            _count: &mut usize,
            wt: u8,
            r: &mut Reader<'_>,
            name: &'static str,
        ) -> Result<(), DecodeError> {
            if wt != WT_I32 {
                return Err(wire(name, wt, "fixed32"));
            }
            *v = f32::from_bits(r.fixed32()?);
            Ok(())
        }
        pub(crate) fn check(_: &f32, _: usize, _: &'static str) -> Result<(), DecodeError> {
            Ok(())
        }
    }

    /// `repeated float` (packed) for a `[f32; N]`.
    pub(crate) mod floats {
        use super::*;
        pub(crate) const TYPE: i32 = ty::FLOAT;
        pub(crate) const REPEATED: bool = true;
        pub(crate) const fn len<const N: usize>(_: &[f32; N]) -> usize {
            N
        }
        pub(crate) fn encode<const N: usize>(v: &[f32; N], field: u32, out: &mut Vec<u8>) {
            put_tag(out, field, WT_LEN);
            put_varint(out, 4 * N as u64);
            for x in v {
                out.extend_from_slice(&x.to_bits().to_le_bytes());
            }
        }
        pub(crate) fn merge<const N: usize>(
            v: &mut [f32; N],
            count: &mut usize,
            wt: u8,
            r: &mut Reader<'_>,
            name: &'static str,
        ) -> Result<(), DecodeError> {
            let mut push = |bits: u32| {
                if let Some(slot) = v.get_mut(*count) {
                    *slot = f32::from_bits(bits);
                }
                *count += 1;
            };
            match wt {
                WT_LEN => {
                    let b = r.len_delimited()?;
                    if b.len() % 4 != 0 {
                        return Err(DecodeError::Truncated);
                    }
                    for c in b.chunks_exact(4) {
                        push(u32::from_le_bytes([c[0], c[1], c[2], c[3]]));
                    }
                }
                WT_I32 => push(r.fixed32()?),
                _ => return Err(wire(name, wt, "packed float")),
            }
            Ok(())
        }
        pub(crate) fn check<const N: usize>(
            _: &[f32; N],
            count: usize,
            name: &'static str,
        ) -> Result<(), DecodeError> {
            check_len(name, count, N)
        }
    }

    /// `repeated string` for a `Vec<String>` (any length).
    pub(crate) mod strings {
        use super::*;
        pub(crate) const TYPE: i32 = ty::STRING;
        pub(crate) const REPEATED: bool = true;
        pub(crate) fn len(_: &[String]) -> usize {
            0
        }
        pub(crate) fn encode(v: &[String], field: u32, out: &mut Vec<u8>) {
            for x in v {
                string::encode(x, field, out);
            }
        }
        pub(crate) fn merge(
            v: &mut Vec<String>,
            count: &mut usize,
            wt: u8,
            r: &mut Reader<'_>,
            name: &'static str,
        ) -> Result<(), DecodeError> {
            let mut x = String::new();
            string::merge(&mut x, count, wt, r, name)?;
            v.push(x);
            Ok(())
        }
        pub(crate) fn check(_: &[String], _: usize, _: &'static str) -> Result<(), DecodeError> {
            Ok(())
        }
    }

    /// `repeated double` (packed) for a `Vec<f64>` (any length).
    pub(crate) mod doubles {
        use super::*;
        pub(crate) const TYPE: i32 = ty::DOUBLE;
        pub(crate) const REPEATED: bool = true;
        pub(crate) fn len(_: &[f64]) -> usize {
            0
        }
        pub(crate) fn encode(v: &[f64], field: u32, out: &mut Vec<u8>) {
            if v.is_empty() {
                return;
            }
            put_tag(out, field, WT_LEN);
            put_varint(out, 8 * v.len() as u64);
            for x in v {
                out.extend_from_slice(&x.to_bits().to_le_bytes());
            }
        }
        pub(crate) fn merge(
            v: &mut Vec<f64>,
            _count: &mut usize,
            wt: u8,
            r: &mut Reader<'_>,
            name: &'static str,
        ) -> Result<(), DecodeError> {
            match wt {
                WT_LEN => {
                    let b = r.len_delimited()?;
                    if b.len() % 8 != 0 {
                        return Err(DecodeError::Truncated);
                    }
                    for c in b.chunks_exact(8) {
                        let mut w = [0u8; 8];
                        w.copy_from_slice(c);
                        v.push(f64::from_bits(u64::from_le_bytes(w)));
                    }
                }
                WT_I64 => v.push(f64::from_bits(r.fixed64()?)),
                _ => return Err(wire(name, wt, "packed double")),
            }
            Ok(())
        }
        pub(crate) fn check(_: &[f64], _: usize, _: &'static str) -> Result<(), DecodeError> {
            Ok(())
        }
    }

    /// Shared by the packed varint arrays.
    fn merge_varints(
        count: &mut usize,
        wt: u8,
        r: &mut Reader<'_>,
        name: &'static str,
        mut push: impl FnMut(usize, u64) -> Result<(), DecodeError>,
    ) -> Result<(), DecodeError> {
        match wt {
            WT_LEN => {
                let mut inner = Reader::new(r.len_delimited()?);
                while !inner.is_empty() {
                    push(*count, inner.varint()?)?;
                    *count += 1;
                }
            }
            WT_VARINT => {
                push(*count, r.varint()?)?;
                *count += 1;
            }
            _ => return Err(wire(name, wt, "packed varint")),
        }
        Ok(())
    }

    fn put_packed(out: &mut Vec<u8>, field: u32, values: impl Iterator<Item = u64> + Clone) {
        put_tag(out, field, WT_LEN);
        put_varint(out, values.clone().map(|x| varint_len(x) as u64).sum());
        for x in values {
            put_varint(out, x);
        }
    }

    varint_array!(
        /// `repeated uint32` (packed) for a `[u32; N]`.
        uint32s, u32
    );
    varint_array!(
        /// `repeated uint32` (packed, or a repeated enum) for a `[u8; N]` of codes.
        codes, u8
    );

    /// `bytes` for a reserved `[u8; N]`: written only when not all zero (it is zero by
    /// contract), so a normal frame pays nothing for it, and read back bit-exact either way.
    pub(crate) mod reserved {
        use super::*;
        pub(crate) const TYPE: i32 = ty::BYTES;
        pub(crate) const REPEATED: bool = false;
        pub(crate) const fn len<const N: usize>(_: &[u8; N]) -> usize {
            1
        }
        pub(crate) fn encode<const N: usize>(v: &[u8; N], field: u32, out: &mut Vec<u8>) {
            if v.iter().any(|&b| b != 0) {
                put_tag(out, field, WT_LEN);
                put_varint(out, N as u64);
                out.extend_from_slice(v);
            }
        }
        pub(crate) fn merge<const N: usize>(
            v: &mut [u8; N],
            count: &mut usize,
            wt: u8,
            r: &mut Reader<'_>,
            name: &'static str,
        ) -> Result<(), DecodeError> {
            if wt != WT_LEN {
                return Err(wire(name, wt, "length-delimited"));
            }
            let b = r.len_delimited()?;
            if b.len() != N {
                return Err(DecodeError::ArrayLength {
                    field: name,
                    expected: N,
                    got: b.len(),
                });
            }
            v.copy_from_slice(b);
            *count = N;
            Ok(())
        }
        pub(crate) fn check<const N: usize>(
            _: &[u8; N],
            _: usize,
            _: &'static str,
        ) -> Result<(), DecodeError> {
            Ok(())
        }
    }
}

/// One value of a frame, for tables ([`ToCells`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Cell<'a> {
    /// An unsigned integer (sequence numbers, ticks, codes, bit sets, flags).
    U64(u64),
    /// A float, with its exact bits.
    F32(f32),

    /// Text.
    Str(&'a str),
}

/// How a field type becomes table cells: one cell, or one per array element.
pub trait ToCells {
    /// Calls `out` for every cell of the field `name`.
    fn to_cells(
        &self,
        name: &'static str,
        out: &mut dyn FnMut(&'static str, Option<usize>, Cell<'_>),
    );
}

macro_rules! scalar_cells {
    ($($t:ty => $v:ident),+) => {$(
        impl ToCells for $t {
            fn to_cells(&self, name: &'static str, out: &mut dyn FnMut(&'static str, Option<usize>, Cell<'_>)) {
                out(name, None, Cell::$v((*self).into()));
            }
        }
        impl<const N: usize> ToCells for [$t; N] {
            fn to_cells(&self, name: &'static str, out: &mut dyn FnMut(&'static str, Option<usize>, Cell<'_>)) {
                for (i, x) in self.iter().enumerate() {
                    out(name, Some(i), Cell::$v((*x).into()));
                }
            }
        }
    )+};
}
scalar_cells!(u64 => U64, u32 => U64, u8 => U64, f32 => F32);

impl ToCells for bool {
    fn to_cells(
        &self,
        name: &'static str,
        out: &mut dyn FnMut(&'static str, Option<usize>, Cell<'_>),
    ) {
        out(name, None, Cell::U64(u64::from(*self)));
    }
}

/// A list is one cell, its elements joined by `; `, so a table keeps one column per field
/// whatever the list's length (a parameter change's paths and values).
impl ToCells for Vec<String> {
    fn to_cells(
        &self,
        name: &'static str,
        out: &mut dyn FnMut(&'static str, Option<usize>, Cell<'_>),
    ) {
        out(name, None, Cell::Str(&self.join("; ")));
    }
}

/// One cell, as for strings; each value printed exactly (`{:?}` round-trips an f64).
impl ToCells for Vec<f64> {
    fn to_cells(
        &self,
        name: &'static str,
        out: &mut dyn FnMut(&'static str, Option<usize>, Cell<'_>),
    ) {
        let text: Vec<String> = self.iter().map(|x| format!("{x:?}")).collect();
        out(name, None, Cell::Str(&text.join("; ")));
    }
}

impl ToCells for String {
    fn to_cells(
        &self,
        name: &'static str,
        out: &mut dyn FnMut(&'static str, Option<usize>, Cell<'_>),
    ) {
        out(name, None, Cell::Str(self));
    }
}

/// Declares a message: its fully qualified protobuf name, one line per field
/// (`number => field: codec [enum "exo.Name"]`), and generates `NAME`, `FIELDS`, `encode` and
/// `decode` from that one table.
macro_rules! proto_message {
    (
        $(#[$meta:meta])*
        $vis:vis struct $codec:ident for $ty:ty = $full_name:literal {
            $( $num:literal => $field:ident : $kind:ident $( enum $enum_name:literal )? , )+
        }
    ) => {
        $(#[$meta])*
        #[derive(Debug)]
        $vis struct $codec;

        impl $codec {
            /// Fully qualified protobuf message name (also the MCAP schema name).
            pub const NAME: &'static str = $full_name;

            /// The field table, in field-number order.
            pub fn fields() -> Vec<$crate::proto::FieldSpec> {
                let probe = <$ty>::default();
                vec![$(
                    $crate::proto::FieldSpec {
                        name: stringify!($field),
                        number: $num,
                        proto_type: proto_message!(@type $kind $( $enum_name )?),
                        repeated: $crate::proto::codec::$kind::REPEATED,
                        enum_name: proto_message!(@enum $( $enum_name )?),
                        len: $crate::proto::codec::$kind::len(&probe.$field),
                    },
                )+]
            }

            /// Every value of `f` as table cells, in field order: `(field, element index for
            /// arrays, value)`. Export and plots follow the schema through this, so a field
            /// added to the table appears there too.
            pub fn cells(f: &$ty, out: &mut dyn FnMut(&'static str, Option<usize>, $crate::proto::Cell<'_>)) {
                $( $crate::proto::ToCells::to_cells(&f.$field, stringify!($field), out); )+
            }

            /// Appends the protobuf encoding of `f` to `out`.
            pub fn encode(f: &$ty, out: &mut Vec<u8>) {
                $( $crate::proto::codec::$kind::encode(&f.$field, $num, out); )+
            }

            /// Decodes one message. Unknown fields are skipped; absent fields are zero.
            pub fn decode(buf: &[u8]) -> Result<$ty, $crate::proto::DecodeError> {
                let mut f = <$ty>::default();
                $( #[allow(non_snake_case)] let mut $field: usize = 0; )+
                let mut r = $crate::proto::Reader::new(buf);
                while let Some((number, wt)) = r.tag()? {
                    match number {
                        $( $num => $crate::proto::codec::$kind::merge(
                            &mut f.$field, &mut $field, wt, &mut r, stringify!($field))?, )+
                        _ => r.skip(wt)?,
                    }
                }
                $( $crate::proto::codec::$kind::check(&f.$field, $field, stringify!($field))?; )+
                Ok(f)
            }
        }
    };
    (@type $kind:ident $enum_name:literal) => { $crate::proto::ty::ENUM };
    (@type $kind:ident) => { $crate::proto::codec::$kind::TYPE };
    (@enum $enum_name:literal) => { Some($enum_name) };
    (@enum) => { None };
}
pub(crate) use proto_message;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn varints_round_trip_and_lengths_match() {
        for v in [
            0u64,
            1,
            127,
            128,
            300,
            16_383,
            16_384,
            u32::MAX as u64,
            u64::MAX,
        ] {
            let mut b = Vec::new();
            put_varint(&mut b, v);
            assert_eq!(b.len(), varint_len(v), "{v}");
            assert_eq!(Reader::new(&b).varint(), Ok(v));
        }
        assert_eq!(Reader::new(&[0x80]).varint(), Err(DecodeError::Truncated));
        assert_eq!(
            Reader::new(&[0xff; 11]).varint(),
            Err(DecodeError::VarintOverflow)
        );
    }

    #[test]
    fn bad_tags_are_errors() {
        assert!(Reader::new(&[0x00]).tag().is_err()); // field 0
        assert!(Reader::new(&[0x0b]).tag().is_err()); // wire type 3 (group)
        assert_eq!(Reader::new(&[]).tag(), Ok(None));
    }
}
