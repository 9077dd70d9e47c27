//! Synthetic terrestrial-laser scans of cable wells with exact ground truth.
//!
//! [`generate`] draws a well of the requested kind from a seed (floor outline with filleted
//! corners, walls, ceiling with manhole opening and neck shaft, ladder, cable racks, sump and
//! debris, 3–8 cables with sag, bends and bundles), then scans it by ray casting from one or two
//! stations inside, with range noise, grazing drop-outs, mist, dust, mixed pixels and missing
//! stretches of cable. The points and the [`Truth`] share one frame: the first scanner's, z up.
//! See `docs/samples.md` for the model and the truth format.

pub mod design;
mod geom;
pub mod network;
mod outline;
mod path;
mod scan;
mod scene;
pub mod truth;

pub use truth::{label, Truth, TruthArm, TruthCable, TruthStation, TRUTH_SCHEMA};

use crate::cloud::PointCloud;
use crate::error::{Error, Result};
use crate::io::atomic::{io_err, write_atomic};
use crate::io::Format;
use crate::rng::Rng;
use crate::types::{Neck, WellKind};
use design::Design;
use geom::{V2, V3};
use scene::{Prim, Scene, Shape, Shell};
use std::path::{Path, PathBuf};

/// Which imperfections of a real scan to simulate (all on by default).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Defects {
    /// Sparse returns from water mist within about 0.3–1 m of the scanner.
    pub mist: bool,
    /// Dust outliers scattered between the scanner and the surfaces.
    pub dust: bool,
    /// Missing stretches of cable (often at bends), where the beam passes through.
    pub gaps: bool,
    /// A sump pit or a box on the floor, and debris blobs.
    pub clutter: bool,
    /// The ladder under the manhole.
    pub ladder: bool,
    /// Cable racks on the walls.
    pub brackets: bool,
    /// Mixed pixels at depth edges (ranges between foreground and background).
    pub edges: bool,
    /// Drop-outs at grazing incidence.
    pub grazing: bool,
}

impl Default for Defects {
    fn default() -> Self {
        Defects {
            mist: true,
            dust: true,
            gaps: true,
            clutter: true,
            ladder: true,
            brackets: true,
            edges: true,
            grazing: true,
        }
    }
}

impl Defects {
    /// Everything off: a clean scan of the bare chamber with its cables (no gaps).
    pub fn none() -> Self {
        Defects {
            mist: false,
            dust: false,
            gaps: false,
            clutter: false,
            ladder: false,
            brackets: false,
            edges: false,
            grazing: false,
        }
    }
}

#[derive(Clone, Debug)]
pub struct SampleOptions {
    pub kind: WellKind,
    pub seed: u64,
    /// Target total point count (all stations).
    pub points: usize,
    /// Range noise standard deviation (m).
    pub noise: f64,
    /// 1 or 2 scanner stations; `None` = chosen by the seed.
    pub stations: Option<usize>,
    pub defects: Defects,
    /// Lowest elevation the scanner measures (degrees; −60 like most phase scanners).
    pub min_elevation_deg: f64,
    /// Cables through prescribed ducts instead of the seed's own (street networks, see
    /// `sample::network`); `None` keeps the generator's cables.
    pub cables: Option<Vec<design::CableSpec>>,
}

impl Default for SampleOptions {
    fn default() -> Self {
        SampleOptions {
            kind: WellKind::Tee,
            seed: 1,
            points: 60_000,
            noise: 0.003,
            stations: None,
            defects: Defects::default(),
            min_elevation_deg: -60.0,
            cables: None,
        }
    }
}

/// A sample scan and its ground truth (same frame).
#[derive(Debug, Clone)]
pub struct Sample {
    /// Positions, intensity, scan id per point, and extras `label` (see [`label`]) and
    /// `instance` (cable index or −1).
    pub cloud: PointCloud,
    pub truth: Truth,
    /// With `SampleOptions::cables`: per requested cable, its index in `truth.cables` (None when it
    /// did not fit the chamber). Empty otherwise.
    pub fixed_cables: Vec<Option<usize>>,
}

