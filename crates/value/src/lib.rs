//! Typed values that travel between nodes.
//!
//! A port type is a Rust type implementing [`Value`]: a stable type name (used in error messages
//! and in cache keys), a versioned binary encoding, and a content hash
//! `blake3("relievo-value\0", type name, encoding version, bytes)` ([`ContentHash`]).
//! Values travel between nodes as [`AnyValue`] (an `Arc`), so a fan-out costs nothing; they are
//! encoded once, when stored.
//!
//! The encodings are little-endian and length-prefixed ([`Writer`], [`Reader`]), never
//! `std::hash` or a platform-dependent layout, so hashes are stable across runs and machines.

mod codec;
mod hash;
mod primitives;

pub use codec::{DecodeError, Reader, Writer};
pub use hash::{ContentHash, HashParseError, hash_bytes, hash_value_stream};

use std::any::Any;
use std::fmt;
use std::sync::Arc;

/// A type that can flow along a graph edge.
///
/// Implementations must be deterministic: equal values encode to equal bytes on every machine.
/// Bump [`Value::ENCODING_VERSION`] whenever the byte layout changes; the version is part of the
/// content hash, so old cache entries are never misread.
pub trait Value: Send + Sync + 'static {
    /// Stable, human-readable type name (e.g. `"Image"`, `"f64"`), shown in type errors.
    const TYPE_NAME: &'static str;
    /// Version of the byte layout written by [`Value::encode`].
    const ENCODING_VERSION: u32;
    /// Appends the canonical encoding of `self`.
    fn encode(&self, w: &mut Writer);
    /// Reads a value back from the bytes [`Value::encode`] wrote.
    ///
    /// # Errors
    /// [`DecodeError`] when the bytes are truncated or malformed.
    fn decode(r: &mut Reader<'_>) -> Result<Self, DecodeError>
    where
        Self: Sized;
}

/// Describes a [`Value`] type at run time: its name, encoding version and decoder.
#[derive(Clone, Copy)]
pub struct ValueType {
    /// [`Value::TYPE_NAME`].
    pub name: &'static str,
    /// [`Value::ENCODING_VERSION`].
    pub version: u32,
    decode: fn(&[u8]) -> Result<AnyValue, DecodeError>,
}

impl ValueType {
    /// The descriptor of `T`.
    #[must_use]
    pub fn of<T: Value>() -> Self {
        ValueType {
            name: T::TYPE_NAME,
            version: T::ENCODING_VERSION,
            decode: decode_any::<T>,
        }
    }

    /// Decodes a payload (the bytes after the stream header) into a value of this type.
    ///
    /// # Errors
    /// [`DecodeError`] when the payload is malformed.
    pub fn decode_payload(&self, payload: &[u8]) -> Result<AnyValue, DecodeError> {
        (self.decode)(payload)
    }
}

impl fmt::Debug for ValueType {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} (v{})", self.name, self.version)
    }
}

impl PartialEq for ValueType {
    fn eq(&self, other: &Self) -> bool {
        self.name == other.name && self.version == other.version
    }
}
impl Eq for ValueType {}

fn decode_any<T: Value>(payload: &[u8]) -> Result<AnyValue, DecodeError> {
    let mut r = Reader::new(payload);
    let v = T::decode(&mut r)?;
    r.finish()?;
    Ok(AnyValue::new(v))
}

/// Object-safe view of a [`Value`].
pub trait DynValue: Send + Sync + 'static {
    /// Runtime descriptor of the concrete type.
    fn value_type(&self) -> ValueType;
    /// Canonical encoding of the value (payload only).
    fn encode_payload(&self) -> Vec<u8>;
    /// For downcasting.
    fn as_any(&self) -> &dyn Any;
}

impl<T: Value> DynValue for T {
    fn value_type(&self) -> ValueType {
        ValueType::of::<T>()
    }
    fn encode_payload(&self) -> Vec<u8> {
        let mut w = Writer::new();
        self.encode(&mut w);
        w.into_bytes()
    }
    fn as_any(&self) -> &dyn Any {
        self
    }
}

/// A shared, type-erased value.
#[derive(Clone)]
pub struct AnyValue(Arc<dyn DynValue>);

impl AnyValue {
    /// Wraps a value.
    pub fn new<T: Value>(v: T) -> Self {
        AnyValue(Arc::new(v))
    }

