//! `serde::Deserializer` over a parsed [`Node`], with span-carrying errors.

use crate::{Node, Span, Value};
use serde::de::{self, DeserializeOwned, IntoDeserializer, Visitor};
use std::fmt;

/// A deserialisation error and the span of the value it is about (when known).
#[derive(Debug, Clone, PartialEq)]
pub struct Error {
    /// What is wrong.
    pub message: String,
    /// Where, when known.
    pub span: Option<Span>,
}

impl Error {
    fn at(mut self, span: Span) -> Self {
        if self.span.is_none() {
            self.span = Some(span);
        }
        self
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}
impl std::error::Error for Error {}

impl de::Error for Error {
    fn custom<T: fmt::Display>(msg: T) -> Self {
        Error {
            message: msg.to_string(),
            span: None,
        }
    }
}

/// Deserialises `T` from a parsed node.
///
/// # Errors
/// [`Error`] with the span of the innermost value that did not fit `T`.
pub fn from_node<T: DeserializeOwned>(node: &Node) -> Result<T, Error> {
    T::deserialize(NodeDe(node)).map_err(|e| e.at(node.span))
}

#[derive(Clone, Copy)]
struct NodeDe<'a>(&'a Node);

impl NodeDe<'_> {
    fn invalid(&self, exp: &dyn de::Expected) -> Error {
        let unexp = match &self.0.value {
            Value::Bool(b) => de::Unexpected::Bool(*b),
            Value::Int(i) => match i64::try_from(*i) {
                Ok(v) => de::Unexpected::Signed(v),
                Err(_) => de::Unexpected::Other("a large integer"),
            },
            Value::Float(f) => de::Unexpected::Float(*f),
            Value::Str(s) => de::Unexpected::Str(s),
            Value::Char(c) => de::Unexpected::Char(*c),
            Value::Unit => de::Unexpected::Unit,
            Value::Ident(s) => de::Unexpected::Other(leak_ident(s)),
            other => de::Unexpected::Other(other.describe()),
        };
        <Error as de::Error>::invalid_type(unexp, exp).at(self.0.span)
    }
}

fn leak_ident(s: &str) -> &'static str {
    // `Unexpected::Other` wants a &'static str; identifiers in error paths are rare and short,
    // so describe them generically rather than leaking memory.
    let _ = s;
    "an identifier"
}

macro_rules! forward_to_any {
    ($($m:ident)*) => {$(
        fn $m<V: Visitor<'de>>(self, v: V) -> Result<V::Value, Error> { self.deserialize_any(v) }
    )*};
}

