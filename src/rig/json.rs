//! A JSON tree that keeps every object member in order, so duplicate keys can be reported (serde's
//! maps silently keep the last one), and a cursor that knows its JSON path for error messages.

use std::fmt;
use std::path::Path;

use serde::de::{Deserialize, Deserializer, MapAccess, SeqAccess, Visitor};

use crate::error::Error;

/// A parsed JSON value.
#[derive(Clone, Debug, PartialEq)]
pub enum Json {
    /// `null`.
    Null,
    /// `true` or `false`.
    Bool(bool),
    /// A number.
    Number(f64),
    /// A string.
    String(String),
    /// An array.
    Array(Vec<Json>),
    /// Members in file order, duplicates kept.
    Object(Vec<(String, Json)>),
}

impl<'de> Deserialize<'de> for Json {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Json;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a JSON value")
            }
            fn visit_unit<E>(self) -> Result<Json, E> {
                Ok(Json::Null)
            }
            fn visit_bool<E>(self, v: bool) -> Result<Json, E> {
                Ok(Json::Bool(v))
            }
            fn visit_i64<E>(self, v: i64) -> Result<Json, E> {
                Ok(Json::Number(v as f64))
            }
            fn visit_u64<E>(self, v: u64) -> Result<Json, E> {
                Ok(Json::Number(v as f64))
            }
            fn visit_f64<E>(self, v: f64) -> Result<Json, E> {
                Ok(Json::Number(v))
            }
            fn visit_str<E>(self, v: &str) -> Result<Json, E> {
                Ok(Json::String(v.to_owned()))
            }
            fn visit_string<E>(self, v: String) -> Result<Json, E> {
                Ok(Json::String(v))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Json, A::Error> {
                let mut out = Vec::new();
                while let Some(v) = seq.next_element()? {
                    out.push(v);
                }
                Ok(Json::Array(out))
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Json, A::Error> {
                let mut out = Vec::new();
                while let Some((k, v)) = map.next_entry::<String, Json>()? {
                    out.push((k, v));
                }
                Ok(Json::Object(out))
            }
        }
        d.deserialize_any(V)
    }
}

impl Json {
    fn kind(&self) -> &'static str {
        match self {
            Self::Null => "null",
            Self::Bool(_) => "a boolean",
            Self::Number(_) => "a number",
            Self::String(_) => "a string",
            Self::Array(_) => "an array",
            Self::Object(_) => "an object",
        }
    }
}

/// Parses a whole document, turning syntax errors into `line L column C` errors.
pub fn parse_document(file: &Path, text: &str) -> Result<Json, Error> {
    serde_json::from_str::<Json>(text).map_err(|e| Error::Rig {
        file: file.to_owned(),
        place: format!("line {} column {}", e.line(), e.column()),
        message: strip_position(&e.to_string()),
    })
}

fn strip_position(msg: &str) -> String {
    match msg.find(" at line ") {
        Some(i) => msg[..i].to_owned(),
        None => msg.to_owned(),
    }
}

/// A value and the JSON path that reached it.
#[derive(Clone, Copy)]
pub struct Node<'a> {
    /// The file the value came from.
    pub file: &'a Path,
    /// The value.
    pub value: &'a Json,
    path: &'a str,
}

/// An owned path string for a child, built once per access.
pub struct Child<'a> {
    file: &'a Path,
    value: &'a Json,
    path: String,
}

impl<'a> Child<'a> {
    /// A cursor at the child.
    #[must_use]
    pub fn node(&self) -> Node<'_> {
        Node { file: self.file, value: self.value, path: &self.path }
    }
}

impl<'a> Node<'a> {
    /// The cursor at a document root.
    #[must_use]
    pub fn root(file: &'a Path, value: &'a Json) -> Self {
        Node { file, value, path: "" }
    }

    /// The JSON path of this node (`$` at the root).
    #[must_use]
    pub fn path(&self) -> &str {
        if self.path.is_empty() { "$" } else { self.path }
    }

    /// An error at this node.
    #[must_use]
    pub fn error(&self, message: impl Into<String>) -> Error {
        Error::Rig { file: self.file.to_owned(), place: self.path().to_owned(), message: message.into() }
    }