    /// Wraps an already shared value without copying it.
    pub fn from_arc<T: Value>(v: Arc<T>) -> Self {
        AnyValue(v)
    }

    /// Runtime type of the value.
    #[must_use]
    pub fn value_type(&self) -> ValueType {
        self.0.value_type()
    }

    /// Borrows the value as `T`, or `None` when it has another type.
    #[must_use]
    pub fn downcast_ref<T: Value>(&self) -> Option<&T> {
        self.0.as_any().downcast_ref::<T>()
    }

    /// The full hashed stream of the value: header (type name, encoding version) + payload.
    /// This is exactly what the store keeps on disk and what [`AnyValue::content_hash`] hashes.
    #[must_use]
    pub fn to_stream(&self) -> Vec<u8> {
        let t = self.value_type();
        let payload = self.0.encode_payload();
        let mut out = stream_header(t.name, t.version);
        out.extend_from_slice(&payload);
        out
    }

    /// Content hash of the value (blake3 over [`AnyValue::to_stream`]).
    #[must_use]
    pub fn content_hash(&self) -> ContentHash {
        hash_bytes(&self.to_stream())
    }
}

impl fmt::Debug for AnyValue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "AnyValue<{}>", self.value_type().name)
    }
}

/// Magic bytes that start every value stream.
pub const STREAM_MAGIC: &[u8; 14] = b"relievo-value\0";

/// The header of a value stream: magic, type name (u16 length + UTF-8) and encoding version.
#[must_use]
pub fn stream_header(type_name: &str, version: u32) -> Vec<u8> {
    let mut w = Writer::new();
    w.raw(STREAM_MAGIC);
    w.str(type_name);
    w.u32(version);
    w.into_bytes()
}

/// Splits a stream into (type name, encoding version, payload).
///
/// # Errors
/// [`DecodeError`] when the header is missing or malformed.
pub fn split_stream(stream: &[u8]) -> Result<(&str, u32, &[u8]), DecodeError> {
    let mut r = Reader::new(stream);
    let magic = r.raw(STREAM_MAGIC.len())?;
    if magic != STREAM_MAGIC {
        return Err(DecodeError::new("not a relievo value stream (bad magic)"));
    }
    let name = r.str()?;
    let version = r.u32()?;
    Ok((name, version, r.rest()))
}

/// Decodes a full stream as `ty`, checking the header matches.
///
/// # Errors
/// [`DecodeError`] on a header for another type or version, or a malformed payload.
pub fn decode_stream(ty: &ValueType, stream: &[u8]) -> Result<AnyValue, DecodeError> {
    let (name, version, payload) = split_stream(stream)?;
    if name != ty.name || version != ty.version {
        return Err(DecodeError::new(format!(
            "stream holds {name} v{version}, expected {} v{}",
            ty.name, ty.version
        )));
    }
    ty.decode_payload(payload)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stream_round_trip_and_hash_is_stable() {
        let v = AnyValue::new(1.5f64);
        let s = v.to_stream();
        let back = decode_stream(&ValueType::of::<f64>(), &s).unwrap();
        assert_eq!(back.downcast_ref::<f64>(), Some(&1.5));
        assert_eq!(
            v.content_hash(),
            hash_bytes(&s),
            "content hash is the hash of the stream"
        );
    }

    #[test]
    fn content_hash_is_golden() {
        // Pinned: the hash of a fixed value must never change across machines or releases.
        // If this fails, the encoding changed: bump ENCODING_VERSION instead.
        assert_eq!(
            AnyValue::new(String::from("relievo"))
                .content_hash()
                .to_hex(),
            "2b8c369d3f6260c71a1f8464737462db0140367334152b3f848cbdfa925d2f4b"
        );
    }

    #[test]
    fn type_mismatch_is_an_error() {
        let s = AnyValue::new(3i64).to_stream();
        assert!(decode_stream(&ValueType::of::<f64>(), &s).is_err());
    }

    #[test]
    fn truncated_stream_is_an_error() {
        let s = AnyValue::new(String::from("hello world")).to_stream();
        assert!(decode_stream(&ValueType::of::<String>(), &s[..s.len() - 3]).is_err());
    }

    #[test]
    fn downcast() {
        let v = AnyValue::new(true);
        assert_eq!(v.downcast_ref::<bool>(), Some(&true));
        assert!(v.downcast_ref::<f64>().is_none());
    }
}