impl<'de> de::Deserializer<'de> for NodeDe<'_> {
    type Error = Error;

    fn deserialize_any<V: Visitor<'de>>(self, v: V) -> Result<V::Value, Error> {
        let span = self.0.span;
        let r = match &self.0.value {
            Value::Bool(b) => v.visit_bool(*b),
            Value::Int(i) => {
                if let Ok(x) = i64::try_from(*i) {
                    v.visit_i64(x)
                } else if let Ok(x) = u64::try_from(*i) {
                    v.visit_u64(x)
                } else {
                    v.visit_i128(*i)
                }
            }
            Value::Float(f) => v.visit_f64(*f),
            Value::Str(s) => v.visit_str(s),
            Value::Char(c) => v.visit_char(*c),
            Value::Unit => v.visit_unit(),
            Value::Option(None) => v.visit_none(),
            Value::Option(Some(inner)) => v.visit_some(NodeDe(inner)),
            Value::List(items) | Value::Tuple(items) | Value::Named { items, .. } => {
                v.visit_seq(Seq { items, i: 0 })
            }
            Value::Map(entries) => v.visit_map(MapAcc {
                entries: entries.iter().map(|(k, val)| (Key::Node(k), val)).collect(),
                i: 0,
            }),
            Value::Struct { fields, .. } => v.visit_map(MapAcc {
                entries: fields
                    .iter()
                    .map(|(k, val)| (Key::Ident(&k.name, k.span), val))
                    .collect(),
                i: 0,
            }),
            Value::Ident(s) => v.visit_str(s),
        };
        r.map_err(|e| e.at(span))
    }

    forward_to_any! {
        deserialize_bool deserialize_i8 deserialize_i16 deserialize_i32 deserialize_i64
        deserialize_i128 deserialize_u8 deserialize_u16 deserialize_u32 deserialize_u64
        deserialize_u128 deserialize_f32 deserialize_f64 deserialize_char
        deserialize_bytes deserialize_byte_buf deserialize_map
    }

    fn deserialize_str<V: Visitor<'de>>(self, v: V) -> Result<V::Value, Error> {
        match &self.0.value {
            Value::Str(s) => v.visit_str::<Error>(s).map_err(|e| e.at(self.0.span)),
            _ => Err(self.invalid(&v)),
        }
    }
    fn deserialize_string<V: Visitor<'de>>(self, v: V) -> Result<V::Value, Error> {
        self.deserialize_str(v)
    }

    fn deserialize_option<V: Visitor<'de>>(self, v: V) -> Result<V::Value, Error> {
        let span = self.0.span;
        match &self.0.value {
            Value::Option(None) => v.visit_none(),
            Value::Option(Some(inner)) => v.visit_some(NodeDe(inner)),
            // Implicit `Some`: a bare value for an optional parameter.
            _ => v.visit_some(self),
        }
        .map_err(|e| e.at(span))
    }

    fn deserialize_unit<V: Visitor<'de>>(self, v: V) -> Result<V::Value, Error> {
        match &self.0.value {
            Value::Unit => v.visit_unit(),
            _ => Err(self.invalid(&v)),
        }
    }
    fn deserialize_unit_struct<V: Visitor<'de>>(
        self,
        _name: &'static str,
        v: V,
    ) -> Result<V::Value, Error> {
        match &self.0.value {
            Value::Unit | Value::Ident(_) => v.visit_unit(),
            _ => Err(self.invalid(&v)),
        }
    }
    fn deserialize_newtype_struct<V: Visitor<'de>>(
        self,
        _name: &'static str,
        v: V,
    ) -> Result<V::Value, Error> {
        let span = self.0.span;
        match &self.0.value {
            Value::Named { items, .. } if items.len() == 1 => {
                v.visit_newtype_struct(NodeDe(&items[0]))
            }
            _ => v.visit_newtype_struct(self),
        }
        .map_err(|e| e.at(span))
    }
    fn deserialize_seq<V: Visitor<'de>>(self, v: V) -> Result<V::Value, Error> {
        match &self.0.value {
            Value::List(items) | Value::Tuple(items) | Value::Named { items, .. } => v
                .visit_seq(Seq { items, i: 0 })
                .map_err(|e| e.at(self.0.span)),
            _ => Err(self.invalid(&v)),
        }
    }
    fn deserialize_tuple<V: Visitor<'de>>(self, _len: usize, v: V) -> Result<V::Value, Error> {
        self.deserialize_seq(v)
    }
    fn deserialize_tuple_struct<V: Visitor<'de>>(
        self,
        _name: &'static str,
        _len: usize,
        v: V,
    ) -> Result<V::Value, Error> {
        self.deserialize_seq(v)
    }
    fn deserialize_struct<V: Visitor<'de>>(
        self,
        _name: &'static str,
        _fields: &'static [&'static str],
        v: V,
    ) -> Result<V::Value, Error> {
        match &self.0.value {
            Value::Struct { .. } | Value::Map(_) => self.deserialize_any(v),
            // `()` for a struct whose fields all have defaults.
            Value::Unit => v
                .visit_map(MapAcc {
                    entries: Vec::new(),
                    i: 0,
                })
                .map_err(|e| e.at(self.0.span)),
            _ => Err(self.invalid(&v)),
        }
    }
    fn deserialize_enum<V: Visitor<'de>>(
        self,
        _name: &'static str,
        _variants: &'static [&'static str],
        v: V,
    ) -> Result<V::Value, Error> {
        let span = self.0.span;
        match &self.0.value {
            Value::Ident(s) | Value::Str(s) => v.visit_enum(Enum {
                variant: s,
                variant_span: span,
                content: None,
            }),
            Value::Named { name, .. } => v.visit_enum(Enum {
                variant: &name.name,
                variant_span: name.span,
                content: Some(self.0),
            }),
            Value::Struct {
                name: Some(name), ..
            } => v.visit_enum(Enum {
                variant: &name.name,
                variant_span: name.span,
                content: Some(self.0),
            }),
            _ => Err(self.invalid(&v)),
        }
        .map_err(|e| e.at(span))
    }
    fn deserialize_identifier<V: Visitor<'de>>(self, v: V) -> Result<V::Value, Error> {
        match &self.0.value {
            Value::Ident(s) | Value::Str(s) => {
                v.visit_str::<Error>(s).map_err(|e| e.at(self.0.span))
            }
            _ => Err(self.invalid(&v)),
        }
    }
    fn deserialize_ignored_any<V: Visitor<'de>>(self, v: V) -> Result<V::Value, Error> {
        v.visit_unit()
    }
}

