//! The one gate every result passes before it is printed or written: a
//! serde serializer that writes nothing and fails on the first non-finite
//! number, naming its path in the document (`path.point[3].stress_pa`).
//! JSON has no NaN or inf (serde_json silently writes `null`), and a NaN E
//! or ν is a failed run, never a result.

use serde::ser::{self, Serialize};
use std::fmt;

/// Fields that may legitimately be +inf, by their key: inputs whose inf is
/// a documented value (`kn_over_ks = inf`: ks = 0, central bonds;
/// `yield_stretch = inf`: no yield; `saturation_stretch = inf`: no
/// softening).
const INFINITE_ALLOWED: [&str; 3] = ["kn_over_ks", "yield_stretch", "saturation_stretch"];

/// The path of the first non-finite number in `value`, with the number.
pub fn first_non_finite<T: Serialize + ?Sized>(value: &T) -> Option<(String, f64)> {
    let mut c = Checker { path: Vec::new() };
    match value.serialize(&mut c) {
        Ok(()) => None,
        Err(Found(path, v)) => Some((path, v)),
    }
}

struct Checker {
    path: Vec<String>,
}

#[derive(Debug)]
struct Found(String, f64);

impl fmt::Display for Found {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "non-finite value {} at {}", self.1, self.0)
    }
}

impl std::error::Error for Found {}

impl ser::Error for Found {
    fn custom<T: fmt::Display>(msg: T) -> Self {
        Found(msg.to_string(), f64::NAN)
    }
}

impl Checker {
    fn float(&self, v: f64) -> Result<(), Found> {
        if v.is_finite() {
            return Ok(());
        }
        let key = self.path.last().map(String::as_str).unwrap_or("");
        if v == f64::INFINITY && INFINITE_ALLOWED.contains(&key) {
            return Ok(());
        }
        let mut p = String::new();
        for seg in &self.path {
            if !seg.starts_with('[') && !p.is_empty() {
                p.push('.');
            }
            p.push_str(seg);
        }
        Err(Found(if p.is_empty() { "(top)".into() } else { p }, v))
    }

    fn nested<T: Serialize + ?Sized>(&mut self, seg: String, v: &T) -> Result<(), Found> {
        self.path.push(seg);
        let r = v.serialize(&mut *self);
        self.path.pop();
        r
    }
}

/// Sequences and maps count their elements for the path.
struct Compound<'a> {
    c: &'a mut Checker,
    index: usize,
    key: Option<String>,
}

macro_rules! ok_scalar {
    ($($name:ident: $t:ty),*) => {
        $(fn $name(self, _v: $t) -> Result<(), Found> { Ok(()) })*
    };
}

impl<'a> ser::Serializer for &'a mut Checker {
    type Ok = ();
    type Error = Found;
    type SerializeSeq = Compound<'a>;
    type SerializeTuple = Compound<'a>;
    type SerializeTupleStruct = Compound<'a>;
    type SerializeTupleVariant = Compound<'a>;
    type SerializeMap = Compound<'a>;
    type SerializeStruct = Compound<'a>;
    type SerializeStructVariant = Compound<'a>;

    ok_scalar!(serialize_bool: bool, serialize_i8: i8, serialize_i16: i16, serialize_i32: i32,
        serialize_i64: i64, serialize_u8: u8, serialize_u16: u16, serialize_u32: u32,
        serialize_u64: u64, serialize_char: char, serialize_str: &str, serialize_bytes: &[u8]);

    fn serialize_f32(self, v: f32) -> Result<(), Found> {
        self.float(v as f64)
    }
    fn serialize_f64(self, v: f64) -> Result<(), Found> {
        self.float(v)
    }
    fn serialize_none(self) -> Result<(), Found> {
        Ok(())
    }
    fn serialize_some<T: Serialize + ?Sized>(self, v: &T) -> Result<(), Found> {
        v.serialize(self)
    }
    fn serialize_unit(self) -> Result<(), Found> {
        Ok(())
    }
    fn serialize_unit_struct(self, _: &'static str) -> Result<(), Found> {
        Ok(())
    }
    fn serialize_unit_variant(self, _: &'static str, _: u32, _: &'static str) -> Result<(), Found> {
        Ok(())
    }
    fn serialize_newtype_struct<T: Serialize + ?Sized>(
        self,
        _: &'static str,
        v: &T,
    ) -> Result<(), Found> {
        v.serialize(self)
    }
    fn serialize_newtype_variant<T: Serialize + ?Sized>(
        self,
        _: &'static str,
        _: u32,
        variant: &'static str,
        v: &T,
    ) -> Result<(), Found> {
        self.nested(variant.to_string(), v)
    }
    fn serialize_seq(self, _: Option<usize>) -> Result<Compound<'a>, Found> {
        Ok(Compound {
            c: self,
            index: 0,
            key: None,
        })
    }
    fn serialize_tuple(self, len: usize) -> Result<Compound<'a>, Found> {
        self.serialize_seq(Some(len))
    }
    fn serialize_tuple_struct(self, _: &'static str, len: usize) -> Result<Compound<'a>, Found> {
        self.serialize_seq(Some(len))
    }
    fn serialize_tuple_variant(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        len: usize,
    ) -> Result<Compound<'a>, Found> {
        self.serialize_seq(Some(len))
    }
    fn serialize_map(self, _: Option<usize>) -> Result<Compound<'a>, Found> {
        self.serialize_seq(None)
    }
    fn serialize_struct(self, _: &'static str, _: usize) -> Result<Compound<'a>, Found> {
        self.serialize_seq(None)
    }
    fn serialize_struct_variant(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        _: usize,
    ) -> Result<Compound<'a>, Found> {
        self.serialize_seq(None)
    }
}

