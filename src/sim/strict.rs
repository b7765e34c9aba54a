//! Strict deserialisation: a struct is read from a JSON object, never from an array.
//!
//! serde's derived `Deserialize` of a struct also takes a sequence of its fields in declaration
//! order, so `[0.3]` would be a `PlannerPatch` with `k_max = 0.3` and `[null, null]` an empty
//! patch. [`Strict`] wraps a `Deserializer` and every value beneath it: where a struct or a
//! struct variant is asked for, a sequence is refused (`invalid type: sequence, expected a JSON
//! object`) at the path of the struct. Sequences stay welcome where a sequence is asked for
//! (`Vec`, arrays, tuples) and under `deserialize_any` (`serde_json::Value`).
//!
//! ```text
//! serde_path_to_error::deserialize(Strict(&mut serde_json::Deserializer))
//!        path of every error ─┘        └─ structs from objects only, at every depth
//! ```
//!
//! Internally tagged enums (`#[serde(tag = "type")]`) buffer their content and read the variant
//! from the buffer, out of this adapter's reach and out of `serde_path_to_error`'s, and a unit
//! variant ignores every other field; so the tagged types of the scenario and the WebSocket
//! implement [`Tagged`] instead: one object of every field of every kind, checked against the
//! `type` as it is read.

use std::fmt;

use serde::de::{
    self, DeserializeSeed, Deserializer, EnumAccess, MapAccess, SeqAccess, Unexpected,
    VariantAccess, Visitor,
};

/// A `Deserializer` whose structs come from maps only (see the module docs).
#[derive(Debug)]
pub struct Strict<D>(pub D);

/// Deserialises a `T` strictly.
pub fn deserialize<'de, D: Deserializer<'de>, T: de::Deserialize<'de>>(
    deserializer: D,
) -> Result<T, D::Error> {
    T::deserialize(Strict(deserializer))
}

/// The error of a required field of a kind that was left out.
pub fn required<T, E: de::Error>(value: Option<T>, field: &'static str) -> Result<T, E> {
    value.ok_or_else(|| E::missing_field(field))
}

/// An object of one of several kinds, tagged by `type` (`{"type": "twist", "linear": […]}`), read
/// as one object of every field of every kind so that each field keeps its JSON path and goes
/// through [`Strict`]. A field the kind does not take is refused, naming it: at its own path when
/// `type` came first, at `type` when it came after.
pub trait Tagged: Sized {
    /// The `type` values (a unit-only enum, `snake_case` as serde names it).
    type Kind: de::DeserializeOwned + Copy;
    /// Every field of every kind as read, all `Option`s.
    type Fields: Default;
    /// Every field name of every kind besides `type`, in the order of [`Tagged::read`].
    const FIELDS: &'static [&'static str];
    /// What the object is, for messages ("a motion").
    const EXPECTING: &'static str;
    /// The `type` string of a kind.
    fn kind_name(kind: Self::Kind) -> &'static str;
    /// The fields a kind takes (a subset of `FIELDS`).
    fn takes(kind: Self::Kind) -> &'static [&'static str];
    /// Reads the value of `FIELDS[i]` into `fields`.
    fn read<'de, A: MapAccess<'de>>(
        fields: &mut Self::Fields,
        i: usize,
        map: &mut A,
    ) -> Result<(), A::Error>;
    /// The value of a kind from its fields (required ones left out → `missing field`).
    fn build<E: de::Error>(kind: Self::Kind, fields: Self::Fields) -> Result<Self, E>;
}

/// `Deserialize::deserialize` of a [`Tagged`] type.
pub fn deserialize_tagged<'de, D: Deserializer<'de>, T: Tagged>(
    deserializer: D,
) -> Result<T, D::Error> {
    deserializer.deserialize_map(TaggedVisitor::<T>(std::marker::PhantomData))
}

struct TaggedVisitor<T>(std::marker::PhantomData<T>);

fn not_taken<E: de::Error>(field: &str, kind: &str, takes: &[&str]) -> E {
    let expected = if takes.is_empty() {
        "no field besides `type`".to_string()
    } else {
        let list: Vec<String> = takes.iter().map(|t| format!("`{t}`")).collect();
        format!("only {}", list.join(", "))
    };
    E::custom(format_args!(
        "unknown field `{field}` for type `{kind}`, which takes {expected}"
    ))
}

