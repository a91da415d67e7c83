//! A [`Config`](exo_control::Config) as a Rust constant expression, for the firmware's build
//! script: the image then holds its profile as a `static` in flash, so nothing is decoded at
//! boot (no postcard/serde code in the image, no decoder frames on the boot stack).
//!
//! The text is produced through the same `serde::Serialize` derive that writes postcard and
//! TOML, so every field is visited; each `f32` is written as `f32::from_bits(0x…)`, its exact
//! IEEE bits, so the constant is bit-identical to the host's value (the QEMU proof compares the
//! image's re-encoded `Config` with the host's). Struct and enum names are written unqualified:
//! the including module brings the config types into scope. Variants renamed by
//! `rename_all = "snake_case"` are turned back into their Rust names. A field the derive skips
//! (`#[serde(skip)]`) is not serialised, so the caller names its value per struct
//! ([`SkippedField`]); a missing one, or any other mismatch, is a compile error in the firmware,
//! never a silently different value.

use serde::Serialize;
use serde::ser::{self, Impossible};
use std::fmt::{self, Write as _};

/// A field `#[serde(skip)]` leaves out of struct `strukt`, with the expression to fill it.
#[derive(Clone, Copy, Debug)]
pub struct SkippedField {
    /// The struct's serde name.
    pub strukt: &'static str,
    /// The field's Rust name.
    pub field: &'static str,
    /// Its value, as a constant Rust expression.
    pub value: &'static str,
}

/// The skipped fields of exo-control's `Config` types: the joint-kind marker of
/// `ImpedanceConfig<K>` (its type is inferred from the enclosing field).
pub const CONFIG_SKIPPED: &[SkippedField] = &[SkippedField {
    strukt: "ImpedanceConfig",
    field: "kind",
    value: "::core::marker::PhantomData",
}];

/// Why a value has no Rust-literal form here.
#[derive(Debug, thiserror::Error)]
#[error("cannot write the value as a Rust constant: {0}")]
pub struct LiteralError(String);

impl ser::Error for LiteralError {
    fn custom<T: fmt::Display>(msg: T) -> Self {
        LiteralError(msg.to_string())
    }
}

/// `value` as a Rust constant expression.
pub fn to_rust<T: Serialize>(value: &T, skipped: &[SkippedField]) -> Result<String, LiteralError> {
    let mut w = Writer {
        out: String::new(),
        skipped,
    };
    value.serialize(&mut w)?;
    Ok(w.out)
}

/// `drive_side` → `DriveSide`.
fn camel(snake: &str) -> String {
    snake
        .split('_')
        .map(|part| {
            let mut c = part.chars();
            c.next()
                .map(|f| f.to_uppercase().chain(c).collect::<String>())
                .unwrap_or_default()
        })
        .collect()
}

struct Writer<'s> {
    out: String,
    skipped: &'s [SkippedField],
}

/// A sequence, tuple or struct being written; `close` is its closing text.
struct Compound<'a, 's> {
    w: &'a mut Writer<'s>,
    close: &'static str,
    strukt: Option<&'static str>,
}

impl Compound<'_, '_> {
    fn element<T: ?Sized + Serialize>(&mut self, v: &T) -> Result<(), LiteralError> {
        v.serialize(&mut *self.w)?;
        self.w.out.push_str(", ");
        Ok(())
    }

    fn end(self) -> Result<(), LiteralError> {
        if let Some(name) = self.strukt {
            for s in self.w.skipped.iter().filter(|s| s.strukt == name) {
                let _ = write!(self.w.out, "{}: {}, ", s.field, s.value);
            }
        }
        self.w.out.push_str(self.close);
        Ok(())
    }
}

macro_rules! ints {
    ($($m:ident $t:ty),*) => {$(
        fn $m(self, v: $t) -> Result<(), LiteralError> {
            let _ = write!(self.out, "{v}");
            Ok(())
        }
    )*};
}

