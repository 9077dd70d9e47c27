//! Reading a stored reconstruction (`wellbim reconstruct --json` / `-o` output), as `wellbim import`
//! accepts in place of a scan.

use crate::error::{Error, Position, Result};
use crate::pipeline::types::{Reconstruction, RECONSTRUCTION_SCHEMA};
use std::path::Path;

/// Larger files are not reconstructions (a few hundred KB at most); refuse before reading them.
pub const MAX_RECONSTRUCTION_BYTES: u64 = 256 << 20;

/// Reads and checks a reconstruction JSON file: valid JSON of the schema
/// [`RECONSTRUCTION_SCHEMA`], every coordinate finite. Errors name the file and the line.
pub fn read_reconstruction(path: &Path) -> Result<Reconstruction> {
    let md = std::fs::metadata(path).map_err(|e| Error::io(path, e))?;
    if md.len() > MAX_RECONSTRUCTION_BYTES {
        return Err(Error::format(
            Some(path.to_path_buf()),
            Position::None,
            format!(
                "{} bytes: too large for a reconstruction JSON (at most {MAX_RECONSTRUCTION_BYTES})",
                md.len()
            ),
        ));
    }
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    parse_reconstruction(&bytes).map_err(|e| match e {
        Error::Format { path: None, pos, msg } => Error::Format {
            path: Some(path.to_path_buf()),
            pos,
            msg,
        },
        other => other,
    })
}

/// Parses the bytes of a reconstruction JSON (see [`read_reconstruction`]).
pub fn parse_reconstruction(bytes: &[u8]) -> Result<Reconstruction> {
    let r: Reconstruction = serde_json::from_slice(bytes).map_err(|e| {
        Error::format(
            None,
            Position::Line(e.line() as u64),
            format!("not a wellbim reconstruction JSON: {e}"),
        )
    })?;
    let bad = |msg: String| Error::format(None, Position::None, msg);
    if r.schema != RECONSTRUCTION_SCHEMA {
        return Err(bad(format!(
            "reconstruction schema `{}` is not `{RECONSTRUCTION_SCHEMA}`",
            r.schema
        )));
    }
    // serde_json refuses NaN and infinities, but a number like 1e308 parses and overflows any
    // arithmetic on it: every coordinate must be a plausible one (within 10^9 m).
    let ok = |v: f64| v.is_finite() && v.abs() < 1e9;
    let c = &r.chamber;
    if ![c.floor_z, c.ceiling_z, c.height].into_iter().all(ok) || !c.contour.iter().flatten().all(|v| ok(*v))
    {
        return Err(bad(
            "chamber has a coordinate that is not a finite number below 10^9 m".into(),
        ));
    }
    for (k, cable) in r.cables.iter().enumerate() {
        if !ok(cable.radius) || !cable.centerline.iter().flatten().all(|v| ok(*v)) {
            return Err(bad(format!(
                "cable {k} `{}` has a coordinate that is not a finite number below 10^9 m",
                cable.id
            )));
        }
    }
    Ok(r)
}
