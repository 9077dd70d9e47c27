//! The simulated terrestrial laser scanner: a rotating head with a constant angular step in
//! azimuth and elevation (with a little encoder jitter), a blind cone below the head, nearest-hit
//! ray casting, range noise along the beam, drop-outs at grazing incidence, mist and dust returns,
//! and mixed pixels at depth edges.

use super::design::Station;
use super::geom::{v3, V3};
use super::scene::Scene;
use super::truth::label;
use crate::rng::Rng;
use rayon::prelude::*;
use std::f64::consts::{FRAC_PI_2, TAU};

/// Returns closer than this are not measured (the scanner's minimum range).
pub const MIN_RANGE: f64 = 0.25;
/// Rays that hit nothing report no point (out of the neck's top).
const MAX_RANGE: f64 = 60.0;
const P_MIST: f64 = 0.004;
const P_DUST: f64 = 0.0012;
const P_EDGE: f64 = 0.25;
/// Depth jump between neighbouring beams above which a mixed pixel may appear.
const EDGE_JUMP: f64 = 0.05;
/// Incidence angle (deg) beyond which returns start to drop out.
const GRAZING_START: f64 = 65.0;

#[derive(Debug, Clone)]
pub struct ScanConfig {
    pub noise: f64,
    pub mist: bool,
    pub dust: bool,
    pub edges: bool,
    pub grazing: bool,
    /// Lowest elevation the head measures (rad, negative = below horizontal).
    pub el_min: f64,
    pub seed: u64,
}

/// The returns of one station, in the design frame.
#[derive(Debug, Default)]
pub struct Returns {
    pub pos: Vec<V3>,
    pub label: Vec<u8>,
    pub instance: Vec<i32>,
    pub intensity: Vec<f32>,
}

impl Returns {
    fn push(&mut self, r: Ret, o: V3, d: V3) {
        self.pos.push(o + d * r.range);
        self.label.push(r.label);
        self.instance.push(r.instance);
        self.intensity.push(r.intensity);
    }
    fn append(&mut self, mut o: Returns) {
        self.pos.append(&mut o.pos);
        self.label.append(&mut o.label);
        self.instance.append(&mut o.instance);
        self.intensity.append(&mut o.intensity);
    }
    pub fn len(&self) -> usize {
        self.pos.len()
    }
}

#[derive(Debug, Clone, Copy)]
struct Ret {
    range: f64,
    label: u8,
    instance: i32,
    intensity: f32,
    /// A return from a real surface (not mist or dust).
    surface: bool,
}

fn dir(az: f64, el: f64) -> V3 {
    let (se, ce) = el.sin_cos();
    let (sa, ca) = az.sin_cos();
    v3(ce * ca, ce * sa, se)
}

fn shoot(scene: &Scene, o: V3, d: V3, cfg: &ScanConfig, rng: &mut Rng) -> Option<Ret> {
    let hit = scene.cast(o, d, 1e-6);
    let mut ret = None;
    let t_hit = hit.map_or(MAX_RANGE, |h| h.t);
    if let Some(h) = hit {
        if h.t >= MIN_RANGE {
            let cosi = h.normal.dot(d).abs().min(1.0);
            let inc = cosi.acos().to_degrees();
            let drop = cfg.grazing && inc > GRAZING_START && {
                let u = (inc - GRAZING_START) / (90.0 - GRAZING_START);
                rng.chance(u * u)
            };
            if !drop {
                let range = h.t + cfg.noise * rng.normal();
                let fall = 1.0 / (1.0 + (range / 15.0).powi(2));
                let i = h.reflectance as f64 * (0.3 + 0.7 * cosi) * fall + 0.02 * rng.normal();
                ret = Some(Ret {
                    range,
                    label: h.label,
                    instance: h.instance,
                    intensity: i.clamp(0.0, 1.0) as f32,
                    surface: true,
                });
            }
        }
    }
    if cfg.mist && rng.chance(P_MIST) {
        let r = 0.3 + 0.7 * rng.f64().powf(1.5);
        if r < t_hit - 0.02 {
            ret = Some(Ret {
                range: r,
                label: label::MIST,
                instance: -1,
                intensity: rng.range(0.02, 0.12) as f32,
                surface: false,
            });
        }
    }
    if cfg.dust && rng.chance(P_DUST) {
        let hi = t_hit.min(8.0);
        if hi > 0.35 {
            ret = Some(Ret {
                range: rng.range(0.3, hi - 0.02),
                label: label::OUTLIER,
                instance: -1,
                intensity: rng.range(0.05, 0.4) as f32,
                surface: false,
            });
        }
    }
    ret
}

