//! How rewards are spelled in a session log.
//!
//! Rewards are `f64` in the kitchen, but nearly always whole numbers; writing `20` rather than `20.0`
//! keeps logs readable and matches the reference's own JSON. JSON has no infinity, and a layout with
//! `order_bonus = inf` can pay one, so non-finite values are written as the strings `"inf"`, `"-inf"`
//! and `"nan"`, and read back. The spelling itself is the kitchen's ([`kitchen::number_to_json`]), so
//! every JSON coach writes agrees; this module adapts it to serde and to messages. [`Num`] is the
//! number type of every `f64` the server puts on the wire, so none can reach a browser as `null`.

use kitchen::json::non_finite_from_name;
use serde::de::{self, Deserializer, SeqAccess, Visitor};
use serde::ser::{SerializeSeq, Serializer};
use std::fmt;

/// A reward as text, spelled as in the log (used in divergence messages).
pub fn show(x: f64) -> String {
    kitchen::number_to_json(x).to_string()
}

/// Whether two rewards agree (exactly; NaN agrees with NaN so a logged `"nan"` can be verified).
pub fn same(a: f64, b: f64) -> bool {
    a == b || (a.is_nan() && b.is_nan())
}

/// Writes `x` as [`kitchen::number_to_json`] spells it (a number `Value` does not allocate).
fn serialize_one<S: Serializer>(x: f64, s: S) -> Result<S::Ok, S::Error> {
    serde::Serialize::serialize(&kitchen::number_to_json(x), s)
}

/// An `f64` that (de)serializes through [`kitchen::number_to_json`]: `20`, `0.5`, `"inf"`, `"nan"`.
#[derive(Copy, Clone, Debug, Default, PartialEq, PartialOrd)]
pub struct Num(pub f64);

impl From<f64> for Num {
    fn from(x: f64) -> Num {
        Num(x)
    }
}

impl From<Num> for f64 {
    fn from(x: Num) -> f64 {
        x.0
    }
}

impl fmt::Display for Num {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str(&show(self.0))
    }
}

/// The numbers of `xs` as [`Num`]s.
pub fn nums(xs: &[f64]) -> Vec<Num> {
    xs.iter().copied().map(Num).collect()
}

impl serde::Serialize for Num {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        serialize_one(self.0, s)
    }
}

impl<'de> serde::Deserialize<'de> for Num {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Num, D::Error> {
        struct V;
        impl Visitor<'_> for V {
            type Value = Num;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a number or one of \"inf\", \"-inf\", \"nan\"")
            }
            fn visit_i64<E>(self, v: i64) -> Result<Num, E> {
                Ok(Num(v as f64))
            }
            fn visit_u64<E>(self, v: u64) -> Result<Num, E> {
                Ok(Num(v as f64))
            }
            fn visit_f64<E>(self, v: f64) -> Result<Num, E> {
                Ok(Num(v))
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<Num, E> {
                non_finite_from_name(v)
                    .map(Num)
                    .ok_or_else(|| E::invalid_value(de::Unexpected::Str(v), &self))
            }
        }
        d.deserialize_any(V)
    }
}

/// `#[serde(with = "num::scalar")]` for one reward.
pub mod scalar {
    use super::*;

    /// Writes one reward.
    pub fn serialize<S: Serializer>(x: &f64, s: S) -> Result<S::Ok, S::Error> {
        serialize_one(*x, s)
    }

    /// Reads one reward.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        <Num as serde::Deserialize>::deserialize(d).map(|r| r.0)
    }
}

/// `#[serde(with = "num::list")]` for a reward per agent.
pub mod list {
    use super::*;

    /// Writes a list of rewards.
    pub fn serialize<S: Serializer>(xs: &[f64], s: S) -> Result<S::Ok, S::Error> {
        let mut seq = s.serialize_seq(Some(xs.len()))?;
        for x in xs {
            seq.serialize_element(&Num(*x))?;
        }
        seq.end()
    }

    /// Reads a list of rewards.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Vec<f64>;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a list of rewards, one per agent")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut a: A) -> Result<Vec<f64>, A::Error> {
                let mut v = Vec::new();
                while let Some(Num(x)) = a.next_element()? {
                    v.push(x);
                }
                Ok(v)
            }
        }
        d.deserialize_seq(V)
    }
}
