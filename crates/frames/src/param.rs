//! One value of a run-time parameter, as a parameter set carries it (on the serial link, on the
//! simulator's control channel, in the log's audit events). The path that says which field it
//! sets is the field's profile path, e.g. `compensation.left_knee.inertia.gain`.

/// A parameter value: every settable field of the controller's configuration is a real number,
/// a switch or a count.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum ParamValue {
    /// A real number.
    F32(f32),
    /// A switch.
    Bool(bool),
    /// A count (ticks, frames).
    U32(u32),
}

impl core::fmt::Display for ParamValue {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            // Debug keeps the exponent of very large or small numbers (1e30, not 31 digits).
            ParamValue::F32(x) => write!(f, "{x:?}"),
            ParamValue::Bool(b) => write!(f, "{b}"),
            ParamValue::U32(n) => write!(f, "{n}"),
        }
    }
}

impl ParamValue {
    /// Reads a value as a person types it: `true`/`false`, a whole number, or a real number.
    /// A whole number is a [`ParamValue::U32`]; a real field accepts it too.
    pub fn parse(text: &str) -> Option<ParamValue> {
        match text {
            "true" => Some(ParamValue::Bool(true)),
            "false" => Some(ParamValue::Bool(false)),
            _ => text
                .parse::<u32>()
                .map(ParamValue::U32)
                .ok()
                .or_else(|| text.parse::<f32>().ok().map(ParamValue::F32)),
        }
    }
}