/// Fraction of rays of a station that give a point (estimated from `n` random beams).
pub fn return_fraction(scene: &Scene, st: &Station, cfg: &ScanConfig, n: usize, stream: u64) -> f64 {
    let mut rng = Rng::stream(cfg.seed, stream);
    let mut got = 0usize;
    for _ in 0..n {
        let az = rng.range(0.0, TAU);
        let el = rng.range(cfg.el_min, FRAC_PI_2);
        if shoot(scene, st.pos, dir(az, el), cfg, &mut rng).is_some() {
            got += 1;
        }
    }
    (got as f64 / n as f64).max(0.05)
}

/// The angular grid for about `n_rays` beams: (columns in azimuth, rows in elevation).
pub fn grid(n_rays: f64, el_min: f64) -> (usize, usize) {
    let span = FRAC_PI_2 - el_min;
    let step = (TAU * span / n_rays.max(16.0)).sqrt();
    let n_az = ((TAU / step).round() as usize).max(4);
    let n_el = ((span / step).round() as usize).max(2);
    (n_az, n_el)
}

/// Scans from one station. Work is split by azimuth column; each column has its own random
/// stream, so the result does not depend on the number of threads.
pub fn scan_station(
    scene: &Scene,
    st: &Station,
    index: usize,
    grid: (usize, usize),
    cfg: &ScanConfig,
) -> Returns {
    let (n_az, n_el) = grid;
    let daz = TAU / n_az as f64;
    let del = (FRAC_PI_2 - cfg.el_min) / n_el as f64;
    let cols: Vec<usize> = (0..n_az).collect();
    let chunks: Vec<Returns> = cols
        .par_chunks(16)
        .map(|chunk| {
            let mut out = Returns::default();
            let mut column: Vec<Option<Ret>> = Vec::with_capacity(n_el);
            let mut dirs: Vec<V3> = Vec::with_capacity(n_el);
            for &j in chunk {
                let mut rng = Rng::stream(cfg.seed ^ ((index as u64 + 1) << 48), 1000 + j as u64);
                column.clear();
                dirs.clear();
                let az0 = st.heading + j as f64 * daz;
                for i in 0..n_el {
                    let az = az0 + daz * rng.range(-0.1, 0.1);
                    let el = (cfg.el_min + (i as f64 + 0.5 + rng.range(-0.1, 0.1)) * del).min(FRAC_PI_2);
                    let d = dir(az, el);
                    dirs.push(d);
                    column.push(shoot(scene, st.pos, d, cfg, &mut rng));
                }
                if cfg.edges {
                    // Mixed pixels: where neighbouring beams jump in depth, the footprint straddles
                    // both surfaces and the range lands in between.
                    for i in 0..n_el.saturating_sub(1) {
                        let (Some(a), Some(b)) = (column[i], column[i + 1]) else {
                            continue;
                        };
                        if !(a.surface && b.surface) || (a.range - b.range).abs() < EDGE_JUMP {
                            continue;
                        }
                        if rng.chance(P_EDGE) {
                            let far = if a.range > b.range { i } else { i + 1 };
                            let (near_r, far_r) = (a.range.min(b.range), a.range.max(b.range));
                            let r = near_r + (far_r - near_r) * rng.range(0.15, 0.85);
                            if let Some(x) = column[far].as_mut() {
                                x.range = r;
                                x.label = label::OUTLIER;
                                x.instance = -1;
                                x.surface = false;
                            }
                        }
                    }
                }
                for (r, d) in column.iter().zip(&dirs) {
                    if let Some(r) = r {
                        out.push(*r, st.pos, *d);
                    }
                }
            }
            out
        })
        .collect();
    let mut all = Returns::default();
    let total: usize = chunks.iter().map(|c| c.len()).sum();
    all.pos.reserve(total);
    all.label.reserve(total);
    all.instance.reserve(total);
    all.intensity.reserve(total);
    for c in chunks {
        all.append(c);
    }
    all
}