impl<'a, 's> ser::Serializer for &'a mut Writer<'s> {
    type Ok = ();
    type Error = LiteralError;
    type SerializeSeq = Compound<'a, 's>;
    type SerializeTuple = Compound<'a, 's>;
    type SerializeTupleStruct = Compound<'a, 's>;
    type SerializeTupleVariant = Compound<'a, 's>;
    type SerializeMap = Impossible<(), LiteralError>;
    type SerializeStruct = Compound<'a, 's>;
    type SerializeStructVariant = Compound<'a, 's>;

    fn serialize_bool(self, v: bool) -> Result<(), LiteralError> {
        self.out.push_str(if v { "true" } else { "false" });
        Ok(())
    }
    ints!(serialize_i8 i8, serialize_i16 i16, serialize_i32 i32, serialize_i64 i64,
          serialize_u8 u8, serialize_u16 u16, serialize_u32 u32, serialize_u64 u64);
    fn serialize_f32(self, v: f32) -> Result<(), LiteralError> {
        let _ = write!(self.out, "f32::from_bits({:#010x})", v.to_bits());
        Ok(())
    }
    fn serialize_f64(self, v: f64) -> Result<(), LiteralError> {
        let _ = write!(self.out, "f64::from_bits({:#018x})", v.to_bits());
        Ok(())
    }
    fn serialize_char(self, v: char) -> Result<(), LiteralError> {
        let _ = write!(self.out, "{v:?}");
        Ok(())
    }
    fn serialize_str(self, v: &str) -> Result<(), LiteralError> {
        Err(LiteralError(format!(
            "a string ({v:?}) has no owned constant form"
        )))
    }
    fn serialize_bytes(self, _: &[u8]) -> Result<(), LiteralError> {
        Err(LiteralError("a byte buffer".into()))
    }
    fn serialize_none(self) -> Result<(), LiteralError> {
        self.out.push_str("None");
        Ok(())
    }
    fn serialize_some<T: ?Sized + Serialize>(self, v: &T) -> Result<(), LiteralError> {
        self.out.push_str("Some(");
        v.serialize(&mut *self)?;
        self.out.push(')');
        Ok(())
    }
    fn serialize_unit(self) -> Result<(), LiteralError> {
        self.out.push_str("()");
        Ok(())
    }
    fn serialize_unit_struct(self, name: &'static str) -> Result<(), LiteralError> {
        self.out.push_str(name);
        Ok(())
    }
    fn serialize_unit_variant(
        self,
        name: &'static str,
        _: u32,
        variant: &'static str,
    ) -> Result<(), LiteralError> {
        let _ = write!(self.out, "{name}::{}", camel(variant));
        Ok(())
    }
    fn serialize_newtype_struct<T: ?Sized + Serialize>(
        self,
        name: &'static str,
        v: &T,
    ) -> Result<(), LiteralError> {
        let _ = write!(self.out, "{name}(");
        v.serialize(&mut *self)?;
        self.out.push(')');
        Ok(())
    }
    fn serialize_newtype_variant<T: ?Sized + Serialize>(
        self,
        name: &'static str,
        _: u32,
        variant: &'static str,
        v: &T,
    ) -> Result<(), LiteralError> {
        let _ = write!(self.out, "{name}::{}(", camel(variant));
        v.serialize(&mut *self)?;
        self.out.push(')');
        Ok(())
    }
    fn serialize_seq(self, _: Option<usize>) -> Result<Compound<'a, 's>, LiteralError> {
        self.out.push('[');
        Ok(Compound {
            w: self,
            close: "]",
            strukt: None,
        })
    }
    /// serde writes `[T; N]` as a tuple; a Rust tuple in a config would not compile as an array.
    fn serialize_tuple(self, _: usize) -> Result<Compound<'a, 's>, LiteralError> {
        self.serialize_seq(None)
    }
    fn serialize_tuple_struct(
        self,
        name: &'static str,
        _: usize,
    ) -> Result<Compound<'a, 's>, LiteralError> {
        let _ = write!(self.out, "{name}(");
        Ok(Compound {
            w: self,
            close: ")",
            strukt: None,
        })
    }
    fn serialize_tuple_variant(
        self,
        name: &'static str,
        _: u32,
        variant: &'static str,
        _: usize,
    ) -> Result<Compound<'a, 's>, LiteralError> {
        let _ = write!(self.out, "{name}::{}(", camel(variant));
        Ok(Compound {
            w: self,
            close: ")",
            strukt: None,
        })
    }
    fn serialize_map(self, _: Option<usize>) -> Result<Self::SerializeMap, LiteralError> {
        Err(LiteralError("a map".into()))
    }
    fn serialize_struct(
        self,
        name: &'static str,
        _: usize,
    ) -> Result<Compound<'a, 's>, LiteralError> {
        let _ = write!(self.out, "{name} {{ ");
        Ok(Compound {
            w: self,
            close: "}",
            strukt: Some(name),
        })
    }
    fn serialize_struct_variant(
        self,
        name: &'static str,
        _: u32,
        variant: &'static str,
        _: usize,
    ) -> Result<Compound<'a, 's>, LiteralError> {
        let _ = write!(self.out, "{name}::{} {{ ", camel(variant));
        Ok(Compound {
            w: self,
            close: "}",
            strukt: None,
        })
    }
}

