//! Readers and writers of point-cloud files.
//!
//! [`read`] detects the format ([`Format::detect`]: magic bytes first, then the extension), streams
//! the file straight into the columnar [`PointCloud`] and returns it with what the file says about
//! itself ([`ScanMeta`]). Writers: [`write_ply`] (binary little endian, f64 coordinates),
//! [`write_las`] (LAS 1.4 / LAZ, point format 7), [`write_e57`] (one scan per cloud, with poses).
//! [`info`] summarises a file for `wellbim info`.
//!
//! Every reader rejects bad input with an [`Error::Format`] that names the file and the byte offset
//! or line, or an [`Error::Io`] for files that cannot be opened. No reader pre-allocates more than
//! the file can hold, whatever its header claims. See `docs/formats.md` for details per format.

pub mod atomic;
mod e57file;
mod info;
mod lasfile;
mod ply;
mod reconstruction;
mod text;

pub use e57file::write_e57;
pub use info::{density, info, Density, Info, DENSITY_SAMPLE};
pub use lasfile::{write_las, LasWriteOptions};
pub use ply::write_ply;
pub use reconstruction::{parse_reconstruction, read_reconstruction, MAX_RECONSTRUCTION_BYTES};

use crate::cloud::PointCloud;
use crate::error::{Error, Position, Result};
use serde::{Deserialize, Serialize};
use std::fs::File;
use std::io::Read;
use std::path::{Path, PathBuf};

/// A point-cloud file format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Format {
    /// Stanford PLY, ascii or binary (either byte order).
    Ply,
    /// ASTM E57 (one or more scans with poses).
    E57,
    /// ASPRS LAS 1.0–1.4.
    Las,
    /// LASzip-compressed LAS.
    Laz,
    /// Leica PTS text: a count line, then `x y z i [r g b]` lines.
    Pts,
    /// Plain text columns: `.xyz`, `.txt`, `.csv` (whitespace, comma or semicolon separated).
    Xyz,
}

impl Format {
    /// All formats, for messages and `--help`.
    pub const ALL: [Format; 6] = [
        Format::Ply,
        Format::E57,
        Format::Las,
        Format::Laz,
        Format::Pts,
        Format::Xyz,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Format::Ply => "ply",
            Format::E57 => "e57",
            Format::Las => "las",
            Format::Laz => "laz",
            Format::Pts => "pts",
            Format::Xyz => "xyz",
        }
    }

    /// Parses a format name as given to `--format` (case-insensitive; `txt` and `csv` mean
    /// [`Format::Xyz`]).
    pub fn from_name(s: &str) -> Result<Format> {
        match s.trim().to_ascii_lowercase().trim_start_matches('.') {
            "ply" => Ok(Format::Ply),
            "e57" => Ok(Format::E57),
            "las" => Ok(Format::Las),
            "laz" => Ok(Format::Laz),
            "pts" => Ok(Format::Pts),
            "xyz" | "txt" | "csv" => Ok(Format::Xyz),
            other => Err(Error::Invalid(format!(
                "unknown point-cloud format `{other}` (known: ply, e57, las, laz, pts, xyz, txt, csv)"
            ))),
        }
    }

    /// The format from an extension alone, if it is a known one.
    pub fn from_extension(path: &Path) -> Option<Format> {
        let ext = path.extension()?.to_str()?;
        Format::from_name(ext).ok()
    }

    /// Detects the format of an existing file: magic bytes first (`ply`, `ASTM-E57`, `LASF`), then
    /// the extension. Missing files and directories give [`Error::Io`], empty files and files of no
    /// known kind give [`Error::Format`].
    pub fn detect(path: &Path) -> Result<Format> {
        let (mut f, len) = open_input(path)?;
        let mut head = [0u8; 128];
        let mut n = 0;
        while n < head.len() {
            match f.read(&mut head[n..]) {
                Ok(0) => break,
                Ok(k) => n += k,
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(e) => return Err(Error::io(path, e)),
            }
        }
        let head = &head[..n];
        let _ = len;
        if head.starts_with(b"ply") && matches!(head.get(3), Some(b'\n') | Some(b'\r')) {
            return Ok(Format::Ply);
        }
        if head.starts_with(b"ASTM-E57") {
            return Ok(Format::E57);
        }
        if head.starts_with(b"LASF") {
            // Byte 104 is the point data format id; bit 7 (or 6, in old LAStools files) marks a
            // compressed one.
            let compressed = head.get(104).is_some_and(|b| b & 0xC0 != 0);
            return Ok(
                if compressed || Format::from_extension(path) == Some(Format::Laz) {
                    Format::Laz
                } else {
                    Format::Las
                },
            );
        }
        match Format::from_extension(path) {
            // A .ply/.las/.e57 without its magic is broken, not another format.
            Some(f @ (Format::Ply | Format::E57 | Format::Las | Format::Laz)) => Err(Error::format(
                Some(path.to_path_buf()),
                Position::Byte(0),
                format!(
                    "wrong magic for a .{} file (starts with {:?})",
                    f.name(),
                    String::from_utf8_lossy(&head[..head.len().min(8)])
                ),
            )),
            Some(f) => Ok(f),
            None => Err(Error::format(
                Some(path.to_path_buf()),
                Position::Byte(0),
                "unknown point-cloud format (no known magic bytes or extension; use --format)",
            )),
        }
    }
}