/// The file stem of a sample, e.g. `tee-s7`.
pub fn sample_name(opts: &SampleOptions) -> String {
    format!("{}-s{}", opts.kind.as_str(), opts.seed)
}

fn check(opts: &SampleOptions) -> Result<()> {
    if !(100..=200_000_000).contains(&opts.points) {
        return Err(Error::Invalid(format!(
            "sample point count must be between 100 and 200000000, got {}",
            opts.points
        )));
    }
    if !opts.noise.is_finite() || !(0.0..=0.1).contains(&opts.noise) {
        return Err(Error::Invalid(format!(
            "sample range noise must be between 0 and 0.1 m, got {}",
            opts.noise
        )));
    }
    if !opts.min_elevation_deg.is_finite() || !(-90.0..=0.0).contains(&opts.min_elevation_deg) {
        return Err(Error::Invalid(format!(
            "lowest scan elevation must be between -90 and 0 degrees, got {}",
            opts.min_elevation_deg
        )));
    }
    Ok(())
}

fn build_scene(d: &Design, defects: &Defects) -> Scene {
    let shell = Shell {
        outline: d.outline.clone(),
        height: d.height,
        neck_center: d.neck_center,
        neck_radius: d.neck_radius,
        neck_top: d.neck_top,
        pit: if defects.clutter { d.pit } else { None },
    };
    let mut prims = Vec::new();
    for (ci, c) in d.cables.iter().enumerate() {
        // Dark rubber sheaths, a little different per cable.
        let refl = 0.12 + 0.02 * (ci % 5) as f32;
        for i in 0..c.points.len() - 1 {
            let (a, b) = (c.points[i], c.points[i + 1]);
            prims.push(Prim {
                shape: Shape::Capsule { a, b, r: c.radius },
                label: label::CABLE,
                instance: ci as i32,
                s0: c.s[i],
                len: c.s[i + 1] - c.s[i],
                reflectance: refl,
            });
        }
    }
    let other = |shape: Shape, lab: u8, refl: f32| Prim {
        shape,
        label: lab,
        instance: -1,
        s0: f64::NAN,
        len: 0.0,
        reflectance: refl,
    };
    if defects.ladder {
        for c in &d.ladder {
            prims.push(other(
                Shape::Capsule {
                    a: c.a,
                    b: c.b,
                    r: c.r,
                },
                label::LADDER,
                0.7,
            ));
        }
    }
    if defects.brackets {
        for b in &d.bracket_boxes {
            prims.push(other(
                Shape::Box {
                    min: b.min,
                    max: b.max,
                },
                label::BRACKET,
                0.65,
            ));
        }
    }
    if defects.clutter {
        if let Some(b) = d.floor_box {
            prims.push(other(
                Shape::Box {
                    min: b.min,
                    max: b.max,
                },
                label::CLUTTER,
                0.4,
            ));
        }
        for &(c, radii) in &d.blobs {
            prims.push(other(Shape::Ellipsoid { c, radii }, label::CLUTTER, 0.3));
        }
    }
    let gaps = d
        .cables
        .iter()
        .map(|c| if defects.gaps { c.gaps.clone() } else { Vec::new() })
        .collect();
    Scene::new(shell, prims, gaps)
}

/// Design frame → scan frame: translate the first station to the origin, rotate by `yaw` about z.
#[derive(Debug, Clone, Copy)]
struct Frame {
    origin: V3,
    cos: f64,
    sin: f64,
}