impl<'de, T: Tagged> Visitor<'de> for TaggedVisitor<T> {
    type Value = T;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(f, "{} (a JSON object tagged by `type`)", T::EXPECTING)
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<T, A::Error> {
        let mut kind: Option<T::Kind> = None;
        let mut seen = vec![false; T::FIELDS.len()];
        let mut fields = T::Fields::default();
        loop {
            let seed = KeySeed::<T> { kind, seen: &seen };
            let Some(key) = map.next_key_seed(seed)? else {
                break;
            };
            match key {
                None => {
                    kind = Some(map.next_value_seed(KindSeed::<T> {
                        seen: &seen,
                        kind: std::marker::PhantomData,
                    })?);
                }
                Some(i) => {
                    seen[i] = true;
                    T::read(&mut fields, i, &mut map)?;
                }
            }
        }
        let kind = kind.ok_or_else(|| de::Error::missing_field("type"))?;
        T::build(kind, fields)
    }
}

/// Reads a key: `None` for `type`, else the index in `FIELDS`; refuses unknown, repeated and
/// (once the kind is known) foreign fields while the key is being read, so the error's path ends
/// in the key.
struct KeySeed<'a, T: Tagged> {
    kind: Option<T::Kind>,
    seen: &'a [bool],
}

impl<'de, T: Tagged> DeserializeSeed<'de> for KeySeed<'_, T> {
    type Value = Option<usize>;
    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<Self::Value, D::Error> {
        d.deserialize_identifier(self)
    }
}

impl<'de, T: Tagged> Visitor<'de> for KeySeed<'_, T> {
    type Value = Option<usize>;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a field name")
    }

    fn visit_str<E: de::Error>(self, key: &str) -> Result<Self::Value, E> {
        if key == "type" {
            return if self.kind.is_some() {
                Err(E::duplicate_field("type"))
            } else {
                Ok(None)
            };
        }
        let Some(i) = T::FIELDS.iter().position(|f| *f == key) else {
            return Err(match self.kind {
                Some(k) => not_taken(key, T::kind_name(k), T::takes(k)),
                None => E::unknown_field(key, T::FIELDS),
            });
        };
        if self.seen[i] {
            return Err(E::duplicate_field(T::FIELDS[i]));
        }
        if let Some(k) = self.kind
            && !T::takes(k).contains(&key)
        {
            return Err(not_taken(key, T::kind_name(k), T::takes(k)));
        }
        Ok(Some(i))
    }
}

/// Reads the `type` and checks the fields read before it.
struct KindSeed<'a, T: Tagged> {
    seen: &'a [bool],
    kind: std::marker::PhantomData<T>,
}

impl<'de, T: Tagged> DeserializeSeed<'de> for KindSeed<'_, T> {
    type Value = T::Kind;
    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<Self::Value, D::Error> {
        let kind = <T::Kind as de::Deserialize>::deserialize(d)?;
        let takes = T::takes(kind);
        for (i, seen) in self.seen.iter().enumerate() {
            if *seen && !takes.contains(&T::FIELDS[i]) {
                return Err(not_taken(T::FIELDS[i], T::kind_name(kind), takes));
            }
        }
        Ok(kind)
    }
}

macro_rules! forward_deserialize {
    ($($method:ident)*) => {$(
        fn $method<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, D::Error> {
            self.0.$method(Wrap::new(visitor))
        }
    )*};
}

macro_rules! forward_integer {
    ($($method:ident)*) => {$(
        fn $method<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, D::Error> {
            self.0.$method(Wrap::integer(visitor))
        }
    )*};
}

impl<'de, D: Deserializer<'de>> Deserializer<'de> for Strict<D> {
    type Error = D::Error;

    forward_deserialize! {
        deserialize_any deserialize_bool deserialize_f32 deserialize_f64 deserialize_char
        deserialize_str deserialize_string deserialize_bytes deserialize_byte_buf
        deserialize_option deserialize_unit deserialize_seq deserialize_map
        deserialize_identifier deserialize_ignored_any
    }

    forward_integer! {
        deserialize_i8 deserialize_i16 deserialize_i32 deserialize_i64 deserialize_i128
        deserialize_u8 deserialize_u16 deserialize_u32 deserialize_u64 deserialize_u128
    }

    fn deserialize_unit_struct<V: Visitor<'de>>(
        self,
        name: &'static str,
        visitor: V,
    ) -> Result<V::Value, D::Error> {
        self.0.deserialize_unit_struct(name, Wrap::new(visitor))
    }

    fn deserialize_newtype_struct<V: Visitor<'de>>(
        self,
        name: &'static str,
        visitor: V,
    ) -> Result<V::Value, D::Error> {
        self.0.deserialize_newtype_struct(name, Wrap::new(visitor))
    }

    fn deserialize_tuple<V: Visitor<'de>>(
        self,
        len: usize,
        visitor: V,
    ) -> Result<V::Value, D::Error> {
        self.0.deserialize_tuple(len, Wrap::new(visitor))
    }

    fn deserialize_tuple_struct<V: Visitor<'de>>(
        self,
        name: &'static str,
        len: usize,
        visitor: V,
    ) -> Result<V::Value, D::Error> {
        self.0
            .deserialize_tuple_struct(name, len, Wrap::new(visitor))
    }

    fn deserialize_struct<V: Visitor<'de>>(
        self,
        name: &'static str,
        fields: &'static [&'static str],
        visitor: V,
    ) -> Result<V::Value, D::Error> {
        self.0
            .deserialize_struct(name, fields, Wrap::object(visitor))
    }

    fn deserialize_enum<V: Visitor<'de>>(
        self,
        name: &'static str,
        variants: &'static [&'static str],
        visitor: V,
    ) -> Result<V::Value, D::Error> {
        self.0.deserialize_enum(name, variants, Wrap::new(visitor))
    }

    fn is_human_readable(&self) -> bool {
        self.0.is_human_readable()
    }
}

