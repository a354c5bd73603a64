//! One struct → one CSV record: a serde serializer that flattens a `#[derive(Serialize)]` struct
//! into named cells, so the type itself is the one list of columns (`metrics.csv`).
//!
//! The `csv` crate writes rows from such a struct but cannot name the columns of a `Vec` field
//! or a nested struct; this serializer only names and formats the cells, and `csv` writes them.
//!
//! | field | columns | cell |
//! |---|---|---|
//! | number, bool, string, unit enum variant | the field's (serde) name | Rust's `Display` (shortest round-trip for floats) |
//! | `Option` | the field's name | empty for `None` |
//! | sequence `xs` | `xs0`, `xs1`, … (name it with `#[serde(rename = "loss_h")]` for `loss_h0`, …) | each element |
//! | nested struct | the nested struct's own field names | as above |
//! | map (string or number keys) | its keys (an empty map: no columns) | each value, as above |

use std::fmt::{self, Display};

use serde::Serialize;
use serde::ser::{self, Impossible};

/// A flattened record: column names and cells, in field order.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FlatRecord {
    /// Column names.
    pub names: Vec<String>,
    /// Cells, one per name.
    pub cells: Vec<String>,
}

/// What cannot be flattened (a data-carrying enum, a map key that is not a scalar, a bare value
/// outside a struct).
#[derive(Debug, Clone, PartialEq)]
pub struct FlattenError(String);

impl Display for FlattenError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "cannot write as a CSV record: {}", self.0)
    }
}

impl std::error::Error for FlattenError {}

impl ser::Error for FlattenError {
    fn custom<T: Display>(msg: T) -> Self {
        Self(msg.to_string())
    }
}

/// Flattens `value`, which must serialize as a struct.
///
/// # Errors
/// A [`FlattenError`] for a top-level value that is not a struct, a field that is a
/// data-carrying enum variant, or a map key that is not a scalar.
pub fn flatten<T: Serialize>(value: &T) -> Result<FlatRecord, FlattenError> {
    let mut record = FlatRecord::default();
    value.serialize(Cell {
        record: &mut record,
        name: String::new(),
        top: true,
    })?;
    Ok(record)
}

/// One named cell (or, for sequences and nested structs, a group of cells). At the top level
/// (`top`) only a struct is accepted.
struct Cell<'a> {
    record: &'a mut FlatRecord,
    name: String,
    top: bool,
}

impl Cell<'_> {
    fn push(self, text: impl Display) -> Result<(), FlattenError> {
        if self.top {
            return Err(unsupported("a bare value outside a struct"));
        }
        self.record.names.push(self.name);
        self.record.cells.push(text.to_string());
        Ok(())
    }
}

/// Collects the fields of a struct (top level or nested).
struct Fields<'a>(&'a mut FlatRecord);

/// Collects the elements of a sequence field.
struct Elements<'a> {
    record: &'a mut FlatRecord,
    name: String,
    index: usize,
}

/// Collects the entries of a map field: each key names a column.
struct Entries<'a> {
    record: &'a mut FlatRecord,
    key: Option<String>,
}

impl ser::SerializeMap for Entries<'_> {
    type Ok = ();
    type Error = FlattenError;

    fn serialize_key<T: ?Sized + Serialize>(&mut self, key: &T) -> Result<(), FlattenError> {
        let mut named = FlatRecord::default();
        key.serialize(Cell {
            record: &mut named,
            name: String::new(),
            top: false,
        })?;
        match <[String; 1]>::try_from(named.cells) {
            Ok([key]) => {
                self.key = Some(key);
                Ok(())
            }
            Err(_) => Err(unsupported("a map key that is not a string or number")),
        }
    }

    fn serialize_value<T: ?Sized + Serialize>(&mut self, value: &T) -> Result<(), FlattenError> {
        let name = self
            .key
            .take()
            .ok_or_else(|| unsupported("a map value without a key"))?;
        value.serialize(Cell {
            record: self.record,
            name,
            top: false,
        })
    }

    fn end(self) -> Result<(), FlattenError> {
        Ok(())
    }
}