impl Frame {
    fn p(&self, p: V3) -> [f64; 3] {
        let q = p - self.origin;
        [
            self.cos * q.x - self.sin * q.y,
            self.sin * q.x + self.cos * q.y,
            q.z,
        ]
    }
    fn p2(&self, p: V2) -> [f64; 2] {
        let q = p - self.origin.xy();
        [self.cos * q.x - self.sin * q.y, self.sin * q.x + self.cos * q.y]
    }
    fn v2(&self, v: V2) -> [f64; 2] {
        [self.cos * v.x - self.sin * v.y, self.sin * v.x + self.cos * v.y]
    }
}

/// Generates a sample scan with its ground truth. Deterministic per options (independent of the
/// number of threads).
pub fn generate(opts: &SampleOptions) -> Result<Sample> {
    check(opts)?;
    let mut d = design::design(opts.kind, opts.seed, opts.stations)?;
    let fixed_cables = match &opts.cables {
        Some(specs) => design::place_fixed_cables(&mut d, specs, opts.seed),
        None => Vec::new(),
    };
    let scene = build_scene(&d, &opts.defects);
    let cfg = scan::ScanConfig {
        noise: opts.noise,
        mist: opts.defects.mist,
        dust: opts.defects.dust,
        edges: opts.defects.edges,
        grazing: opts.defects.grazing,
        el_min: opts.min_elevation_deg.to_radians(),
        seed: Rng::stream(opts.seed, 100).next_u64(),
    };
    let n_st = d.stations.len();
    let per_station = opts.points as f64 / n_st as f64;
    let mut scans = Vec::with_capacity(n_st);
    for (k, st) in d.stations.iter().enumerate() {
        let frac = scan::return_fraction(&scene, st, &cfg, 4000, 7 + k as u64);
        let grid = scan::grid(per_station / frac, cfg.el_min);
        scans.push(scan::scan_station(&scene, st, k, grid, &cfg));
    }
    let yaw_deg = Rng::stream(opts.seed, 8).range(0.0, 360.0);
    let (sin, cos) = yaw_deg.to_radians().sin_cos();
    let fr = Frame {
        origin: d.stations[0].pos,
        cos,
        sin,
    };
    let total: usize = scans.iter().map(|s| s.len()).sum();
    let mut cloud = PointCloud::with_capacity(total);
    let mut intensity = Vec::with_capacity(total);
    let mut scan_id = Vec::with_capacity(total);
    let mut lab = Vec::with_capacity(total);
    let mut inst = Vec::with_capacity(total);
    let mut counts = vec![0usize; label::NAMES.len()];
    let mut station_points = Vec::with_capacity(n_st);
    for (k, s) in scans.iter().enumerate() {
        station_points.push(s.len());
        cloud.positions.extend(s.pos.iter().map(|&p| fr.p(p)));
        intensity.extend_from_slice(&s.intensity);
        scan_id.extend(std::iter::repeat_n(k as u16, s.len()));
        for (&l, &i) in s.label.iter().zip(&s.instance) {
            counts[l as usize] += 1;
            lab.push(l as f32);
            inst.push(i as f32);
        }
    }
    drop(scans);
    cloud.intensity = Some(intensity);
    cloud.scan_id = Some(scan_id);
    cloud.set_extra("label", lab);
    cloud.set_extra("instance", inst);

    let h1 = d.stations[0].pos.z;
    let outline: Vec<[f64; 2]> = d.outline.polygon.iter().map(|&p| fr.p2(p)).collect();
    let cables = d
        .cables
        .iter()
        .enumerate()
        .map(|(i, c)| TruthCable {
            id: format!("c{i}"),
            radius: c.radius,
            centerline: c.truth.iter().map(|&p| fr.p(p)).collect(),
            gaps: if opts.defects.gaps {
                c.gaps.clone()
            } else {
                Vec::new()
            },
            arms: c.arms,
            support: c.mode.as_str().to_string(),
            touching: c.partner.into_iter().collect(),
        })
        .collect();
    let truth = Truth {
        schema: TRUTH_SCHEMA.to_string(),
        name: sample_name(opts),
        kind: opts.kind,
        seed: opts.seed,
        floor_z: -h1,
        ceiling_z: d.height - h1,
        height: d.height,
        area: d.outline.area(),
        outline,
        neck: Neck {
            center: fr.p2(d.neck_center),
            radius: d.neck_radius,
            top_z: d.neck_top - h1,
        },
        arms: d
            .arms
            .iter()
            .map(|a| TruthArm {
                end_center: fr.p2(a.end_center),
                direction: fr.v2(a.dir),
                width: a.width,
            })
            .collect(),
        cables,
        stations: d
            .stations
            .iter()
            .zip(&station_points)
            .map(|(s, &n)| TruthStation {
                position: fr.p(s.pos),
                points: n,
                heading_deg: (s.heading.to_degrees() + yaw_deg).rem_euclid(360.0),
            })
            .collect(),
        yaw_deg,
        noise: opts.noise,
        points: total,
        label_counts: counts,
    };
    Ok(Sample {
        cloud,
        truth,
        fixed_cables,
    })
}

