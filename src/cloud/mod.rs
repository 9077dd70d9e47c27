//! The point cloud: columnar, f64 positions, optional per-point attributes, and a k-d tree built on
//! demand.
//!
//! Memory per point: 24 bytes of position, plus 4 for intensity, 3 for RGB, 2 for the scan id and 4
//! per extra attribute when present. The k-d tree, once built, adds about 28 bytes per point
//! (a copy of the positions plus the index).

mod index;

pub use index::SpatialIndex;

/// The grid cell index of an offset `d` (metres from the grid's start) for cells of `cell` metres,
/// with `d` first rounded to a micrometre. Scanners and LAS files store coordinates on a lattice
/// (0.1 mm, 1 mm), and a grid that starts at the points' minimum (a lattice point) with a cell
/// that is a multiple of the lattice step has whole rows of points exactly on cell borders. There a
/// 1e-10 m rounding — the same scan with UTM-sized map coordinates, moved to a local frame — would
/// send them to the other cell and change the result; after the rounding they are on the border
/// the same way every time. Away from borders the rounding changes nothing.
pub fn grid_cell(d: f64, cell: f64) -> f64 {
    ((d * 1e6).round() / 1e6 / cell).floor()
}

use rayon::prelude::*;
use std::sync::OnceLock;

/// An axis-aligned bounding box.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Bounds {
    pub min: [f64; 3],
    pub max: [f64; 3],
}

impl Bounds {
    /// The bounds of a set of points, `None` when there are none.
    pub fn of(points: &[[f64; 3]]) -> Option<Bounds> {
        let first = points.first()?;
        let mut b = Bounds {
            min: *first,
            max: *first,
        };
        for p in points {
            b.extend(p);
        }
        Some(b)
    }

    #[allow(clippy::needless_range_loop)]
    pub fn extend(&mut self, p: &[f64; 3]) {
        for k in 0..3 {
            self.min[k] = self.min[k].min(p[k]);
            self.max[k] = self.max[k].max(p[k]);
        }
    }

    pub fn size(&self) -> [f64; 3] {
        [
            self.max[0] - self.min[0],
            self.max[1] - self.min[1],
            self.max[2] - self.min[2],
        ]
    }

    pub fn center(&self) -> [f64; 3] {
        [
            0.5 * (self.max[0] + self.min[0]),
            0.5 * (self.max[1] + self.min[1]),
            0.5 * (self.max[2] + self.min[2]),
        ]
    }
}

/// A named per-point attribute that has no dedicated column (PLY extra properties, sample labels, ...).
#[derive(Debug, Clone, PartialEq)]
pub struct Attribute {
    pub name: String,
    pub values: Vec<f32>,
}

/// A point cloud in columns. Every `Some` column has exactly `len()` entries.
#[derive(Debug, Default)]
pub struct PointCloud {
    pub positions: Vec<[f64; 3]>,
    /// Intensity normalised to 0..=1.
    pub intensity: Option<Vec<f32>>,
    pub rgb: Option<Vec<[u8; 3]>>,
    /// Which scan (station) of a multi-scan file each point came from.
    pub scan_id: Option<Vec<u16>>,
    pub extras: Vec<Attribute>,
    index: OnceLock<SpatialIndex>,
}

impl Clone for PointCloud {
    fn clone(&self) -> Self {
        PointCloud {
            positions: self.positions.clone(),
            intensity: self.intensity.clone(),
            rgb: self.rgb.clone(),
            scan_id: self.scan_id.clone(),
            extras: self.extras.clone(),
            index: OnceLock::new(),
        }
    }
}

impl PartialEq for PointCloud {
    fn eq(&self, other: &Self) -> bool {
        self.positions == other.positions
            && self.intensity == other.intensity
            && self.rgb == other.rgb
            && self.scan_id == other.scan_id
            && self.extras == other.extras
    }
}

impl PointCloud {
    pub fn new() -> Self {
        Self::default()
    }

    pub fn from_positions(positions: Vec<[f64; 3]>) -> Self {
        PointCloud {
            positions,
            ..Default::default()
        }
    }

    pub fn with_capacity(n: usize) -> Self {
        PointCloud {
            positions: Vec::with_capacity(n),
            ..Default::default()
        }
    }

    pub fn len(&self) -> usize {
        self.positions.len()
    }

    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    pub fn bounds(&self) -> Option<Bounds> {
        Bounds::of(&self.positions)
    }

    /// The k-d tree over the positions, built on first use (in parallel-safe fashion) and cached.
    /// Any change to `positions` after this call must go through [`PointCloud::invalidate_index`].
    pub fn index(&self) -> &SpatialIndex {
        self.index.get_or_init(|| SpatialIndex::new(&self.positions))
    }

    /// Drops the cached k-d tree (call after changing positions).
    pub fn invalidate_index(&mut self) {
        self.index = OnceLock::new();
    }

    /// The extra attribute with this name, if present.
    pub fn extra(&self, name: &str) -> Option<&[f32]> {
        self.extras
            .iter()
            .find(|a| a.name == name)
            .map(|a| a.values.as_slice())
    }

    /// Sets (replaces or adds) an extra attribute. Panics if the length differs from the point count,
    /// which is a programming error.
    pub fn set_extra(&mut self, name: &str, values: Vec<f32>) {
        assert_eq!(values.len(), self.len(), "attribute {name} has the wrong length");
        if let Some(a) = self.extras.iter_mut().find(|a| a.name == name) {
            a.values = values;
        } else {
            self.extras.push(Attribute {
                name: name.to_string(),
                values,
            });
        }
    }