struct Seq<'a> {
    items: &'a [Node],
    i: usize,
}

impl<'de> de::SeqAccess<'de> for Seq<'_> {
    type Error = Error;
    fn next_element_seed<T: de::DeserializeSeed<'de>>(
        &mut self,
        seed: T,
    ) -> Result<Option<T::Value>, Error> {
        match self.items.get(self.i) {
            None => Ok(None),
            Some(n) => {
                self.i += 1;
                seed.deserialize(NodeDe(n))
                    .map(Some)
                    .map_err(|e| e.at(n.span))
            }
        }
    }
    fn size_hint(&self) -> Option<usize> {
        Some(self.items.len() - self.i)
    }
}

enum Key<'a> {
    Node(&'a Node),
    Ident(&'a str, Span),
}

struct MapAcc<'a> {
    entries: Vec<(Key<'a>, &'a Node)>,
    i: usize,
}

impl<'de> de::MapAccess<'de> for MapAcc<'_> {
    type Error = Error;
    fn next_key_seed<K: de::DeserializeSeed<'de>>(
        &mut self,
        seed: K,
    ) -> Result<Option<K::Value>, Error> {
        match self.entries.get(self.i) {
            None => Ok(None),
            Some((Key::Node(k), _)) => seed
                .deserialize(NodeDe(k))
                .map(Some)
                .map_err(|e| e.at(k.span)),
            Some((Key::Ident(name, span), _)) => {
                let d: de::value::StrDeserializer<'_, Error> = name.into_deserializer();
                seed.deserialize(d).map(Some).map_err(|e| e.at(*span))
            }
        }
    }
    fn next_value_seed<V: de::DeserializeSeed<'de>>(&mut self, seed: V) -> Result<V::Value, Error> {
        let (_, v) = &self.entries[self.i];
        self.i += 1;
        seed.deserialize(NodeDe(v)).map_err(|e| e.at(v.span))
    }
}

struct Enum<'a> {
    variant: &'a str,
    variant_span: Span,
    content: Option<&'a Node>,
}

impl<'de, 'a> de::EnumAccess<'de> for Enum<'a> {
    type Error = Error;
    type Variant = Variant<'a>;
    fn variant_seed<V: de::DeserializeSeed<'de>>(
        self,
        seed: V,
    ) -> Result<(V::Value, Variant<'a>), Error> {
        let d: de::value::StrDeserializer<'_, Error> = self.variant.into_deserializer();
        let v = seed.deserialize(d).map_err(|e| e.at(self.variant_span))?;
        Ok((
            v,
            Variant {
                content: self.content,
                span: self.variant_span,
            },
        ))
    }
}

struct Variant<'a> {
    content: Option<&'a Node>,
    span: Span,
}

