//! Floats written as their shortest exact decimal and read back with the standard library's
//! correctly rounded parser, so that a resumed or merged run's numbers are bit for bit the
//! uninterrupted run's (serde_json's own float reading may round the last bit differently).
use serde::{Deserialize, Deserializer, Serializer};

/// Writes `v` as a string that reads back to the same bits.
pub fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(&v.to_string())
}

/// Reads what [`serialize`] wrote.
pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    let text = String::deserialize(d)?;
    text.parse().map_err(serde::de::Error::custom)
}

/// The same for an optional float (`null` when absent).
pub mod option {
    use serde::{Deserialize, Deserializer, Serializer};

    /// Writes `v` as a string that reads back to the same bits, or null.
    pub fn serialize<S: Serializer>(v: &Option<f64>, s: S) -> Result<S::Ok, S::Error> {
        match v {
            Some(v) => s.serialize_str(&v.to_string()),
            None => s.serialize_none(),
        }
    }

    /// Reads what [`serialize`] wrote.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
        Option::<String>::deserialize(d)?
            .map(|t| t.parse().map_err(serde::de::Error::custom))
            .transpose()
    }
}
