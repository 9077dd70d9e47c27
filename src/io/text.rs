//! Text formats: PTS (count line, then `x y z [i] [r g b]`) and XYZ / TXT / CSV (whitespace, comma
//! or semicolon separated columns with an optional header line). Read line by line into the
//! columns; nothing but the current line is held besides the cloud.

use super::{check_finite, check_max, fmt_err, normalise_unit, open_input, reservation, ReadOptions};
use crate::cloud::{Attribute, PointCloud};
use crate::error::{Error, Position, Result};
use serde_json::{json, Map, Value};
use std::io::{BufRead, BufReader};
use std::path::Path;

/// Reads lines, counting them, with clear errors for non-text content.
struct Lines<'a> {
    path: &'a Path,
    r: BufReader<std::fs::File>,
    line: String,
    no: u64,
}

impl<'a> Lines<'a> {
    fn new(path: &'a Path, f: std::fs::File) -> Self {
        Lines {
            path,
            r: BufReader::with_capacity(1 << 20, f),
            line: String::new(),
            no: 0,
        }
    }

    /// The next line (with its 1-based number) that is neither empty nor a comment (`#`, `//`)
    /// unless `keep_comments`.
    fn next(&mut self, keep_comments: bool) -> Result<Option<(u64, &str)>> {
        loop {
            self.line.clear();
            let n = self.r.read_line(&mut self.line).map_err(|e| match e.kind() {
                std::io::ErrorKind::InvalidData => fmt_err(
                    self.path,
                    Position::Line(self.no + 1),
                    "not a text file (invalid UTF-8)",
                ),
                _ => Error::io(self.path, e),
            })?;
            if n == 0 {
                return Ok(None);
            }
            self.no += 1;
            let t = self.line.trim();
            if t.is_empty() {
                continue;
            }
            if !keep_comments && (t.starts_with('#') || t.starts_with("//")) {
                continue;
            }
            return Ok(Some((self.no, self.line.trim())));
        }
    }
}

fn num(path: &Path, line: u64, tok: &str, what: &str) -> Result<f64> {
    tok.parse::<f64>().map_err(|_| {
        fmt_err(
            path,
            Position::Line(line),
            format!("`{tok}` is not a number ({what})"),
        )
    })
}

fn color(v: f64) -> u8 {
    v.round().clamp(0.0, 255.0) as u8
}

// ---------------------------------------------------------------------------------------------
// PTS

pub(super) fn read_pts(path: &Path, opts: &ReadOptions, meta: &mut Map<String, Value>) -> Result<PointCloud> {
    let (f, file_len) = open_input(path)?;
    let mut lines = Lines::new(path, f);
    let mut cloud = PointCloud::new();
    let mut cols: Option<usize> = None;
    let mut blocks = 0usize;
    let mut total = 0u64;
    let mut claimed_total = 0u64;
    // Each block: a count line then that many point lines.
    while let Some((count_line, l)) = lines.next(false)? {
        let mut tok = l.split_ascii_whitespace();
        let first = tok.next().unwrap_or("");
        let count: u64 = match (first.parse::<u64>(), tok.next()) {
            (Ok(c), None) => c,
            _ => {
                return Err(fmt_err(
                    path,
                    Position::Line(count_line),
                    if blocks == 0 {
                        "PTS file must start with a point-count line".to_string()
                    } else {
                        format!(
                            "more points than the count line says: expected a new count line after {claimed_total} points, found `{l}`"
                        )
                    },
                ));
            }
        };
        blocks += 1;
        claimed_total += count;
        check_max(path, claimed_total, opts, Position::Line(count_line))?;
        if blocks == 1 {
            let r = reservation(count, file_len, 6);
            cloud.positions.reserve(r);
        }
        for i in 0..count {
            let Some((no, l)) = lines.next(false)? else {
                return Err(fmt_err(
                    path,
                    Position::Line(lines.no),
                    format!(
                        "truncated file or count line lying: ends after {i} of the {count} points the count line (line {count_line}) claims"
                    ),
                ));
            };
            let t: Vec<&str> = l.split_ascii_whitespace().collect();
            let n = t.len();
            let c = *cols.get_or_insert(n);
            if !matches!(n, 3 | 4 | 6 | 7) {
                return Err(fmt_err(
                    path,
                    Position::Line(no),
                    format!("a PTS point line has 3, 4, 6 or 7 values (x y z [i] [r g b]), this one has {n}"),
                ));
            }
            if n != c {
                return Err(fmt_err(
                    path,
                    Position::Line(no),
                    format!("{n} values where the earlier lines have {c}"),
                ));
            }
            let p = [
                num(path, no, t[0], "x")?,
                num(path, no, t[1], "y")?,
                num(path, no, t[2], "z")?,
            ];
            check_finite(path, &p, total, Position::Line(no))?;
            cloud.positions.push(p);
            if n == 4 || n == 7 {
                let v = num(path, no, t[3], "intensity")?;
                cloud
                    .intensity
                    .get_or_insert_with(Vec::new)
                    // PTS intensity is -2048..2047; a NaN (`nan` parses) counts as 0.
                    .push(if v.is_nan() {
                        0.0
                    } else {
                        ((v + 2048.0) / 4095.0).clamp(0.0, 1.0) as f32
                    });
            }
            if n >= 6 {
                let o = n - 3;
                let rgb = [
                    color(num(path, no, t[o], "red")?),
                    color(num(path, no, t[o + 1], "green")?),
                    color(num(path, no, t[o + 2], "blue")?),
                ];
                cloud.rgb.get_or_insert_with(Vec::new).push(rgb);
            }
            total += 1;
        }
    }
    if blocks == 0 {
        return Err(fmt_err(
            path,
            Position::Line(lines.no),
            "PTS file has no count line",
        ));
    }
    meta.insert("blocks".into(), json!(blocks));
    meta.insert("header_points".into(), json!(claimed_total));
    meta.insert("columns".into(), json!(cols.unwrap_or(0)));
    Ok(cloud)
}

