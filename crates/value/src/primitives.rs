//! [`Value`] for the scalar types graphs pass around.

use crate::{DecodeError, Reader, Value, Writer};

impl Value for f64 {
    const TYPE_NAME: &'static str = "f64";
    const ENCODING_VERSION: u32 = 1;
    fn encode(&self, w: &mut Writer) {
        w.f64(*self);
    }
    fn decode(r: &mut Reader<'_>) -> Result<Self, DecodeError> {
        r.f64()
    }
}

impl Value for i64 {
    const TYPE_NAME: &'static str = "i64";
    const ENCODING_VERSION: u32 = 1;
    fn encode(&self, w: &mut Writer) {
        w.i64(*self);
    }
    fn decode(r: &mut Reader<'_>) -> Result<Self, DecodeError> {
        r.i64()
    }
}

impl Value for bool {
    const TYPE_NAME: &'static str = "bool";
    const ENCODING_VERSION: u32 = 1;
    fn encode(&self, w: &mut Writer) {
        w.bool(*self);
    }
    fn decode(r: &mut Reader<'_>) -> Result<Self, DecodeError> {
        r.bool()
    }
}

impl Value for String {
    const TYPE_NAME: &'static str = "String";
    const ENCODING_VERSION: u32 = 1;
    fn encode(&self, w: &mut Writer) {
        w.str(self);
    }
    fn decode(r: &mut Reader<'_>) -> Result<Self, DecodeError> {
        Ok(r.str()?.to_string())
    }
}