impl std::fmt::Display for Format {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Format {
    type Err = Error;
    fn from_str(s: &str) -> Result<Format> {
        Format::from_name(s)
    }
}

/// How to read a file.
#[derive(Debug, Clone, Default)]
pub struct ReadOptions {
    /// Force a format instead of detecting it.
    pub format: Option<Format>,
    /// Keep attributes without a dedicated column (PLY extra properties, LAS extra bytes and
    /// classification, extra text columns) as [`crate::cloud::Attribute`]s; else they are skipped.
    pub keep_extras: bool,
    /// Refuse files with more points than this (a clear error, before or while reading).
    pub max_points: Option<u64>,
}

/// A rigid pose: rotation as a unit quaternion (w, x, y, z), then translation. Maps scan-local
/// coordinates to the file's (world) frame: `p' = R p + t`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    pub rotation: [f64; 4],
    pub translation: [f64; 3],
}

impl Default for Pose {
    fn default() -> Self {
        Pose::IDENTITY
    }
}

impl Pose {
    pub const IDENTITY: Pose = Pose {
        rotation: [1.0, 0.0, 0.0, 0.0],
        translation: [0.0, 0.0, 0.0],
    };

    /// A rotation by `angle` radians about the z axis followed by a translation.
    pub fn yaw(angle: f64, translation: [f64; 3]) -> Pose {
        let h = 0.5 * angle;
        Pose {
            rotation: [h.cos(), 0.0, 0.0, h.sin()],
            translation,
        }
    }

    /// The rotation matrix (row-major) of the normalised quaternion.
    pub fn matrix(&self) -> [[f64; 3]; 3] {
        let [w, x, y, z] = self.rotation;
        let n = (w * w + x * x + y * y + z * z).sqrt();
        let (w, x, y, z) = if n > 0.0 {
            (w / n, x / n, y / n, z / n)
        } else {
            (1.0, 0.0, 0.0, 0.0)
        };
        [
            [
                1.0 - 2.0 * (y * y + z * z),
                2.0 * (x * y - w * z),
                2.0 * (x * z + w * y),
            ],
            [
                2.0 * (x * y + w * z),
                1.0 - 2.0 * (x * x + z * z),
                2.0 * (y * z - w * x),
            ],
            [
                2.0 * (x * z - w * y),
                2.0 * (y * z + w * x),
                1.0 - 2.0 * (x * x + y * y),
            ],
        ]
    }

    /// Applies the pose to a point.
    pub fn apply(&self, p: &[f64; 3]) -> [f64; 3] {
        let m = self.matrix();
        let t = self.translation;
        [
            m[0][0] * p[0] + m[0][1] * p[1] + m[0][2] * p[2] + t[0],
            m[1][0] * p[0] + m[1][1] * p[1] + m[1][2] * p[2] + t[1],
            m[2][0] * p[0] + m[2][1] * p[1] + m[2][2] * p[2] + t[2],
        ]
    }
}

