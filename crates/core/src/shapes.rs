//! Reading a JSON value of one expected shape, with errors that say which
//! shape came instead: serde's derived structs also take an array, and its
//! optional fields take `null`, neither of which a request means.

use std::fmt;

use serde::de::{self, MapAccess, SeqAccess, Visitor};
use serde::{Deserialize, Deserializer};

/// `expected …, got …`, naming the JSON type that came instead.
pub(crate) fn wrong_shape<E: de::Error>(expected: &str, got: &str) -> E {
    E::custom(format_args!("expected {expected}, got {got}"))
}

/// Deserializes a derived struct from a JSON object only. serde's derived
/// structs also take an array (their fields by position), so a file of
/// models in the robot's place would be reported as a type error inside
/// its first element rather than as the wrong shape.
pub struct ObjectOnly<T> {
    expected: &'static str,
    wanted: std::marker::PhantomData<T>,
}

impl<T> ObjectOnly<T> {
    /// A visitor that says `expected {expected}, got …` for a non-object.
    pub fn new(expected: &'static str) -> Self {
        ObjectOnly {
            expected,
            wanted: std::marker::PhantomData,
        }
    }

    fn shape(&self) -> &'static str {
        self.expected
    }
}

/// The visits of a visitor that wants one shape and says which it got.
/// Each names what it wants with an inherent `fn shape(&self) -> &'static str`.
macro_rules! reject_other_shapes {
    () => {
        fn visit_bool<E: de::Error>(self, _: bool) -> Result<Self::Value, E> {
            Err(wrong_shape(self.shape(), "true or false"))
        }
        fn visit_i64<E: de::Error>(self, _: i64) -> Result<Self::Value, E> {
            Err(wrong_shape(self.shape(), "a number"))
        }
        fn visit_u64<E: de::Error>(self, _: u64) -> Result<Self::Value, E> {
            Err(wrong_shape(self.shape(), "a number"))
        }
        fn visit_f64<E: de::Error>(self, _: f64) -> Result<Self::Value, E> {
            Err(wrong_shape(self.shape(), "a number"))
        }
        fn visit_str<E: de::Error>(self, _: &str) -> Result<Self::Value, E> {
            Err(wrong_shape(self.shape(), "a string"))
        }
        fn visit_unit<E: de::Error>(self) -> Result<Self::Value, E> {
            Err(wrong_shape(self.shape(), "null"))
        }
        fn visit_none<E: de::Error>(self) -> Result<Self::Value, E> {
            Err(wrong_shape(self.shape(), "null"))
        }
    };
}
pub(crate) use reject_other_shapes;

impl<'de, T: Deserialize<'de>> Visitor<'de> for ObjectOnly<T> {
    type Value = T;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str(self.expected)
    }

    fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<T, A::Error> {
        T::deserialize(de::value::MapAccessDeserializer::new(map))
    }

    fn visit_seq<A: SeqAccess<'de>>(self, _: A) -> Result<T, A::Error> {
        Err(wrong_shape(self.expected, "an array"))
    }

    reject_other_shapes!();
}

/// An optional field that holds a value when it is there: `null` is no way
/// of leaving a field out (an absent field takes its default), so it is an
/// error at its pointer rather than a default in disguise.
pub fn present<'de, D: Deserializer<'de>, T: Deserialize<'de>>(
    deserializer: D,
) -> Result<Option<T>, D::Error> {
    match Option::<T>::deserialize(deserializer)? {
        Some(value) => Ok(Some(value)),
        None => Err(de::Error::custom(
            "expected a value, got null (leave the field out to use its default)",
        )),
    }
}
