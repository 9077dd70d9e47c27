//! ISO 10303-21 (STEP physical file) encoding: values, an entity arena that hands out `#ids` in
//! creation order, and the header.

use std::fmt::Write;

/// One attribute value.
#[derive(Debug, Clone, PartialEq)]
pub enum V {
    /// `$`: unset optional attribute.
    Null,
    /// `*`: attribute derived in a subtype.
    Derived,
    Ref(u32),
    Int(i64),
    Real(f64),
    Str(String),
    /// `.NAME.`
    Enum(&'static str),
    Bool(bool),
    List(Vec<V>),
    /// A typed value of a SELECT, e.g. `IFCLENGTHMEASURE(2.5)`.
    Typed(&'static str, Box<V>),
}

impl V {
    pub fn s(s: impl Into<String>) -> V {
        V::Str(s.into())
    }
    pub fn opt_s(s: Option<&str>) -> V {
        s.map(V::s).unwrap_or(V::Null)
    }
    pub fn refs(ids: &[u32]) -> V {
        V::List(ids.iter().map(|&i| V::Ref(i)).collect())
    }
    pub fn reals(v: &[f64]) -> V {
        V::List(v.iter().map(|&x| V::Real(x)).collect())
    }
    pub fn typed(t: &'static str, v: V) -> V {
        V::Typed(t, Box::new(v))
    }
}

/// Writes a REAL: shortest round-trip decimal, always with a decimal point.
pub fn write_real(out: &mut String, x: f64) {
    // callers check finiteness; keep the file syntactically valid regardless
    let x = if x.is_finite() { x } else { 0.0 };
    let x = if x == 0.0 { 0.0 } else { x }; // no "-0."
    let start = out.len();
    let _ = write!(out, "{x}");
    let s = &out[start..];
    if !s.contains('.') && !s.contains('e') && !s.contains("inf") && !s.contains("NaN") {
        out.push('.');
    }
}

/// Writes a STRING with ISO 10303-21 escapes: `'` doubled, `\` doubled, everything outside
/// printable ASCII as `\X2\hhhh\X0\` (UTF-16 code units).
pub fn write_str(out: &mut String, s: &str) {
    out.push('\'');
    let mut wide: Vec<u16> = Vec::new();
    let flush = |out: &mut String, wide: &mut Vec<u16>| {
        if !wide.is_empty() {
            out.push_str("\\X2\\");
            for u in wide.iter() {
                let _ = write!(out, "{u:04X}");
            }
            out.push_str("\\X0\\");
            wide.clear();
        }
    };
    for ch in s.chars() {
        if (' '..='~').contains(&ch) {
            flush(out, &mut wide);
            match ch {
                '\'' => out.push_str("''"),
                '\\' => out.push_str("\\\\"),
                c => out.push(c),
            }
        } else {
            let mut buf = [0u16; 2];
            wide.extend_from_slice(ch.encode_utf16(&mut buf));
        }
    }
    flush(out, &mut wide);
    out.push('\'');
}

fn write_value(out: &mut String, v: &V) {
    match v {
        V::Null => out.push('$'),
        V::Derived => out.push('*'),
        V::Ref(i) => {
            let _ = write!(out, "#{i}");
        }
        V::Int(i) => {
            let _ = write!(out, "{i}");
        }
        V::Real(x) => write_real(out, *x),
        V::Str(s) => write_str(out, s),
        V::Enum(e) => {
            out.push('.');
            out.push_str(e);
            out.push('.');
        }
        V::Bool(b) => out.push_str(if *b { ".T." } else { ".F." }),
        V::List(items) => {
            out.push('(');
            for (k, it) in items.iter().enumerate() {
                if k > 0 {
                    out.push(',');
                }
                write_value(out, it);
            }
            out.push(')');
        }
        V::Typed(t, inner) => {
            out.push_str(t);
            out.push('(');
            write_value(out, inner);
            out.push(')');
        }
    }
}

/// The DATA section under construction: entities are written as they are added.
#[derive(Debug, Default)]
pub struct Arena {
    data: String,
    next: u32,
    /// Writing IFC4X3 (some entities gained attributes).
    pub(crate) schema_4x3: bool,
}

impl Arena {
    pub fn with_capacity(bytes: usize) -> Self {
        Arena {
            data: String::with_capacity(bytes),
            next: 1,
            schema_4x3: false,
        }
    }

    /// Adds `NAME(args)` and returns its id. `name` is the upper-case entity name.
    pub fn add(&mut self, name: &str, args: &[V]) -> u32 {
        let id = self.next.max(1);
        self.next = id + 1;
        let _ = write!(self.data, "#{id}={name}(");
        for (k, a) in args.iter().enumerate() {
            if k > 0 {
                self.data.push(',');
            }
            write_value(&mut self.data, a);
        }
        self.data.push_str(");\n");
        id
    }

    /// Number of entities so far.
    pub fn len(&self) -> usize {
        self.next.saturating_sub(1) as usize
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The whole file: header and data section.
    pub fn finish(self, header: &Header) -> String {
        let mut out = String::with_capacity(self.data.len() + 1024);
        out.push_str("ISO-10303-21;\nHEADER;\nFILE_DESCRIPTION((");
        write_str(&mut out, &header.view_definition);
        out.push_str("),'2;1');\nFILE_NAME(");
        write_str(&mut out, &header.file_name);
        out.push(',');
        write_str(&mut out, &header.timestamp);
        out.push_str(",(");
        write_str(&mut out, &header.author);
        out.push_str("),(");
        write_str(&mut out, &header.organization);
        out.push_str("),");
        write_str(&mut out, &header.preprocessor);
        out.push(',');
        write_str(&mut out, &header.originating_system);
        out.push_str(",'');\nFILE_SCHEMA((");
        write_str(&mut out, &header.schema);
        out.push_str("));\nENDSEC;\nDATA;\n");
        out.push_str(&self.data);
        out.push_str("ENDSEC;\nEND-ISO-10303-21;\n");
        out
    }
}

/// The STEP header fields.
#[derive(Debug, Clone)]
pub struct Header {
    pub view_definition: String,
    pub file_name: String,
    pub timestamp: String,
    pub author: String,
    pub organization: String,
    pub preprocessor: String,
    pub originating_system: String,
    pub schema: String,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_encode_as_step() {
        let mut a = Arena::with_capacity(0);
        let p = a.add(
            "IFCCARTESIANPOINT",
            &[V::reals(&[0.0, -0.0, 1.5, 1e-5, 500000.0])],
        );
        assert_eq!(p, 1);
        let q = a.add(
            "IFCX",
            &[
                V::s("it's a \\ Grüße"),
                V::Null,
                V::Derived,
                V::Enum("MANHOLE"),
                V::Bool(true),
                V::typed("IFCLENGTHMEASURE", V::Real(2.0)),
                V::refs(&[p]),
            ],
        );
        assert_eq!(q, 2);
        let h = Header {
            view_definition: "ViewDefinition [ReferenceView]".into(),
            file_name: "a.ifc".into(),
            timestamp: "2025-01-01T00:00:00".into(),
            author: "x".into(),
            organization: "y".into(),
            preprocessor: "p".into(),
            originating_system: "o".into(),
            schema: "IFC4".into(),
        };
        let s = a.finish(&h);
        assert!(s.contains("#1=IFCCARTESIANPOINT((0.,0.,1.5,0.00001,500000.));"));
        assert!(s.contains(
            "#2=IFCX('it''s a \\\\ Gr\\X2\\00FC00DF\\X0\\e',$,*,.MANHOLE.,.T.,IFCLENGTHMEASURE(2.),(#1));"
        ), "{s}");
    }
}