macro_rules! elements {
    ($($tr:ident $m:ident),*) => {$(
        impl ser::$tr for Compound<'_, '_> {
            type Ok = ();
            type Error = LiteralError;
            fn $m<T: ?Sized + Serialize>(&mut self, v: &T) -> Result<(), LiteralError> {
                self.element(v)
            }
            fn end(self) -> Result<(), LiteralError> {
                Compound::end(self)
            }
        }
    )*};
}
elements!(
    SerializeSeq serialize_element,
    SerializeTuple serialize_element,
    SerializeTupleStruct serialize_field,
    SerializeTupleVariant serialize_field
);

macro_rules! fields {
    ($($tr:ident),*) => {$(
        impl ser::$tr for Compound<'_, '_> {
            type Ok = ();
            type Error = LiteralError;
            fn serialize_field<T: ?Sized + Serialize>(
                &mut self,
                key: &'static str,
                v: &T,
            ) -> Result<(), LiteralError> {
                let _ = write!(self.w.out, "{key}: ");
                self.element(v)
            }
            fn end(self) -> Result<(), LiteralError> {
                Compound::end(self)
            }
        }
    )*};
}
fields!(SerializeStruct, SerializeStructVariant);

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Serialize)]
    #[serde(rename_all = "snake_case")]
    enum Where {
        DriveSide,
    }

    #[derive(Serialize)]
    struct Inner {
        gain: f32,
        on: bool,
        ticks: u16,
        at: Where,
        table: [f32; 2],
        #[serde(skip)]
        #[allow(dead_code)]
        marker: (),
    }

    #[test]
    fn floats_keep_their_bits_and_names_their_rust_spelling() {
        let v = Inner {
            gain: 0.1,
            on: true,
            ticks: 5,
            at: Where::DriveSide,
            table: [-0.0, f32::MIN_POSITIVE / 2.0],
            marker: (),
        };
        let skipped = [SkippedField {
            strukt: "Inner",
            field: "marker",
            value: "()",
        }];
        assert_eq!(
            to_rust(&v, &skipped).unwrap(),
            "Inner { gain: f32::from_bits(0x3dcccccd), on: true, ticks: 5, at: Where::DriveSide, \
             table: [f32::from_bits(0x80000000), f32::from_bits(0x00400000), ], marker: (), }"
        );
    }

    #[test]
    fn the_default_config_has_a_literal() {
        let text = to_rust(&exo_control::Config::default(), CONFIG_SKIPPED).unwrap();
        assert!(
            text.starts_with(
                "Config { device: DeviceConfig { torque_sensor: TorqueSensorLocation::Cuff, }, "
            ),
            "{text}"
        );
        assert_eq!(text.matches("kind: ::core::marker::PhantomData").count(), 4);
    }
}