/// One scan (station) of a multi-scan file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ScanInfo {
    pub name: String,
    /// Valid points read from this scan.
    pub points: usize,
    pub pose: Option<Pose>,
}

/// What a file says about itself.
#[derive(Debug, Clone, Serialize)]
pub struct ScanMeta {
    pub path: PathBuf,
    pub format: Format,
    /// Points read (after dropping invalid ones, E57 only).
    pub points: usize,
    /// Scans of an E57 file, in file order (the index is the point's scan id). Empty for other
    /// formats.
    pub scans: Vec<ScanInfo>,
    /// Format-specific header facts: version, PLY encoding, LAS scale/offset and point format, ...
    pub header: serde_json::Map<String, serde_json::Value>,
}

/// A read file: the points and the file's metadata.
#[derive(Debug, Clone)]
pub struct Scan {
    pub cloud: PointCloud,
    pub meta: ScanMeta,
}

thread_local! {
    static IN_DECODER: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// True while this thread runs a third-party decoder (las/laz, e57) under the reader's panic
/// guard: the binary's panic hook stays quiet then, because the panic becomes an error.
pub fn in_decoder() -> bool {
    IN_DECODER.with(|c| c.get())
}

/// Runs a reader built on a third-party decoder so that a panic inside it (a file variant the
/// crate does not expect; fuzzing found and fixed such inputs by checking them first, this is the
/// net under what it did not find) becomes a format error naming the file, not a crash. Under
/// `cfg(fuzzing)` panics go through, so the fuzzer still sees them.
fn guard_decoder<T>(path: &Path, what: &str, read: impl FnOnce() -> Result<T>) -> Result<T> {
    if cfg!(fuzzing) {
        return read();
    }
    let was = IN_DECODER.with(|c| c.replace(true));
    let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(read));
    IN_DECODER.with(|c| c.set(was));
    r.unwrap_or_else(|p| {
        let why = p
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| p.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "no message".into());
        Err(Error::format(
            Some(path.to_path_buf()),
            Position::None,
            format!(
                "the {what} decoder failed on this file ({why}): it is damaged or uses a variant \
                 the decoder does not handle"
            ),
        ))
    })
}

/// Reads a point-cloud file of any supported format into one cloud (E57 scans merged with a scan id
/// per point and each scan's pose applied).
pub fn read(path: &Path, opts: &ReadOptions) -> Result<Scan> {
    let format = match opts.format {
        Some(f) => {
            // Still give the clear messages for missing files, directories and empty files.
            open_input(path)?;
            f
        }
        None => Format::detect(path)?,
    };
    let mut header = serde_json::Map::new();
    let (cloud, scans) = match format {
        Format::Ply => (ply::read(path, opts, &mut header)?, Vec::new()),
        Format::Las | Format::Laz => (
            guard_decoder(path, "LAS/LAZ", || lasfile::read(path, opts, &mut header))?,
            Vec::new(),
        ),
        Format::E57 => guard_decoder(path, "E57", || e57file::read(path, opts, &mut header))?,
        Format::Pts => (text::read_pts(path, opts, &mut header)?, Vec::new()),
        Format::Xyz => (text::read_xyz(path, opts, &mut header)?, Vec::new()),
    };
    let mut cloud = cloud;
    trim(&mut cloud);
    Ok(Scan {
        meta: ScanMeta {
            path: path.to_path_buf(),
            format,
            points: cloud.len(),
            scans,
            header,
        },
        cloud,
    })
}

// ---------------------------------------------------------------------------------------------
// Shared helpers of the readers.

/// Gives back reserved capacity that a reader did not fill (more than 1/8 spare), so a cloud
/// holds no more memory than its points need.
fn trim(c: &mut PointCloud) {
    fn t<T>(v: &mut Vec<T>) {
        if v.capacity() > v.len() + v.len() / 8 + 64 {
            v.shrink_to_fit();
        }
    }
    t(&mut c.positions);
    if let Some(v) = c.intensity.as_mut() {
        t(v);
    }
    if let Some(v) = c.rgb.as_mut() {
        t(v);
    }
    if let Some(v) = c.scan_id.as_mut() {
        t(v);
    }
    for a in &mut c.extras {
        t(&mut a.values);
    }
}