impl<'de> de::VariantAccess<'de> for Variant<'_> {
    type Error = Error;
    fn unit_variant(self) -> Result<(), Error> {
        match self.content {
            None => Ok(()),
            Some(n) => Err(<Error as de::Error>::custom("this variant takes no data").at(n.span)),
        }
    }
    fn newtype_variant_seed<T: de::DeserializeSeed<'de>>(self, seed: T) -> Result<T::Value, Error> {
        match self.content.map(|n| (n, &n.value)) {
            Some((_, Value::Named { items, .. })) if items.len() == 1 => seed
                .deserialize(NodeDe(&items[0]))
                .map_err(|e| e.at(items[0].span)),
            Some((n, _)) => {
                Err(<Error as de::Error>::custom("expected one value in parentheses").at(n.span))
            }
            None => Err(
                <Error as de::Error>::custom("this variant needs a value: `Name(value)`")
                    .at(self.span),
            ),
        }
    }
    fn tuple_variant<V: Visitor<'de>>(self, _len: usize, v: V) -> Result<V::Value, Error> {
        match self.content {
            Some(
                n @ Node {
                    value: Value::Named { .. },
                    ..
                },
            ) => de::Deserializer::deserialize_seq(NodeDe(n), v),
            Some(n) => Err(<Error as de::Error>::custom("expected `Name(a, b, ..)`").at(n.span)),
            None => Err(<Error as de::Error>::custom(
                "this variant needs values: `Name(a, b, ..)`",
            )
            .at(self.span)),
        }
    }
    fn struct_variant<V: Visitor<'de>>(
        self,
        _fields: &'static [&'static str],
        v: V,
    ) -> Result<V::Value, Error> {
        match self.content {
            Some(
                n @ Node {
                    value: Value::Struct { .. },
                    ..
                },
            ) => de::Deserializer::deserialize_any(NodeDe(n), v),
            Some(n) => {
                Err(<Error as de::Error>::custom("expected `Name(field: value, ..)`").at(n.span))
            }
            None => Err(<Error as de::Error>::custom(
                "this variant needs fields: `Name(field: value, ..)`",
            )
            .at(self.span)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::parse;
    use serde::Deserialize;

    #[derive(Debug, Deserialize, PartialEq, Default)]
    #[serde(default, deny_unknown_fields)]
    struct P {
        radius: u32,
        sigma: f64,
        name: String,
        filter: Filter,
        limit: Option<u32>,
        size: (u32, u32),
        mode: Mode,
    }
    #[derive(Debug, Deserialize, PartialEq, Default)]
    enum Filter {
        #[default]
        Nearest,
        Lanczos3,
    }
    #[derive(Debug, Deserialize, PartialEq, Default)]
    enum Mode {
        #[default]
        Auto,
        Fixed(u32),
    }

    fn de(src: &str) -> Result<P, Error> {
        from_node(&parse(src).unwrap())
    }

    #[test]
    fn deserialises_a_struct() {
        let p = de("(radius: 5, sigma: 2, name: \"x\", filter: Lanczos3, limit: 3, size: (4, 5), mode: Fixed(7))").unwrap();
        assert_eq!(
            p,
            P {
                radius: 5,
                sigma: 2.0,
                name: "x".into(),
                filter: Filter::Lanczos3,
                limit: Some(3),
                size: (4, 5),
                mode: Mode::Fixed(7),
            }
        );
        assert_eq!(de("()").unwrap(), P::default());
        assert_eq!(de("(limit: None)").unwrap().limit, None);
        assert_eq!(de("(limit: Some(2))").unwrap().limit, Some(2));
    }

    #[test]
    fn type_error_points_at_the_value() {
        let src = "(radius: 5, sigma: \"big\")";
        let e = de(src).unwrap_err();
        let s = e.span.unwrap();
        assert_eq!(&src[s.start..s.end], "\"big\"");
        assert!(e.message.contains("f64"), "{}", e.message);
    }

    #[test]
    fn negative_for_unsigned_points_at_the_value() {
        let src = "(radius: -5)";
        let e = de(src).unwrap_err();
        let s = e.span.unwrap();
        assert_eq!(&src[s.start..s.end], "-5");
    }

    #[test]
    fn unknown_field_points_at_the_name() {
        let src = "(radius: 5, sigmaa: 1.0)";
        let e = de(src).unwrap_err();
        let s = e.span.unwrap();
        assert_eq!(&src[s.start..s.end], "sigmaa");
    }

    #[test]
    fn unknown_variant_points_at_it() {
        let src = "(filter: Lanczos)";
        let e = de(src).unwrap_err();
        let s = e.span.unwrap();
        assert_eq!(&src[s.start..s.end], "Lanczos");
        assert!(e.message.contains("Lanczos3"), "{}", e.message);
    }
}