// ---------------------------------------------------------------------------------------------
// XYZ / TXT / CSV

#[derive(Debug, Clone, Copy, PartialEq)]
enum Col {
    X,
    Y,
    Z,
    Intensity,
    Red,
    Green,
    Blue,
    ScanId,
    Extra(usize),
    Skip,
}

fn col_of(name: &str) -> Option<Col> {
    let n = name
        .trim()
        .trim_matches('"')
        .trim_start_matches("//")
        .trim()
        .to_ascii_lowercase();
    Some(match n.as_str() {
        "x" => Col::X,
        "y" => Col::Y,
        "z" => Col::Z,
        "i" | "intensity" | "scalar_intensity" | "reflectance" => Col::Intensity,
        "r" | "red" => Col::Red,
        "g" | "green" => Col::Green,
        "b" | "blue" => Col::Blue,
        "scan_id" | "scan" | "scanid" => Col::ScanId,
        _ => return None,
    })
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Delim {
    Space,
    Comma,
    Semicolon,
}

fn split(l: &str, d: Delim) -> Vec<&str> {
    match d {
        Delim::Space => l.split_ascii_whitespace().collect(),
        Delim::Comma => l.split(',').map(str::trim).collect(),
        Delim::Semicolon => l.split(';').map(str::trim).collect(),
    }
}

pub(super) fn read_xyz(path: &Path, opts: &ReadOptions, meta: &mut Map<String, Value>) -> Result<PointCloud> {
    let (f, file_len) = open_input(path)?;
    let mut lines = Lines::new(path, f);
    // The first line that is data or a header; comment lines before it that do not name x, y and
    // z columns are skipped.
    let (first_no, first) = loop {
        let Some((no, l)) = lines.next(true)? else {
            return Err(fmt_err(
                path,
                Position::Line(lines.no),
                "no points (only blank or comment lines)",
            ));
        };
        let commented = l.starts_with('#') || l.starts_with("//");
        let names: Vec<Option<Col>> = l
            .trim_start_matches("//")
            .trim_start_matches('#')
            .split([',', ';', ' ', '\t'])
            .map(col_of)
            .collect();
        let named_xyz = [Col::X, Col::Y, Col::Z].iter().all(|c| names.contains(&Some(*c)));
        if commented && !named_xyz {
            continue;
        }
        break (no, l.to_string());
    };
    let delim = if first.contains(',') {
        Delim::Comma
    } else if first.contains(';') {
        Delim::Semicolon
    } else {
        Delim::Space
    };
    let stripped = first.trim_start_matches("//").trim_start_matches('#').trim();
    let head = split(stripped, delim);
    let is_header = head.first().is_none_or(|t| t.parse::<f64>().is_err());
    let mut extra_names = Vec::new();
    let (layout, pending): (Vec<Col>, Option<String>) = if is_header {
        let mut seen = Vec::new();
        let layout = head
            .iter()
            .map(|n| match col_of(n) {
                Some(c) if !seen.contains(&c) => {
                    seen.push(c);
                    c
                }
                Some(_) => Col::Skip,
                None if opts.keep_extras && !n.trim().is_empty() => {
                    extra_names.push(n.trim().trim_matches('"').to_string());
                    Col::Extra(extra_names.len() - 1)
                }
                None => Col::Skip,
            })
            .collect::<Vec<_>>();
        for (c, name) in [(Col::X, "x"), (Col::Y, "y"), (Col::Z, "z")] {
            if !layout.contains(&c) {
                return Err(fmt_err(
                    path,
                    Position::Line(first_no),
                    format!("header line has no `{name}` column"),
                ));
            }
        }
        (layout, None)
    } else {
        let n = head.len();
        if n < 3 {
            return Err(fmt_err(
                path,
                Position::Line(first_no),
                format!("a point line needs at least x y z, this one has {n} value(s)"),
            ));
        }
        let mut layout = vec![Col::X, Col::Y, Col::Z];
        match n {
            3 => {}
            4 => layout.push(Col::Intensity),
            6 => layout.extend([Col::Red, Col::Green, Col::Blue]),
            7 => layout.extend([Col::Intensity, Col::Red, Col::Green, Col::Blue]),
            _ => {
                for k in 3..n {
                    if opts.keep_extras {
                        extra_names.push(format!("column_{}", k + 1));
                        layout.push(Col::Extra(extra_names.len() - 1));
                    } else {
                        layout.push(Col::Skip);
                    }
                }
            }
        }
        (layout, Some(first.clone()))
    };
    let has = |c: Col| layout.contains(&c);
    // Lines of a point file have about the same length: estimate the count from the first one (10 %
    // slack) so the columns rarely grow, never beyond one point per 6 bytes.
    let est = (file_len as f64 / (first.len() + 1) as f64 * 1.1) as u64 + 16;
    let r = reservation(est, file_len, 6);
    let mut cloud = PointCloud::with_capacity(r);
    if has(Col::Intensity) {
        cloud.intensity = Some(Vec::with_capacity(r));
    }
    let has_rgb = has(Col::Red) && has(Col::Green) && has(Col::Blue);
    if has_rgb {
        cloud.rgb = Some(Vec::with_capacity(r));
    }
    if has(Col::ScanId) {
        cloud.scan_id = Some(Vec::with_capacity(r));
    }
    cloud.extras = extra_names
        .iter()
        .map(|n| Attribute {
            name: n.clone(),
            values: Vec::with_capacity(r),
        })
        .collect();
    let names = ["x", "y", "z"];
    let mut total = 0u64;
    let mut process = |cloud: &mut PointCloud, l: &str, no: u64| -> Result<()> {
        let t = split(l, delim);
        if t.len() < layout.len() {
            return Err(fmt_err(
                path,
                Position::Line(no),
                format!("{} value(s) where {} columns are expected", t.len(), layout.len()),
            ));
        }
        let mut p = [0.0; 3];
        let mut rgb = [0u8; 3];
        for (c, tok) in layout.iter().zip(&t) {
            match *c {
                Col::X | Col::Y | Col::Z => {
                    let k = match c {
                        Col::X => 0,
                        Col::Y => 1,
                        _ => 2,
                    };
                    p[k] = num(path, no, tok, names[k])?;
                }
                Col::Intensity => {
                    let v = num(path, no, tok, "intensity")?;
                    if let Some(i) = cloud.intensity.as_mut() {
                        i.push(v as f32);
                    }
                }
                Col::Red => rgb[0] = color(num(path, no, tok, "red")?),
                Col::Green => rgb[1] = color(num(path, no, tok, "green")?),
                Col::Blue => rgb[2] = color(num(path, no, tok, "blue")?),
                Col::ScanId => {
                    let v = num(path, no, tok, "scan id")?;
                    if let Some(s) = cloud.scan_id.as_mut() {
                        s.push(v.clamp(0.0, u16::MAX as f64) as u16);
                    }
                }
                Col::Extra(k) => {
                    let v = num(path, no, tok, &extra_names[k])?;
                    cloud.extras[k].values.push(v as f32);
                }
                Col::Skip => {}
            }
        }
        check_finite(path, &p, total, Position::Line(no))?;
        cloud.positions.push(p);
        if let Some(v) = cloud.rgb.as_mut() {
            v.push(rgb);
        }
        total += 1;
        check_max(path, total, opts, Position::Line(no))
    };
    if let Some(l) = pending {
        process(&mut cloud, &l, first_no)?;
    }
    while let Some((no, l)) = lines.next(false)? {
        process(&mut cloud, l, no)?;
    }
    if let Some(v) = cloud.intensity.as_mut() {
        if let Some((lo, hi)) = normalise_unit(v) {
            meta.insert("intensity_range".into(), json!([lo, hi]));
        }
    }
    meta.insert("header_line".into(), json!(is_header));
    meta.insert(
        "delimiter".into(),
        json!(match delim {
            Delim::Space => "whitespace",
            Delim::Comma => "comma",
            Delim::Semicolon => "semicolon",
        }),
    );
    meta.insert("columns".into(), json!(layout.len()));
    Ok(cloud)
}
