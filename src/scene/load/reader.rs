//! A typed reader over the spanned TOML document.
//!
//! `toml::de::DeTable::parse` keeps the byte span of every key and value. The
//! reader walks that tree table by table, converting values to the types a
//! scene needs and turning every mismatch into a [`SceneError`] that points at
//! the offending value (or at the table header when a key is missing). Every
//! table lists its allowed keys, so an unknown key is reported wherever it is.

use super::SceneError;
use crate::particles::Vec2;
use serde::de::DeserializeOwned;
use std::ops::Range;
use std::path::Path;
use toml::Spanned;
use toml::de::{DeTable, DeValue, ValueDeserializer};

/// A byte range in the scene text.
pub(super) type Span = Range<usize>;

/// A value read from the scene together with where it was written.
#[derive(Clone, Debug)]
pub(super) struct At<T> {
    pub value: T,
    pub span: Span,
}

/// The scene text, for turning byte offsets into lines and columns.
pub(super) struct Source<'a> {
    pub file: &'a Path,
    text: &'a str,
    /// Byte offset at which each line starts.
    line_starts: Vec<usize>,
}

impl<'a> Source<'a> {
    pub fn new(file: &'a Path, text: &'a str) -> Self {
        let line_starts = std::iter::once(0)
            .chain(text.match_indices('\n').map(|(i, _)| i + 1))
            .collect();
        Source {
            file,
            text,
            line_starts,
        }
    }

    /// 1-based line and column (in characters) of a byte offset.
    pub fn position(&self, offset: usize) -> (usize, usize) {
        let offset = offset.min(self.text.len());
        let line = self.line_starts.partition_point(|&s| s <= offset) - 1;
        let start = self.line_starts[line];
        let column = self
            .text
            .get(start..offset)
            .map_or(offset - start, |s| s.chars().count());
        (line + 1, column + 1)
    }

    /// An error at `span`.
    pub fn error(
        &self,
        span: &Span,
        field: impl Into<String>,
        message: impl Into<String>,
    ) -> SceneError {
        let (line, column) = self.position(span.start);
        SceneError {
            file: self.file.to_path_buf(),
            line,
            column,
            field: field.into(),
            message: message.into(),
        }
    }
}

/// One TOML table of the scene and its dotted path (`fluid[0]`, `solver`).
#[derive(Clone)]
pub(super) struct Table<'a> {
    src: &'a Source<'a>,
    table: &'a DeTable<'a>,
    /// The header (`[domain]`, `[[fluid]]`), the inline table, or the file start.
    span: Span,
    path: String,
}

type Value<'a> = Spanned<DeValue<'a>>;