/// Opens an input file with clear errors: missing file and directory → [`Error::Io`], empty file →
/// [`Error::Format`]. Returns the file and its length.
pub(crate) fn open_input(path: &Path) -> Result<(File, u64)> {
    let md = std::fs::metadata(path).map_err(|e| Error::io(path, e))?;
    if md.is_dir() {
        return Err(Error::io(
            path,
            std::io::Error::new(
                std::io::ErrorKind::IsADirectory,
                "is a directory, expected a point-cloud file",
            ),
        ));
    }
    let f = File::open(path).map_err(|e| Error::io(path, e))?;
    if md.len() == 0 {
        return Err(fmt_err(path, Position::Byte(0), "empty file"));
    }
    Ok((f, md.len()))
}

pub(crate) fn fmt_err(path: &Path, pos: Position, msg: impl Into<String>) -> Error {
    Error::format(Some(path.to_path_buf()), pos, msg)
}

/// How many points to reserve for a file that claims `claimed` points of at least `min_bytes`
/// each: never more than the file could hold.
pub(crate) fn reservation(claimed: u64, file_len: u64, min_bytes: u64) -> usize {
    let fits = file_len / min_bytes.max(1);
    claimed.min(fits).min(usize::MAX as u64) as usize
}

/// Fails when the point count exceeds `max_points`.
pub(crate) fn check_max(path: &Path, count: u64, opts: &ReadOptions, pos: Position) -> Result<()> {
    match opts.max_points {
        Some(m) if count > m => Err(fmt_err(
            path,
            pos,
            format!("the file has more points than the allowed {m} (max_points, `--max-points` on the command line)"),
        )),
        _ => Ok(()),
    }
}

/// Memory available to this process for new allocations, in bytes: `MemAvailable` of
/// `/proc/meminfo`, lowered to the cgroup's memory limit when one is set. `None` where neither
/// can be read (non-Linux systems).
pub fn available_memory() -> Option<u64> {
    let meminfo = std::fs::read_to_string("/proc/meminfo").ok()?;
    let avail = meminfo.lines().find_map(|l| {
        let rest = l.strip_prefix("MemAvailable:")?;
        let kb: u64 = rest.trim().trim_end_matches("kB").trim().parse().ok()?;
        Some(kb.saturating_mul(1024))
    })?;
    // cgroup v2, then v1: the limit minus what the group already uses.
    let cgroup = [
        ("/sys/fs/cgroup/memory.max", "/sys/fs/cgroup/memory.current"),
        (
            "/sys/fs/cgroup/memory/memory.limit_in_bytes",
            "/sys/fs/cgroup/memory/memory.usage_in_bytes",
        ),
    ]
    .iter()
    .find_map(|(max, cur)| {
        let m: u64 = std::fs::read_to_string(max).ok()?.trim().parse().ok()?;
        let c: u64 = std::fs::read_to_string(cur)
            .ok()
            .and_then(|s| s.trim().parse().ok())
            .unwrap_or(0);
        Some(m.saturating_sub(c))
    });
    Some(match cgroup {
        Some(c) => avail.min(c),
        None => avail,
    })
}

/// Bytes per input point that `wellbim reconstruct`/`import` need at their peak: the cloud
/// (≈ 35 B), its k-d tree (≈ 28 B), the cleaned copy with its tree, the downsampling map, labels
/// and the per-stage working sets, rounded up.
pub const PIPELINE_BYTES_PER_POINT: u64 = 256;

/// Bytes per point that reading a file and `wellbim info` need at their peak (cloud, reserve
/// slack, the density subsample's tree).
pub const READ_BYTES_PER_POINT: u64 = 96;

/// The default `--max-points`: the points that fit in the available memory at `bytes_per_point`
/// ([`available_memory`]), never fewer than one million; `None` when the available memory is
/// unknown.
pub fn default_max_points(bytes_per_point: u64) -> Option<u64> {
    available_memory().map(|b| (b / bytes_per_point.max(1)).max(1_000_000))
}

