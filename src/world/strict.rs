//! A deserializer wrapper that makes every fixed-length array exact.
//!
//! serde reads `[f64; 2]` by taking two elements and stopping; toml's array
//! deserializer never checks that nothing is left, so `start = [0.0, 1.0, "x",
//! true]` read as `[0.0, 1.0]`. [`Strict`] wraps a deserializer, and every
//! value inside it (sequence elements, table values, options), and after a
//! visitor has taken what it wants from a sequence counts what is left: any
//! leftover entry is serde's own "invalid length N, expected …" error, the
//! same error a short array gets, so both read alike. Every vector of the
//! world format (`start`, `at`, `estimate`, `r`, `region`, …) is read through
//! it, in one place (`Loader::value`), not key by key.

use std::fmt;

use serde::de::{self, DeserializeSeed, Deserializer, IgnoredAny, MapAccess, SeqAccess, Visitor};

/// `D`, with every array it yields checked for leftover entries.
pub(crate) struct Strict<D>(pub D);

struct StrictVisitor<V>(V);

struct StrictSeed<S>(S);

/// Counts the elements the visitor took, so the leftovers can be counted after.
struct StrictSeq<A> {
    access: A,
    taken: usize,
}

struct StrictMap<A>(A);

macro_rules! forward_deserialize {
    ($($method:ident),* $(,)?) => {
        $(
            fn $method<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, Self::Error> {
                self.0.$method(StrictVisitor(visitor))
            }
        )*
    };
}

impl<'de, D: Deserializer<'de>> Deserializer<'de> for Strict<D> {
    type Error = D::Error;

    forward_deserialize!(
        deserialize_any,
        deserialize_bool,
        deserialize_i8,
        deserialize_i16,
        deserialize_i32,
        deserialize_i64,
        deserialize_i128,
        deserialize_u8,
        deserialize_u16,
        deserialize_u32,
        deserialize_u64,
        deserialize_u128,
        deserialize_f32,
        deserialize_f64,
        deserialize_char,
        deserialize_str,
        deserialize_string,
        deserialize_bytes,
        deserialize_byte_buf,
        deserialize_option,
        deserialize_unit,
        deserialize_seq,
        deserialize_map,
        deserialize_identifier,
    );

    fn deserialize_unit_struct<V: Visitor<'de>>(
        self,
        name: &'static str,
        visitor: V,
    ) -> Result<V::Value, Self::Error> {
        self.0.deserialize_unit_struct(name, StrictVisitor(visitor))
    }

    fn deserialize_newtype_struct<V: Visitor<'de>>(
        self,
        name: &'static str,
        visitor: V,
    ) -> Result<V::Value, Self::Error> {
        self.0
            .deserialize_newtype_struct(name, StrictVisitor(visitor))
    }

    fn deserialize_tuple<V: Visitor<'de>>(
        self,
        len: usize,
        visitor: V,
    ) -> Result<V::Value, Self::Error> {
        self.0.deserialize_tuple(len, StrictVisitor(visitor))
    }

    fn deserialize_tuple_struct<V: Visitor<'de>>(
        self,
        name: &'static str,
        len: usize,
        visitor: V,
    ) -> Result<V::Value, Self::Error> {
        self.0
            .deserialize_tuple_struct(name, len, StrictVisitor(visitor))
    }

    fn deserialize_struct<V: Visitor<'de>>(
        self,
        name: &'static str,
        fields: &'static [&'static str],
        visitor: V,
    ) -> Result<V::Value, Self::Error> {
        self.0
            .deserialize_struct(name, fields, StrictVisitor(visitor))
    }

    // Enums of the world format are plain strings (`kind = "nftsm"`): no
    // variant holds a vector, so their contents need no check.
    fn deserialize_enum<V: Visitor<'de>>(
        self,
        name: &'static str,
        variants: &'static [&'static str],
        visitor: V,
    ) -> Result<V::Value, Self::Error> {
        self.0.deserialize_enum(name, variants, visitor)
    }

    fn deserialize_ignored_any<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, Self::Error> {
        self.0.deserialize_ignored_any(visitor)
    }

    fn is_human_readable(&self) -> bool {
        self.0.is_human_readable()
    }
}

macro_rules! forward_visit {
    ($($method:ident: $t:ty),* $(,)?) => {
        $(
            fn $method<E: de::Error>(self, v: $t) -> Result<Self::Value, E> {
                self.0.$method(v)
            }
        )*
    };
}