/// A visitor that hands on strict accesses; `object` refuses a sequence.
struct Wrap<V> {
    visitor: V,
    object: bool,
    /// An integer was asked for: a float with no fractional part (`1.0`, an integer to JSON
    /// Schema) is read as that integer.
    integer: bool,
}

impl<V> Wrap<V> {
    fn new(visitor: V) -> Self {
        Self {
            visitor,
            object: false,
            integer: false,
        }
    }
    fn object(visitor: V) -> Self {
        Self {
            object: true,
            ..Self::new(visitor)
        }
    }
    fn integer(visitor: V) -> Self {
        Self {
            integer: true,
            ..Self::new(visitor)
        }
    }
}

macro_rules! forward_visit {
    ($($method:ident($ty:ty))*) => {$(
        fn $method<E: de::Error>(self, v: $ty) -> Result<Self::Value, E> {
            self.visitor.$method(v)
        }
    )*};
}

impl<'de, V: Visitor<'de>> Visitor<'de> for Wrap<V> {
    type Value = V::Value;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        self.visitor.expecting(f)
    }

    forward_visit! {
        visit_bool(bool) visit_i8(i8) visit_i16(i16) visit_i32(i32) visit_i64(i64)
        visit_i128(i128) visit_u8(u8) visit_u16(u16) visit_u32(u32) visit_u64(u64)
        visit_u128(u128) visit_f32(f32) visit_char(char) visit_str(&str)
        visit_borrowed_str(&'de str) visit_string(String) visit_bytes(&[u8])
        visit_borrowed_bytes(&'de [u8]) visit_byte_buf(Vec<u8>)
    }

    fn visit_f64<E: de::Error>(self, v: f64) -> Result<Self::Value, E> {
        // 2⁶³ bounds both casts: every integral f64 below it is exact as an i64 or u64.
        const LIMIT: f64 = 9_223_372_036_854_775_808.0;
        if self.integer && v.fract() == 0.0 && v.abs() < LIMIT {
            if v >= 0.0 {
                self.visitor.visit_u64(v as u64)
            } else {
                self.visitor.visit_i64(v as i64)
            }
        } else {
            self.visitor.visit_f64(v)
        }
    }

    fn visit_none<E: de::Error>(self) -> Result<Self::Value, E> {
        self.visitor.visit_none()
    }

    fn visit_unit<E: de::Error>(self) -> Result<Self::Value, E> {
        self.visitor.visit_unit()
    }

    fn visit_some<D: Deserializer<'de>>(self, d: D) -> Result<Self::Value, D::Error> {
        self.visitor.visit_some(Strict(d))
    }

    fn visit_newtype_struct<D: Deserializer<'de>>(self, d: D) -> Result<Self::Value, D::Error> {
        self.visitor.visit_newtype_struct(Strict(d))
    }

    fn visit_seq<A: SeqAccess<'de>>(self, seq: A) -> Result<Self::Value, A::Error> {
        if self.object {
            return Err(de::Error::invalid_type(Unexpected::Seq, &"a JSON object"));
        }
        self.visitor.visit_seq(StrictSeq(seq))
    }

    fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<Self::Value, A::Error> {
        self.visitor.visit_map(StrictMap(map))
    }

    fn visit_enum<A: EnumAccess<'de>>(self, data: A) -> Result<Self::Value, A::Error> {
        self.visitor.visit_enum(StrictEnum(data))
    }
}

/// A seed that deserialises through [`Strict`].
struct Seed<S>(S);

impl<'de, S: DeserializeSeed<'de>> DeserializeSeed<'de> for Seed<S> {
    type Value = S::Value;
    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<Self::Value, D::Error> {
        self.0.deserialize(Strict(d))
    }
}

struct StrictSeq<A>(A);

impl<'de, A: SeqAccess<'de>> SeqAccess<'de> for StrictSeq<A> {
    type Error = A::Error;
    fn next_element_seed<T: DeserializeSeed<'de>>(
        &mut self,
        seed: T,
    ) -> Result<Option<T::Value>, A::Error> {
        self.0.next_element_seed(Seed(seed))
    }
    fn size_hint(&self) -> Option<usize> {
        self.0.size_hint()
    }
}