/// Writes `DIR/NAME.<ext>` (the scan, in `format`) and `DIR/NAME.truth.json`, creating `dir` if
/// needed; both atomically. Returns the paths written (scan first).
pub fn write_sample(dir: &Path, sample: &Sample, format: Format) -> Result<Vec<PathBuf>> {
    if dir.exists() && !dir.is_dir() {
        return Err(Error::io(
            dir,
            std::io::Error::new(
                std::io::ErrorKind::NotADirectory,
                "output path exists and is not a directory",
            ),
        ));
    }
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let name = &sample.truth.name;
    let scan_path = dir.join(format!("{name}.{}", format.name()));
    match format {
        Format::Ply => crate::io::write_ply(&scan_path, &sample.cloud)?,
        Format::Las | Format::Laz => {
            crate::io::write_las(&scan_path, &sample.cloud, &crate::io::LasWriteOptions::default())?
        }
        Format::E57 => crate::io::write_e57(&scan_path, &e57_scans(sample))?,
        other => {
            return Err(Error::Invalid(format!(
                "wellbim sample writes ply, las, laz or e57, not `{}`",
                other.name()
            )))
        }
    }
    let truth_path = dir.join(format!("{name}.truth.json"));
    let json =
        serde_json::to_vec_pretty(&sample.truth).map_err(|e| Error::Internal(format!("truth JSON: {e}")))?;
    write_atomic(&truth_path, |w| {
        w.write_all(&json).map_err(io_err(&truth_path))?;
        w.write_all(b"\n").map_err(io_err(&truth_path))
    })?;
    Ok(vec![scan_path, truth_path])
}

/// The sample as E57 scans: each station's points in its own scanner frame (origin at the head,
/// x along its zero azimuth), with the pose that maps them into the sample frame.
fn e57_scans(sample: &Sample) -> Vec<(PointCloud, Option<crate::io::Pose>)> {
    let ids = sample.cloud.scan_id.as_deref();
    sample
        .truth
        .stations
        .iter()
        .enumerate()
        .map(|(k, st)| {
            let idx: Vec<usize> = (0..sample.cloud.len())
                .filter(|&i| ids.is_none_or(|v| v[i] as usize == k))
                .collect();
            let mut c = sample.cloud.select(&idx);
            let th = st.heading_deg.to_radians();
            let (sn, cs) = th.sin_cos();
            let t = st.position;
            for p in &mut c.positions {
                let q = [p[0] - t[0], p[1] - t[1], p[2] - t[2]];
                *p = [cs * q[0] + sn * q[1], -sn * q[0] + cs * q[1], q[2]];
            }
            c.scan_id = None;
            let pose = crate::io::Pose {
                rotation: [(0.5 * th).cos(), 0.0, 0.0, (0.5 * th).sin()],
                translation: t,
            };
            (c, Some(pose))
        })
        .collect()
}