impl<'de, V: Visitor<'de>> Visitor<'de> for StrictVisitor<V> {
    type Value = V::Value;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        self.0.expecting(f)
    }

    forward_visit!(
        visit_bool: bool,
        visit_i8: i8,
        visit_i16: i16,
        visit_i32: i32,
        visit_i64: i64,
        visit_i128: i128,
        visit_u8: u8,
        visit_u16: u16,
        visit_u32: u32,
        visit_u64: u64,
        visit_u128: u128,
        visit_f32: f32,
        visit_f64: f64,
        visit_char: char,
        visit_str: &str,
        visit_borrowed_str: &'de str,
        visit_string: String,
        visit_bytes: &[u8],
        visit_borrowed_bytes: &'de [u8],
        visit_byte_buf: Vec<u8>,
    );

    fn visit_none<E: de::Error>(self) -> Result<Self::Value, E> {
        self.0.visit_none()
    }

    fn visit_unit<E: de::Error>(self) -> Result<Self::Value, E> {
        self.0.visit_unit()
    }

    fn visit_some<D: Deserializer<'de>>(self, d: D) -> Result<Self::Value, D::Error> {
        self.0.visit_some(Strict(d))
    }

    fn visit_newtype_struct<D: Deserializer<'de>>(self, d: D) -> Result<Self::Value, D::Error> {
        self.0.visit_newtype_struct(Strict(d))
    }

    fn visit_seq<A: SeqAccess<'de>>(self, access: A) -> Result<Self::Value, A::Error> {
        let mut seq = StrictSeq { access, taken: 0 };
        let value = self.0.visit_seq(&mut seq)?;
        // What the visitor left: a fixed-length array stops early, a list takes all.
        let mut left = 0usize;
        while seq.access.next_element::<IgnoredAny>()?.is_some() {
            left += 1;
        }
        if left > 0 {
            return Err(de::Error::invalid_length(
                seq.taken + left,
                &Taken(seq.taken),
            ));
        }
        Ok(value)
    }

    fn visit_map<A: MapAccess<'de>>(self, access: A) -> Result<Self::Value, A::Error> {
        self.0.visit_map(StrictMap(access))
    }

    fn visit_enum<A: de::EnumAccess<'de>>(self, data: A) -> Result<Self::Value, A::Error> {
        self.0.visit_enum(data)
    }
}

/// serde's words for a fixed-length array, as its array visitors say them.
struct Taken(usize);

impl de::Expected for Taken {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(f, "an array of length {}", self.0)
    }
}

impl<'de, S: DeserializeSeed<'de>> DeserializeSeed<'de> for StrictSeed<S> {
    type Value = S::Value;

    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<Self::Value, D::Error> {
        self.0.deserialize(Strict(d))
    }
}

impl<'de, A: SeqAccess<'de>> SeqAccess<'de> for &mut StrictSeq<A> {
    type Error = A::Error;

    fn next_element_seed<T: DeserializeSeed<'de>>(
        &mut self,
        seed: T,
    ) -> Result<Option<T::Value>, Self::Error> {
        let next = self.access.next_element_seed(StrictSeed(seed))?;
        self.taken += usize::from(next.is_some());
        Ok(next)
    }

    fn size_hint(&self) -> Option<usize> {
        self.access.size_hint()
    }
}

impl<'de, A: MapAccess<'de>> MapAccess<'de> for StrictMap<A> {
    type Error = A::Error;

    fn next_key_seed<K: DeserializeSeed<'de>>(
        &mut self,
        seed: K,
    ) -> Result<Option<K::Value>, Self::Error> {
        self.0.next_key_seed(seed)
    }

    fn next_value_seed<T: DeserializeSeed<'de>>(
        &mut self,
        seed: T,
    ) -> Result<T::Value, Self::Error> {
        self.0.next_value_seed(StrictSeed(seed))
    }

    fn size_hint(&self) -> Option<usize> {
        self.0.size_hint()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Deserialize;

    fn read<T: for<'de> Deserialize<'de>>(text: &str) -> Result<T, String> {
        let text = format!("v = {text}");
        let doc = toml::de::DeTable::parse(&text).map_err(|e| e.to_string())?;
        let (_, v) = doc.into_inner().into_iter().next().expect("one key");
        T::deserialize(Strict(de::IntoDeserializer::into_deserializer(v)))
            .map_err(|e| e.message().to_string())
    }

    #[test]
    fn arrays_must_have_exactly_their_length_at_any_depth() {
        assert_eq!(read::<[f64; 2]>("[1.0, 2.0]"), Ok([1.0, 2.0]));
        assert_eq!(
            read::<[f64; 2]>("[1.0, 2.0, \"x\", true]").unwrap_err(),
            "invalid length 4, expected an array of length 2"
        );
        assert_eq!(
            read::<Vec<[f64; 2]>>("[[1.0, 2.0], [1.0, 2.0, 3.0]]").unwrap_err(),
            "invalid length 3, expected an array of length 2"
        );
        assert_eq!(
            read::<Option<[i64; 2]>>("[1, 3, 5]").unwrap_err(),
            "invalid length 3, expected an array of length 2"
        );
        assert_eq!(read::<Vec<f64>>("[1.0, 2.0, 3.0]"), Ok(vec![1.0, 2.0, 3.0]));
    }
}