impl ser::SerializeStruct for Fields<'_> {
    type Ok = ();
    type Error = FlattenError;

    fn serialize_field<T: ?Sized + Serialize>(
        &mut self,
        key: &'static str,
        value: &T,
    ) -> Result<(), FlattenError> {
        value.serialize(Cell {
            record: self.0,
            name: key.to_string(),
            top: false,
        })
    }

    fn end(self) -> Result<(), FlattenError> {
        Ok(())
    }
}

impl ser::SerializeSeq for Elements<'_> {
    type Ok = ();
    type Error = FlattenError;

    fn serialize_element<T: ?Sized + Serialize>(&mut self, value: &T) -> Result<(), FlattenError> {
        let name = format!("{}{}", self.name, self.index);
        self.index += 1;
        value.serialize(Cell {
            record: self.record,
            name,
            top: false,
        })
    }

    fn end(self) -> Result<(), FlattenError> {
        Ok(())
    }
}

impl ser::SerializeTuple for Elements<'_> {
    type Ok = ();
    type Error = FlattenError;

    fn serialize_element<T: ?Sized + Serialize>(&mut self, value: &T) -> Result<(), FlattenError> {
        ser::SerializeSeq::serialize_element(self, value)
    }

    fn end(self) -> Result<(), FlattenError> {
        Ok(())
    }
}

fn unsupported(what: &str) -> FlattenError {
    FlattenError(format!("{what} is not supported"))
}

/// The scalar methods of a serializer whose every scalar is `self.push(v)`.
macro_rules! scalars_push {
    ($($method:ident: $ty:ty),* $(,)?) => {
        $(fn $method(self, v: $ty) -> Result<(), FlattenError> {
            self.push(v)
        })*
    };
}

impl<'a> ser::Serializer for Cell<'a> {
    type Ok = ();
    type Error = FlattenError;
    type SerializeSeq = Elements<'a>;
    type SerializeTuple = Elements<'a>;
    type SerializeTupleStruct = Impossible<(), FlattenError>;
    type SerializeTupleVariant = Impossible<(), FlattenError>;
    type SerializeMap = Entries<'a>;
    type SerializeStruct = Fields<'a>;
    type SerializeStructVariant = Impossible<(), FlattenError>;

    scalars_push!(
        serialize_bool: bool, serialize_i8: i8, serialize_i16: i16, serialize_i32: i32,
        serialize_i64: i64, serialize_i128: i128, serialize_u8: u8, serialize_u16: u16,
        serialize_u32: u32, serialize_u64: u64, serialize_u128: u128, serialize_f32: f32,
        serialize_f64: f64, serialize_char: char, serialize_str: &str,
    );

    fn serialize_bytes(self, _: &[u8]) -> Result<(), FlattenError> {
        Err(unsupported("a byte string"))
    }

    fn serialize_none(self) -> Result<(), FlattenError> {
        self.push("")
    }

    fn serialize_some<T: ?Sized + Serialize>(self, value: &T) -> Result<(), FlattenError> {
        value.serialize(self)
    }

    fn serialize_unit(self) -> Result<(), FlattenError> {
        self.push("")
    }

    fn serialize_unit_struct(self, _: &'static str) -> Result<(), FlattenError> {
        self.push("")
    }

    fn serialize_unit_variant(
        self,
        _: &'static str,
        _: u32,
        variant: &'static str,
    ) -> Result<(), FlattenError> {
        self.push(variant)
    }

    fn serialize_newtype_struct<T: ?Sized + Serialize>(
        self,
        _: &'static str,
        value: &T,
    ) -> Result<(), FlattenError> {
        value.serialize(self)
    }

    fn serialize_newtype_variant<T: ?Sized + Serialize>(
        self,
        _: &'static str,
        _: u32,
        variant: &'static str,
        _: &T,
    ) -> Result<(), FlattenError> {
        Err(unsupported(&format!(
            "the enum variant `{variant}` with data"
        )))
    }