impl Compound<'_> {
    fn element<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), Found> {
        let seg = format!("[{}]", self.index);
        self.index += 1;
        self.c.nested(seg, v)
    }
    fn field<T: Serialize + ?Sized>(&mut self, key: &str, v: &T) -> Result<(), Found> {
        self.c.nested(key.to_string(), v)
    }
}

/// The four positional compounds (sequences, tuples, tuple structs and
/// variants) all count their elements for the path.
macro_rules! positional {
    ($($tr:ident: $method:ident),*) => {
        $(impl ser::$tr for Compound<'_> {
            type Ok = ();
            type Error = Found;
            fn $method<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), Found> {
                self.element(v)
            }
            fn end(self) -> Result<(), Found> {
                Ok(())
            }
        })*
    };
}

positional!(
    SerializeSeq: serialize_element,
    SerializeTuple: serialize_element,
    SerializeTupleStruct: serialize_field,
    SerializeTupleVariant: serialize_field
);

impl ser::SerializeMap for Compound<'_> {
    type Ok = ();
    type Error = Found;
    fn serialize_key<T: Serialize + ?Sized>(&mut self, k: &T) -> Result<(), Found> {
        // Keys are strings or numbers here; their text names the path.
        self.key = Some(
            serde_json::to_string(k)
                .map_or_else(|_| "?".to_string(), |s| s.trim_matches('"').to_string()),
        );
        Ok(())
    }
    fn serialize_value<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), Found> {
        let key = self.key.take().unwrap_or_default();
        self.field(&key, v)
    }
    fn end(self) -> Result<(), Found> {
        Ok(())
    }
}

impl ser::SerializeStruct for Compound<'_> {
    type Ok = ();
    type Error = Found;
    fn serialize_field<T: Serialize + ?Sized>(
        &mut self,
        key: &'static str,
        v: &T,
    ) -> Result<(), Found> {
        self.field(key, v)
    }
    fn end(self) -> Result<(), Found> {
        Ok(())
    }
}

impl ser::SerializeStructVariant for Compound<'_> {
    type Ok = ();
    type Error = Found;
    fn serialize_field<T: Serialize + ?Sized>(
        &mut self,
        key: &'static str,
        v: &T,
    ) -> Result<(), Found> {
        self.field(key, v)
    }
    fn end(self) -> Result<(), Found> {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(serde::Serialize)]
    struct Inner {
        stress_pa: f64,
        kn_over_ks: f64,
    }

    #[derive(serde::Serialize)]
    struct Outer {
        e: Option<f64>,
        path: Vec<Inner>,
    }

    #[test]
    fn names_the_first_non_finite_value_and_allows_central_bonds() {
        let ok = Outer {
            e: None,
            path: vec![Inner {
                stress_pa: 1.0,
                kn_over_ks: f64::INFINITY,
            }],
        };
        assert_eq!(first_non_finite(&ok), None);
        let bad = Outer {
            e: Some(2.0),
            path: vec![
                Inner {
                    stress_pa: 1.0,
                    kn_over_ks: 4.5,
                },
                Inner {
                    stress_pa: f64::NAN,
                    kn_over_ks: 4.5,
                },
            ],
        };
        let (p, v) = first_non_finite(&bad).expect("found");
        assert_eq!(p, "path[1].stress_pa");
        assert!(v.is_nan());
        let neg = Inner {
            stress_pa: 0.0,
            kn_over_ks: f64::NEG_INFINITY,
        };
        assert_eq!(
            first_non_finite(&neg).map(|x| x.0),
            Some("kn_over_ks".into())
        );
    }
}