/// Fails on a NaN or infinite coordinate, naming the point (0-based) and where it is.
#[inline]
pub(crate) fn check_finite(path: &Path, p: &[f64; 3], index: u64, pos: Position) -> Result<()> {
    if p[0].is_finite() && p[1].is_finite() && p[2].is_finite() {
        Ok(())
    } else {
        Err(fmt_err(
            path,
            pos,
            format!(
                "point {index} has a non-finite coordinate ({}, {}, {})",
                p[0], p[1], p[2]
            ),
        ))
    }
}

/// Brings intensities into 0..=1: left alone when they already are, else scaled by the data's
/// own min..max. Returns the range used when it scaled.
pub(crate) fn normalise_unit(v: &mut [f32]) -> Option<(f32, f32)> {
    let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
    let mut all_finite = true;
    for &x in v.iter() {
        if x.is_finite() {
            lo = lo.min(x);
            hi = hi.max(x);
        } else {
            all_finite = false;
        }
    }
    if !lo.is_finite() {
        v.iter_mut().for_each(|x| *x = 0.0);
        return None;
    }
    if lo >= 0.0 && hi <= 1.0 && all_finite {
        return None;
    }
    let span = hi - lo;
    for x in v.iter_mut() {
        *x = if !x.is_finite() || span <= 0.0 {
            0.0
        } else {
            ((*x - lo) / span).clamp(0.0, 1.0)
        };
    }
    Some((lo, hi))
}

/// Names reserved for the dedicated columns; extra attributes with these names are written with an
/// `extra_` prefix so they do not come back as a column.
pub(crate) const RESERVED: [&str; 8] = ["x", "y", "z", "intensity", "red", "green", "blue", "scan_id"];

/// A name usable as a PLY property / LAS extra-bytes / column name: no whitespace, not empty, not a
/// dedicated column's.
pub(crate) fn attribute_name(name: &str) -> String {
    let mut s: String = name
        .chars()
        .map(|c| {
            if c.is_whitespace() || c.is_control() {
                '_'
            } else {
                c
            }
        })
        .collect();
    if s.is_empty() {
        s = "extra".into();
    }
    if RESERVED.contains(&s.to_ascii_lowercase().as_str()) {
        s = format!("extra_{s}");
    }
    s
}

#[cfg(test)]
mod tests {

    #[test]
    fn a_panicking_decoder_becomes_a_format_error() {
        let p = Path::new("scan.laz");
        let r: Result<()> = guard_decoder(p, "LAS/LAZ", || panic!("chunk table index out of range"));
        let e = r.unwrap_err().to_string();
        assert!(
            e.contains("scan.laz") && e.contains("LAS/LAZ decoder failed") && e.contains("chunk table"),
            "{e}"
        );
        assert!(!in_decoder());
        assert_eq!(guard_decoder(p, "E57", || Ok(3)).unwrap(), 3);
    }

    use super::*;

    #[test]
    fn pose_matrix_rotates_about_z() {
        let p = Pose::yaw(std::f64::consts::FRAC_PI_2, [1.0, 2.0, 3.0]);
        let q = p.apply(&[1.0, 0.0, 0.0]);
        assert!((q[0] - 1.0).abs() < 1e-12 && (q[1] - 3.0).abs() < 1e-12 && (q[2] - 3.0).abs() < 1e-12);
    }

    #[test]
    fn names_parse() {
        assert_eq!(Format::from_name("CSV").unwrap(), Format::Xyz);
        assert_eq!(Format::from_name(".laz").unwrap(), Format::Laz);
        assert!(Format::from_name("obj").is_err());
    }

    #[test]
    fn normalise_keeps_unit_values() {
        let mut v = vec![0.0, 0.5, 1.0];
        assert_eq!(normalise_unit(&mut v), None);
        let mut v = vec![0.0, 50.0, 100.0];
        assert_eq!(normalise_unit(&mut v), Some((0.0, 100.0)));
        assert_eq!(v, vec![0.0, 0.5, 1.0]);
    }
}