    fn serialize_seq(self, _: Option<usize>) -> Result<Elements<'a>, FlattenError> {
        if self.top {
            return Err(unsupported("a sequence outside a struct"));
        }
        Ok(Elements {
            record: self.record,
            name: self.name,
            index: 0,
        })
    }

    fn serialize_tuple(self, len: usize) -> Result<Elements<'a>, FlattenError> {
        self.serialize_seq(Some(len))
    }

    fn serialize_tuple_struct(
        self,
        name: &'static str,
        _: usize,
    ) -> Result<Self::SerializeTupleStruct, FlattenError> {
        Err(unsupported(&format!("the tuple struct `{name}`")))
    }

    fn serialize_tuple_variant(
        self,
        _: &'static str,
        _: u32,
        variant: &'static str,
        _: usize,
    ) -> Result<Self::SerializeTupleVariant, FlattenError> {
        Err(unsupported(&format!(
            "the enum variant `{variant}` with data"
        )))
    }

    fn serialize_map(self, _: Option<usize>) -> Result<Entries<'a>, FlattenError> {
        if self.top {
            return Err(unsupported("a map outside a struct"));
        }
        Ok(Entries {
            record: self.record,
            key: None,
        })
    }

    fn serialize_struct(self, _: &'static str, _: usize) -> Result<Fields<'a>, FlattenError> {
        Ok(Fields(self.record))
    }

    fn serialize_struct_variant(
        self,
        _: &'static str,
        _: u32,
        variant: &'static str,
        _: usize,
    ) -> Result<Self::SerializeStructVariant, FlattenError> {
        Err(unsupported(&format!(
            "the enum variant `{variant}` with data"
        )))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeMap;

    #[derive(Serialize)]
    struct Times {
        env_s: f64,
        update_s: f64,
    }

    #[derive(Serialize)]
    #[serde(rename_all = "lowercase")]
    enum Split {
        Test,
    }

    #[derive(Serialize)]
    struct Row {
        update: usize,
        ret: Option<f64>,
        len: Option<f64>,
        #[serde(rename = "loss_h")]
        per_head: Vec<f64>,
        split: Split,
        times: Times,
        ok: bool,
    }

    #[test]
    fn names_follow_fields_sequences_nesting_and_renames() {
        let r = flatten(&Row {
            update: 3,
            ret: None,
            len: Some(2.5),
            per_head: vec![0.1, 1e-7],
            split: Split::Test,
            times: Times {
                env_s: 1.0,
                update_s: 0.25,
            },
            ok: true,
        })
        .expect("flattens");
        assert_eq!(
            r.names,
            [
                "update", "ret", "len", "loss_h0", "loss_h1", "split", "env_s", "update_s", "ok"
            ]
        );
        // Display: shortest round-trip floats, `1` for 1.0, an empty cell for None.
        assert_eq!(
            r.cells,
            [
                "3",
                "",
                "2.5",
                "0.1",
                "0.0000001",
                "test",
                "1",
                "0.25",
                "true"
            ]
        );
        assert_eq!(r.cells[4].parse::<f64>(), Ok(1e-7));
    }

    #[derive(Serialize)]
    struct WithMap<K: Ord + Serialize> {
        first: u8,
        m: BTreeMap<K, f64>,
        last: u8,
    }

    #[test]
    fn map_keys_name_columns_and_an_empty_map_has_none() {
        let m = BTreeMap::from([("score".to_string(), 1.5), ("success_a".to_string(), 50.0)]);
        let r = flatten(&WithMap {
            first: 1,
            m,
            last: 2,
        })
        .expect("flattens");
        assert_eq!(r.names, ["first", "score", "success_a", "last"]);
        assert_eq!(r.cells, ["1", "1.5", "50", "2"]);
        let empty = flatten(&WithMap::<String> {
            first: 1,
            m: BTreeMap::new(),
            last: 2,
        })
        .expect("flattens");
        assert_eq!(empty.names, ["first", "last"]);
    }

    #[test]
    fn bare_values_and_compound_map_keys_are_refused() {
        let e = flatten(&WithMap {
            first: 1,
            m: BTreeMap::from([(vec![1, 2], 1.0)]),
            last: 2,
        })
        .expect_err("a sequence key");
        assert!(e.to_string().contains("map key"), "{e}");
        assert!(flatten(&1.5f64).is_err());
        assert!(flatten(&vec![1, 2]).is_err());
        assert!(flatten(&BTreeMap::from([("a", 1)])).is_err());
    }
}