    /// A new cloud with the points at `indices`, in that order, and all their attributes.
    pub fn select(&self, indices: &[usize]) -> PointCloud {
        // Column by column, each gathered in parallel (10M-point clouds are selected from whole).
        fn gather<T: Copy + Send + Sync>(v: &[T], indices: &[usize]) -> Vec<T> {
            indices.par_iter().with_min_len(1 << 14).map(|&i| v[i]).collect()
        }
        PointCloud {
            positions: gather(&self.positions, indices),
            intensity: self.intensity.as_ref().map(|v| gather(v, indices)),
            rgb: self.rgb.as_ref().map(|v| gather(v, indices)),
            scan_id: self.scan_id.as_ref().map(|v| gather(v, indices)),
            extras: self
                .extras
                .iter()
                .map(|a| Attribute {
                    name: a.name.clone(),
                    values: gather(&a.values, indices),
                })
                .collect(),
            index: OnceLock::new(),
        }
    }

    /// A new cloud with the points where `keep[i]` is true.
    /// A local origin for this cloud: the centre of its bounds rounded to whole metres, `[0, 0, 0]`
    /// for an empty cloud. Subtracting it is exact to well below a micrometre, and a cloud moved by
    /// whole metres (map coordinates: eastings of 500 000 m, northings of 4 400 000 m) gets the
    /// same local coordinates, so stages that square coordinates (covariances, circle fits,
    /// Delaunay predicates) give the same result on [`Self::translated`] by `-origin` wherever the
    /// input lies.
    pub fn local_origin(&self) -> [f64; 3] {
        match self.bounds() {
            Some(b) if b.center().iter().all(|v| v.is_finite()) => {
                let c = b.center();
                [c[0].round(), c[1].round(), c[2].round()]
            }
            _ => [0.0; 3],
        }
    }

    /// A copy with every position moved by `by` (all attributes kept).
    pub fn translated(&self, by: [f64; 3]) -> PointCloud {
        let mut c = self.clone();
        c.translate(by);
        c
    }

    /// Moves every position by `by` in place (and drops the k-d tree, which no longer matches).
    pub fn translate(&mut self, by: [f64; 3]) {
        if by == [0.0; 3] {
            return;
        }
        for p in &mut self.positions {
            p[0] += by[0];
            p[1] += by[1];
            p[2] += by[2];
        }
        self.index = OnceLock::new();
    }

    pub fn filter_mask(&self, keep: &[bool]) -> PointCloud {
        let idx: Vec<usize> = keep
            .par_iter()
            .enumerate()
            .with_min_len(1 << 14)
            .filter_map(|(i, &k)| k.then_some(i))
            .collect();
        self.select(&idx)
    }

    /// Appends another cloud. Columns present in only one of them are filled with defaults
    /// (intensity 0, black, scan 0, attribute 0) so every column keeps one entry per point.
    pub fn append(&mut self, other: &PointCloud) {
        let n0 = self.len();
        let n1 = other.len();
        fn merge<T: Clone + Default>(a: &mut Option<Vec<T>>, b: &Option<Vec<T>>, n0: usize, n1: usize) {
            match (a.as_mut(), b) {
                (Some(a), Some(b)) => a.extend_from_slice(b),
                (Some(a), None) => a.resize(n0 + n1, T::default()),
                (None, Some(b)) => {
                    let mut v = vec![T::default(); n0];
                    v.extend_from_slice(b);
                    *a = Some(v);
                }
                (None, None) => {}
            }
        }
        merge(&mut self.intensity, &other.intensity, n0, n1);
        merge(&mut self.rgb, &other.rgb, n0, n1);
        merge(&mut self.scan_id, &other.scan_id, n0, n1);
        for a in &mut self.extras {
            match other.extra(&a.name) {
                Some(v) => a.values.extend_from_slice(v),
                None => a.values.resize(n0 + n1, 0.0),
            }
        }
        for b in &other.extras {
            if !self.extras.iter().any(|a| a.name == b.name) {
                let mut v = vec![0.0; n0];
                v.extend_from_slice(&b.values);
                self.extras.push(Attribute {
                    name: b.name.clone(),
                    values: v,
                });
            }
        }
        self.positions.extend_from_slice(&other.positions);
        self.invalidate_index();
    }

    /// Names of the attributes present, for `wellbim info`.
    pub fn attribute_names(&self) -> Vec<String> {
        let mut v = vec!["x".to_string(), "y".into(), "z".into()];
        if self.intensity.is_some() {
            v.push("intensity".into());
        }
        if self.rgb.is_some() {
            v.extend(["red".into(), "green".into(), "blue".into()]);
        }
        if self.scan_id.is_some() {
            v.push("scan_id".into());
        }
        v.extend(self.extras.iter().map(|a| a.name.clone()));
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn select_and_append_keep_columns_aligned() {
        let mut a = PointCloud::from_positions(vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]]);
        a.intensity = Some(vec![0.1, 0.2]);
        let mut b = PointCloud::from_positions(vec![[2.0, 0.0, 0.0]]);
        b.set_extra("label", vec![3.0]);
        a.append(&b);
        assert_eq!(a.len(), 3);
        assert_eq!(a.intensity.as_ref().unwrap(), &vec![0.1, 0.2, 0.0]);
        assert_eq!(a.extra("label").unwrap(), &[0.0, 0.0, 3.0]);
        let s = a.select(&[2, 0]);
        assert_eq!(s.positions, vec![[2.0, 0.0, 0.0], [0.0, 0.0, 0.0]]);
        assert_eq!(s.extra("label").unwrap(), &[3.0, 0.0]);
        let bb = a.bounds().unwrap();
        assert_eq!(bb.max, [2.0, 0.0, 0.0]);
    }
}