    fn type_error(&self, want: &str) -> Error {
        self.error(format!("expected {want}, found {}", self.value.kind()))
    }

    /// Checks that this is an object whose keys are all in `allowed`, each at most once.
    pub fn object(&self, allowed: &[&str]) -> Result<Object<'a>, Error> {
        let Json::Object(members) = self.value else { return Err(self.type_error("an object")) };
        for (i, (key, _)) in members.iter().enumerate() {
            let at = self.key_path(key);
            if !allowed.contains(&key.as_str()) {
                return Err(Error::Rig {
                    file: self.file.to_owned(),
                    place: at,
                    message: format!("unknown key (expected one of: {})", allowed.join(", ")),
                });
            }
            if members[..i].iter().any(|(k, _)| k == key) {
                return Err(Error::Rig { file: self.file.to_owned(), place: at, message: "duplicate key".into() });
            }
        }
        Ok(Object { file: self.file, members, path: self.path.to_owned() })
    }

    fn key_path(&self, key: &str) -> String {
        if self.path.is_empty() { key.to_owned() } else { format!("{}.{key}", self.path) }
    }

    /// The elements of an array, as children with indexed paths.
    pub fn array(&self) -> Result<Vec<Child<'a>>, Error> {
        let Json::Array(items) = self.value else { return Err(self.type_error("an array")) };
        Ok(items
            .iter()
            .enumerate()
            .map(|(i, v)| Child { file: self.file, value: v, path: format!("{}[{i}]", self.path()) })
            .collect())
    }

    /// A finite number.
    pub fn number(&self) -> Result<f64, Error> {
        match self.value {
            Json::Number(v) if v.is_finite() => Ok(*v),
            Json::Number(_) => Err(self.error("number is not finite")),
            _ => Err(self.type_error("a number")),
        }
    }

    /// A whole number in `range`.
    pub fn integer(&self, range: std::ops::RangeInclusive<u64>) -> Result<u64, Error> {
        let v = self.number()?;
        if v.fract() != 0.0 || v < 0.0 {
            return Err(self.error(format!("expected a whole number, found {v}")));
        }
        let v = v as u64;
        if !range.contains(&v) {
            return Err(self.error(format!("{v} is out of range ({}..={})", range.start(), range.end())));
        }
        Ok(v)
    }

    /// The value as a boolean, or an error naming its path.
    pub fn boolean(&self) -> Result<bool, Error> {
        match self.value {
            Json::Bool(b) => Ok(*b),
            _ => Err(self.type_error("true or false")),
        }
    }

    /// The value as a string, or an error naming its path.
    pub fn string(&self) -> Result<&'a str, Error> {
        match self.value {
            Json::String(s) => Ok(s),
            _ => Err(self.type_error("a string")),
        }
    }

    /// `[x, y, z]` with finite numbers.
    pub fn vec3(&self) -> Result<glam::DVec3, Error> {
        let items = self.array()?;
        if items.len() != 3 {
            return Err(self.error(format!("expected [x, y, z], found {} numbers", items.len())));
        }
        Ok(glam::DVec3::new(items[0].node().number()?, items[1].node().number()?, items[2].node().number()?))
    }
}

/// A checked object: members looked up by key, with paths.
pub struct Object<'a> {
    file: &'a Path,
    members: &'a [(String, Json)],
    path: String,
}

impl<'a> Object<'a> {
    /// The member `key`, if present.
    #[must_use]
    pub fn get(&self, key: &str) -> Option<Child<'a>> {
        self.members.iter().find(|(k, _)| k == key).map(|(_, v)| Child {
            file: self.file,
            value: v,
            path: if self.path.is_empty() { key.to_owned() } else { format!("{}.{key}", self.path) },
        })
    }

    /// The member `key`, or an error naming it.
    pub fn require(&self, key: &str) -> Result<Child<'a>, Error> {
        self.get(key).ok_or_else(|| Error::Rig {
            file: self.file.to_owned(),
            place: if self.path.is_empty() { key.to_owned() } else { format!("{}.{key}", self.path) },
            message: "missing required key".into(),
        })
    }
}