struct StrictMap<A>(A);

impl<'de, A: MapAccess<'de>> MapAccess<'de> for StrictMap<A> {
    type Error = A::Error;
    fn next_key_seed<K: DeserializeSeed<'de>>(
        &mut self,
        seed: K,
    ) -> Result<Option<K::Value>, A::Error> {
        self.0.next_key_seed(Seed(seed))
    }
    fn next_value_seed<T: DeserializeSeed<'de>>(&mut self, seed: T) -> Result<T::Value, A::Error> {
        self.0.next_value_seed(Seed(seed))
    }
    fn size_hint(&self) -> Option<usize> {
        self.0.size_hint()
    }
}

struct StrictEnum<A>(A);

impl<'de, A: EnumAccess<'de>> EnumAccess<'de> for StrictEnum<A> {
    type Error = A::Error;
    type Variant = StrictVariant<A::Variant>;
    fn variant_seed<T: DeserializeSeed<'de>>(
        self,
        seed: T,
    ) -> Result<(T::Value, Self::Variant), A::Error> {
        self.0
            .variant_seed(Seed(seed))
            .map(|(value, variant)| (value, StrictVariant(variant)))
    }
}

struct StrictVariant<A>(A);

impl<'de, A: VariantAccess<'de>> VariantAccess<'de> for StrictVariant<A> {
    type Error = A::Error;
    fn unit_variant(self) -> Result<(), A::Error> {
        self.0.unit_variant()
    }
    fn newtype_variant_seed<T: DeserializeSeed<'de>>(self, seed: T) -> Result<T::Value, A::Error> {
        self.0.newtype_variant_seed(Seed(seed))
    }
    fn tuple_variant<V: Visitor<'de>>(self, len: usize, visitor: V) -> Result<V::Value, A::Error> {
        self.0.tuple_variant(len, Wrap::new(visitor))
    }
    fn struct_variant<V: Visitor<'de>>(
        self,
        fields: &'static [&'static str],
        visitor: V,
    ) -> Result<V::Value, A::Error> {
        self.0.struct_variant(fields, Wrap::object(visitor))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Deserialize;

    #[derive(Debug, PartialEq, Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Inner {
        a: Option<f64>,
    }

    #[derive(Debug, PartialEq, Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Outer {
        inner: Inner,
        list: Vec<Inner>,
        pair: [f64; 2],
        maybe: Option<Inner>,
        value: serde_json::Value,
    }

    fn strict<T: for<'de> Deserialize<'de>>(text: &str) -> Result<T, String> {
        let mut de = serde_json::Deserializer::from_str(text);
        serde_path_to_error::deserialize(Strict(&mut de))
            .map_err(|e| format!("{}: {}", e.path().clone(), e.into_inner()))
    }

    #[test]
    fn integral_floats_are_integers_and_nothing_else_is() {
        assert_eq!(strict::<u32>("247.0"), Ok(247));
        assert_eq!(strict::<i64>("-3.0"), Ok(-3));
        assert_eq!(strict::<u64>("1e3"), Ok(1000));
        assert_eq!(strict::<f64>("2.0"), Ok(2.0));
        for text in ["1.5", "-1.0", "1e300", "4294967296.0"] {
            assert!(strict::<u32>(text).is_err(), "{text}");
        }
    }

    #[test]
    fn structs_come_from_objects_at_every_depth() {
        let ok = r#"{"inner": {"a": 1}, "list": [{"a": null}], "pair": [1, 2], "maybe": {}, "value": [[1]]}"#;
        let outer: Outer = strict(ok).unwrap();
        assert_eq!(outer.pair, [1.0, 2.0]);
        // Plain serde takes a struct from a sequence; the adapter refuses it, naming the path.
        assert!(serde_json::from_str::<Inner>("[1]").is_ok());
        assert!(
            strict::<Inner>("[1]")
                .unwrap_err()
                .contains("expected a JSON object")
        );
        for (text, path) in [
            (
                r#"{"inner": [1], "list": [], "pair": [1, 2], "maybe": null, "value": 0}"#,
                "inner",
            ),
            (
                r#"{"inner": {}, "list": [[1]], "pair": [1, 2], "maybe": null, "value": 0}"#,
                "list[0]",
            ),
            (
                r#"{"inner": {}, "list": [], "pair": [1, 2], "maybe": [2], "value": 0}"#,
                "maybe",
            ),
        ] {
            let e = strict::<Outer>(text).unwrap_err();
            assert!(
                e.starts_with(&format!("{path}: invalid type: sequence")),
                "{e}"
            );
        }
    }
}