/// How a value's type is named in messages.
fn type_name(v: &DeValue<'_>) -> &'static str {
    match v {
        DeValue::String(_) => "a string",
        DeValue::Integer(_) => "an integer",
        DeValue::Float(_) => "a float",
        DeValue::Boolean(_) => "a boolean",
        DeValue::Datetime(_) => "a date-time",
        DeValue::Array(_) => "an array",
        DeValue::Table(_) => "a table",
    }
}

impl<'a> Table<'a> {
    /// The document root; `span` is the empty span at the start of the file.
    pub fn root(src: &'a Source<'a>, doc: &'a Spanned<DeTable<'a>>) -> Self {
        Table {
            src,
            table: doc.get_ref(),
            span: 0..0,
            path: String::new(),
        }
    }

    /// Where the table starts.
    pub fn span(&self) -> &Span {
        &self.span
    }

    pub fn src(&self) -> &'a Source<'a> {
        self.src
    }

    /// Dotted path of `key` in this table.
    pub fn field(&self, key: &str) -> String {
        if self.path.is_empty() {
            key.to_string()
        } else {
            format!("{}.{key}", self.path)
        }
    }

    /// An error at the table itself (its header).
    pub fn error_here(&self, field: impl Into<String>, message: impl Into<String>) -> SceneError {
        self.src.error(&self.span, field, message)
    }

    pub fn get(&self, key: &str) -> Option<&'a Value<'a>> {
        self.table.get(key)
    }

    /// The span of the key, for errors about the key itself.
    fn key_span(&self, key: &str) -> Option<Span> {
        self.table.get_key_value(key).map(|(k, _)| k.span())
    }

    /// Rejects keys not in `allowed`, reporting the first one in the file.
    /// `hint` may add advice for a particular key.
    pub fn check_keys(
        &self,
        allowed: &[&str],
        what: &str,
        hint: impl Fn(&str) -> Option<&'static str>,
    ) -> Result<(), SceneError> {
        let unknown = self
            .table
            .iter()
            .filter(|(k, _)| !allowed.contains(&k.get_ref().as_ref()))
            .min_by_key(|(k, _)| k.span().start);
        if let Some((k, _)) = unknown {
            let name = k.get_ref().as_ref();
            let mut message = format!("unknown field `{name}` in {what}");
            if let Some(h) = hint(name) {
                message.push_str("; ");
                message.push_str(h);
            } else if allowed.is_empty() {
                message.push_str(" (it takes no fields)");
            } else {
                message.push_str("; expected one of: ");
                message.push_str(&allowed.join(", "));
            }
            return Err(self.src.error(&k.span(), self.field(name), message));
        }
        Ok(())
    }

    fn missing(&self, key: &str, what: &str) -> SceneError {
        self.error_here(
            self.field(key),
            format!("missing required field `{key}` ({what})"),
        )
    }

    fn wrong_type(&self, field: String, v: &Value<'_>, expected: &str) -> SceneError {
        self.src.error(
            &v.span(),
            field,
            format!("expected {expected}, found {}", type_name(v.get_ref())),
        )
    }

    /// A finite number (integer or float) from a value.
    fn number(&self, field: String, v: &Value<'_>) -> Result<f64, SceneError> {
        let x = match v.get_ref() {
            DeValue::Integer(i) => i64::from_str_radix(i.as_str(), i.radix())
                .map(|i| i as f64)
                .map_err(|_| {
                    self.src
                        .error(&v.span(), field.clone(), "integer out of range")
                })?,
            DeValue::Float(f) => f.as_str().parse::<f64>().unwrap_or(f64::NAN),
            _ => return Err(self.wrong_type(field, v, "a number")),
        };
        if x.is_finite() {
            Ok(x)
        } else {
            Err(self.src.error(
                &v.span(),
                field,
                format!("must be a finite number, got {x}"),
            ))
        }
    }

    fn vec2_of(&self, field: String, v: &Value<'_>) -> Result<Vec2, SceneError> {
        let expected = "a pair of numbers [x, y]";
        let DeValue::Array(items) = v.get_ref() else {
            return Err(self.wrong_type(field, v, expected));
        };
        if items.len() != 2 {
            return Err(self.src.error(
                &v.span(),
                field,
                format!(
                    "expected {expected}, found an array of {} values",
                    items.len()
                ),
            ));
        }
        let x = self.number(format!("{field}[0]"), &items[0])?;
        let y = self.number(format!("{field}[1]"), &items[1])?;
        Ok(Vec2::new(x, y))
    }

    pub fn f64(&self, key: &str) -> Result<Option<At<f64>>, SceneError> {
        self.get(key)
            .map(|v| {
                self.number(self.field(key), v).map(|value| At {
                    value,
                    span: v.span(),
                })
            })
            .transpose()
    }

    pub fn req_f64(&self, key: &str, what: &str) -> Result<At<f64>, SceneError> {
        self.f64(key)?.ok_or_else(|| self.missing(key, what))
    }

    pub fn vec2(&self, key: &str) -> Result<Option<At<Vec2>>, SceneError> {
        self.get(key)
            .map(|v| {
                self.vec2_of(self.field(key), v).map(|value| At {
                    value,
                    span: v.span(),
                })
            })
            .transpose()
    }

    pub fn req_vec2(&self, key: &str, what: &str) -> Result<At<Vec2>, SceneError> {
        self.vec2(key)?.ok_or_else(|| self.missing(key, what))
    }

    /// An array of points `[[x, y], ...]`, each with its own span.
    pub fn req_points(&self, key: &str, what: &str) -> Result<At<Vec<At<Vec2>>>, SceneError> {
        let v = self.get(key).ok_or_else(|| self.missing(key, what))?;
        let field = self.field(key);
        let DeValue::Array(items) = v.get_ref() else {
            return Err(self.wrong_type(field, v, "an array of points [[x, y], ...]"));
        };
        let points = items
            .iter()
            .enumerate()
            .map(|(k, p)| {
                self.vec2_of(format!("{field}[{k}]"), p).map(|value| At {
                    value,
                    span: p.span(),
                })
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(At {
            value: points,
            span: v.span(),
        })
    }

    /// An array of numbers `[a, b, ...]`, each with its own span.
    pub fn req_numbers(&self, key: &str, what: &str) -> Result<At<Vec<At<f64>>>, SceneError> {
        let v = self.get(key).ok_or_else(|| self.missing(key, what))?;
        let field = self.field(key);
        let DeValue::Array(items) = v.get_ref() else {
            return Err(self.wrong_type(field, v, "an array of numbers [a, b, ...]"));
        };
        let numbers = items
            .iter()
            .enumerate()
            .map(|(k, x)| {
                self.number(format!("{field}[{k}]"), x).map(|value| At {
                    value,
                    span: x.span(),
                })
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(At {
            value: numbers,
            span: v.span(),
        })
    }

    pub fn string(&self, key: &str) -> Result<Option<At<&'a str>>, SceneError> {
        self.get(key)
            .map(|v| match v.get_ref() {
                DeValue::String(s) => Ok(At {
                    value: s.as_ref(),
                    span: v.span(),
                }),
                _ => Err(self.wrong_type(self.field(key), v, "a string")),
            })
            .transpose()
    }

    pub fn req_string(&self, key: &str, what: &str) -> Result<At<&'a str>, SceneError> {
        self.string(key)?.ok_or_else(|| self.missing(key, what))
    }

    /// A string that must be one of `choices`.
    pub fn choice(&self, key: &str, choices: &[&str]) -> Result<Option<At<&'a str>>, SceneError> {
        let Some(s) = self.string(key)? else {
            return Ok(None);
        };
        if choices.contains(&s.value) {
            Ok(Some(s))
        } else {
            let list = choices
                .iter()
                .map(|c| format!("\"{c}\""))
                .collect::<Vec<_>>()
                .join(", ");
            Err(self.src.error(
                &s.span,
                self.field(key),
                format!("unknown value \"{}\"; expected one of: {list}", s.value),
            ))
        }
    }

    /// A non-negative integer.
    pub fn usize(&self, key: &str) -> Result<Option<At<usize>>, SceneError> {
        let Some(v) = self.get(key) else {
            return Ok(None);
        };
        let field = self.field(key);
        let DeValue::Integer(i) = v.get_ref() else {
            return Err(self.wrong_type(field, v, "a non-negative integer"));
        };
        match usize::from_str_radix(i.as_str().trim_start_matches('+'), i.radix()) {
            Ok(value) => Ok(Some(At {
                value,
                span: v.span(),
            })),
            Err(_) => Err(self.src.error(
                &v.span(),
                field,
                format!("expected a non-negative integer, got {i}"),
            )),
        }
    }

    /// A sub-table (`[name]` or `name = { ... }`); `path` names it in messages.
    pub fn table(&self, key: &str, path: &str) -> Result<Option<Table<'a>>, SceneError> {
        let Some(v) = self.get(key) else {
            return Ok(None);
        };
        match v.get_ref() {
            DeValue::Table(t) => Ok(Some(Table {
                src: self.src,
                table: t,
                span: v.span(),
                path: path.to_string(),
            })),
            _ => Err(self.wrong_type(self.field(key), v, "a table")),
        }
    }

    /// An array of tables (`[[key]]`); element `i` is named `key[i]`.
    pub fn tables(&self, key: &str) -> Result<Vec<Table<'a>>, SceneError> {
        let Some(v) = self.get(key) else {
            return Ok(Vec::new());
        };
        let DeValue::Array(items) = v.get_ref() else {
            return Err(self.wrong_type(
                self.field(key),
                v,
                format!("an array of tables ([[{key}]])").as_str(),
            ));
        };
        items
            .iter()
            .enumerate()
            .map(|(i, item)| {
                let path = format!("{}[{i}]", self.field(key));
                match item.get_ref() {
                    DeValue::Table(t) => Ok(Table {
                        src: self.src,
                        table: t,
                        span: item.span(),
                        path,
                    }),
                    _ => Err(self.wrong_type(path, item, "a table")),
                }
            })
            .collect()
    }

    /// Deserializes the table under `key` with serde (for the `[solver]` and
    /// `[physics]` structs that own their field lists and defaults). Errors
    /// point at the key or value serde complained about.
    pub fn deserialize<T: DeserializeOwned + Default>(
        &self,
        key: &str,
        path: &str,
    ) -> Result<(T, Option<Table<'a>>), SceneError> {
        let Some(t) = self.table(key, path)? else {
            return Ok((T::default(), None));
        };
        let v = self.get(key).expect("table() found it");
        match T::deserialize(ValueDeserializer::from(v.clone())) {
            Ok(value) => Ok((value, Some(t))),
            Err(e) => {
                let span = e.span().unwrap_or_else(|| t.span.clone());
                // The field is the key whose key or value holds the error.
                let field = t
                    .table
                    .iter()
                    .find(|(k, v)| {
                        let (ks, vs) = (k.span(), v.span());
                        ks.contains(&span.start)
                            || vs.contains(&span.start)
                            || vs.start == span.start
                    })
                    .map_or_else(|| path.to_string(), |(k, _)| t.field(k.get_ref()));
                Err(self.src.error(&span, field, plain_types(e.message())))
            }
        }
    }

    /// Span of `key` if present (the value), else the table header.
    pub fn place(&self, key: &str) -> Span {
        self.get(key)
            .map(|v| v.span())
            .or_else(|| self.key_span(key))
            .unwrap_or_else(|| self.span.clone())
    }
}

/// Serde names the Rust type it wanted (`expected usize`, `expected f64`)
/// and speaks of variants and floating point; a scene's author wants to
/// know what to write.
fn plain_types(message: &str) -> String {
    let whole = "expected a whole number (no sign, no decimal point)";
    let mut m = message.to_string();
    for ty in ["usize", "u64", "u32", "u16", "u8"] {
        m = m.replace(&format!("expected {ty}"), whole);
    }
    for (from, to) in [
        ("expected f64", "expected a number"),
        ("expected a boolean", "expected true or false"),
        ("invalid type: ", "wrong type: found "),
        ("floating point `", "the number `"),
        ("integer `", "the integer `"),
        ("boolean `", "`"),
        ("string \"", "the string \""),
        ("unknown variant `", "unknown choice `"),
    ] {
        m = m.replace(from, to);
    }
    m
}
