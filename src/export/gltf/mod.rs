//! glTF 2.0 export (via `gltf-json`): binary `.glb`, or `.gltf` + `.bin` by the output extension.
//!
//! Axes as glTF wants them: x = east, y = up, z = −north, in metres from a local origin (the
//! [`Prepared::origin`]); the origin, the CRS and the axis convention are in the root `extras`, so
//! float32 vertices lose nothing and the model can be put back on the map. One node per well and
//! per cable, named by asset id, with the asset's attributes in `extras`; ports are empty child
//! nodes of their well. Chambers are translucent and double-sided (the inside is visible when
//! looking in, and from inside); cables are coloured per run.

use super::{prepare, write_bytes, ExportStats, Prepared};
use crate::db::assets::AssetSet;
use crate::error::{Error, Result};
use crate::model::tube::{tube_mesh, TubeOptions};
use crate::model::{ChamberOptions, Mesh};
use gltf_json as json;
use json::validation::{Checked::Valid, USize64};
use rayon::prelude::*;
use serde_json::json as j;
use std::path::Path;

/// Container format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum GltfContainer {
    /// One binary `.glb` file.
    #[default]
    Glb,
    /// A `.gltf` JSON file next to a `.bin` buffer.
    Separate,
}

#[derive(Debug, Clone, PartialEq)]
pub struct GltfOptions {
    /// `None`: chosen by the output path's extension (`.gltf` → separate, else GLB).
    pub container: Option<GltfContainer>,
    /// Vertices around each cable tube.
    pub tube_segments: usize,
    /// Opacity of the chamber material (0..1).
    pub chamber_opacity: f32,
    pub chamber: ChamberOptions,
}

impl Default for GltfOptions {
    fn default() -> Self {
        GltfOptions {
            container: None,
            tube_segments: 16,
            chamber_opacity: 0.35,
            chamber: ChamberOptions::default(),
        }
    }
}

/// The glTF document and its binary buffer.
#[derive(Debug, Clone)]
pub struct GltfDocument {
    pub root: json::Root,
    pub bin: Vec<u8>,
}

/// Run colours (sRGB-ish linear factors), picked in order; cables without a run are grey.
const PALETTE: [[f32; 3]; 8] = [
    [0.90, 0.30, 0.10],
    [0.10, 0.45, 0.85],
    [0.15, 0.65, 0.25],
    [0.85, 0.70, 0.10],
    [0.60, 0.25, 0.70],
    [0.10, 0.70, 0.70],
    [0.85, 0.35, 0.55],
    [0.45, 0.35, 0.20],
];

struct Builder {
    root: json::Root,
    bin: Vec<u8>,
}

fn raw(v: serde_json::Value) -> json::Extras {
    serde_json::value::to_raw_value(&v).ok()
}

impl Builder {
    fn view(&mut self, bytes: &[u8], target: json::buffer::Target) -> json::Index<json::buffer::View> {
        while self.bin.len() % 4 != 0 {
            self.bin.push(0);
        }
        let offset = self.bin.len();
        self.bin.extend_from_slice(bytes);
        self.root.push(json::buffer::View {
            buffer: json::Index::new(0),
            byte_length: USize64::from(bytes.len()),
            byte_offset: Some(USize64::from(offset)),
            byte_stride: None,
            name: None,
            target: Some(Valid(target)),
            extensions: None,
            extras: None,
        })
    }

    fn vec3(&mut self, data: &[[f32; 3]], with_bounds: bool) -> json::Index<json::Accessor> {
        let mut bytes = Vec::with_capacity(data.len() * 12);
        let (mut lo, mut hi) = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
        for p in data {
            for k in 0..3 {
                bytes.extend_from_slice(&p[k].to_le_bytes());
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        let view = self.view(&bytes, json::buffer::Target::ArrayBuffer);
        self.root.push(json::Accessor {
            buffer_view: Some(view),
            byte_offset: None,
            count: USize64::from(data.len()),
            component_type: Valid(json::accessor::GenericComponentType(
                json::accessor::ComponentType::F32,
            )),
            extensions: None,
            extras: None,
            type_: Valid(json::accessor::Type::Vec3),
            min: with_bounds.then(|| j!(lo)),
            max: with_bounds.then(|| j!(hi)),
            name: None,
            normalized: false,
            sparse: None,
        })
    }

    fn indices(&mut self, tris: &[[u32; 3]], vertices: usize) -> json::Index<json::Accessor> {
        let small = vertices <= u16::MAX as usize;
        let mut bytes = Vec::with_capacity(tris.len() * 3 * if small { 2 } else { 4 });
        for t in tris {
            for &i in t {
                if small {
                    bytes.extend_from_slice(&(i as u16).to_le_bytes());
                } else {
                    bytes.extend_from_slice(&i.to_le_bytes());
                }
            }
        }
        let view = self.view(&bytes, json::buffer::Target::ElementArrayBuffer);
        self.root.push(json::Accessor {
            buffer_view: Some(view),
            byte_offset: None,
            count: USize64::from(tris.len() * 3),
            component_type: Valid(json::accessor::GenericComponentType(if small {
                json::accessor::ComponentType::U16
            } else {
                json::accessor::ComponentType::U32
            })),
            extensions: None,
            extras: None,
            type_: Valid(json::accessor::Type::Scalar),
            min: None,
            max: None,
            name: None,
            normalized: false,
            sparse: None,
        })
    }

    fn mesh(
        &mut self,
        name: &str,
        positions: &[[f32; 3]],
        normals: &[[f32; 3]],
        tris: &[[u32; 3]],
        material: json::Index<json::Material>,
    ) -> json::Index<json::Mesh> {
        let pos = self.vec3(positions, true);
        let nor = self.vec3(normals, false);
        let idx = self.indices(tris, positions.len());
        let mut attributes = std::collections::BTreeMap::new();
        attributes.insert(Valid(json::mesh::Semantic::Positions), pos);
        attributes.insert(Valid(json::mesh::Semantic::Normals), nor);
        self.root.push(json::Mesh {
            extensions: None,
            extras: None,
            name: Some(name.to_string()),
            primitives: vec![json::mesh::Primitive {
                attributes,
                extensions: None,
                extras: None,
                indices: Some(idx),
                material: Some(material),
                mode: Valid(json::mesh::Mode::Triangles),
                targets: None,
            }],
            weights: None,
        })
    }

    fn material(
        &mut self,
        name: &str,
        rgba: [f32; 4],
        blend: bool,
        double_sided: bool,
    ) -> json::Index<json::Material> {
        self.root.push(json::Material {
            alpha_mode: Valid(if blend {
                json::material::AlphaMode::Blend
            } else {
                json::material::AlphaMode::Opaque
            }),
            double_sided,
            name: Some(name.to_string()),
            pbr_metallic_roughness: json::material::PbrMetallicRoughness {
                base_color_factor: json::material::PbrBaseColorFactor(rgba),
                metallic_factor: json::material::StrengthFactor(0.0),
                roughness_factor: json::material::StrengthFactor(0.8),
                ..Default::default()
            },
            ..Default::default()
        })
    }
}

fn node(
    name: &str,
    mesh: Option<json::Index<json::Mesh>>,
    t: [f64; 3],
    extras: serde_json::Value,
) -> json::Node {
    json::Node {
        mesh,
        name: Some(name.to_string()),
        translation: (t != [0.0; 3]).then(|| [t[0] as f32, t[1] as f32, t[2] as f32]),
        extras: raw(extras),
        ..Default::default()
    }
}

/// Map (E, N, H) → glTF (x, y, z) relative to the origin.
fn to_gltf(o: [f64; 3], p: [f64; 3]) -> [f64; 3] {
    [p[0] - o[0], p[2] - o[2], -(p[1] - o[1])]
}

fn f32v(p: [f64; 3]) -> [f32; 3] {
    [p[0] as f32, p[1] as f32, p[2] as f32]
}

/// Rounds a node translation to the millimetre so nodes sit on exactly representable offsets.
fn mm(p: [f64; 3]) -> [f64; 3] {
    [
        (p[0] * 1e3).round() / 1e3,
        (p[1] * 1e3).round() / 1e3,
        (p[2] * 1e3).round() / 1e3,
    ]
}

/// A cable tube with radial normals on the sides and flat end caps with their own vertices.
fn tube_with_normals(line: &[[f64; 3]], radius: f64, segments: usize) -> (Mesh, Vec<[f64; 3]>) {
    let opts = TubeOptions {
        segments,
        ..Default::default()
    };
    let k = segments.max(3);
    let m = tube_mesh(line, radius, &opts);
    let n = line.len();
    let rings = n * k;
    let mut out = Mesh {
        positions: m.positions[..rings].to_vec(),
        triangles: Vec::with_capacity(m.triangles.len()),
    };
    let mut normals: Vec<[f64; 3]> = (0..rings)
        .map(|v| {
            let c = line[v / k];
            crate::model::normalize(crate::model::sub(m.positions[v], c)).unwrap_or([0.0, 1.0, 0.0])
        })
        .collect();
    let side = (n - 1) * k * 2;
    out.triangles.extend_from_slice(&m.triangles[..side]);
    // caps: centre + own copy of the ring, normal along the axis
    for (ring, centre, sign) in [(0usize, line[0], -1.0), (n - 1, line[n - 1], 1.0)] {
        let t = if ring == 0 {
            crate::model::sub(line[1], line[0])
        } else {
            crate::model::sub(line[n - 1], line[n - 2])
        };
        let t = crate::model::normalize(t).unwrap_or([1.0, 0.0, 0.0]);
        let nrm = [t[0] * sign, t[1] * sign, t[2] * sign];
        let c = out.positions.len() as u32;
        out.positions.push(centre);
        normals.push(nrm);
        let base = out.positions.len() as u32;
        for j in 0..k {
            out.positions.push(m.positions[ring * k + j]);
            normals.push(nrm);
        }
        for j in 0..k as u32 {
            let jn = (j + 1) % k as u32;
            if sign < 0.0 {
                out.triangles.push([c, base + jn, base + j]);
            } else {
                out.triangles.push([c, base + j, base + jn]);
            }
        }
    }
    (out, normals)
}

/// Node anchor (glTF frame), f32 positions relative to it, normals, triangles.
type MeshData = ([f64; 3], Vec<[f32; 3]>, Vec<[f32; 3]>, Vec<[u32; 3]>);

fn vertex_data(o: [f64; 3], anchor: [f64; 3], m: &Mesh, normals: &[[f64; 3]]) -> MeshData {
    let pos = m
        .positions
        .iter()
        .map(|p| {
            let g = to_gltf(o, *p);
            f32v([g[0] - anchor[0], g[1] - anchor[1], g[2] - anchor[2]])
        })
        .collect();
    let nor = normals.iter().map(|n| f32v([n[0], n[2], -n[1]])).collect();
    (anchor, pos, nor, m.triangles.clone())
}

/// Builds the glTF document (buffer uri left empty, as for GLB).
pub fn build(prep: &Prepared, opts: &GltfOptions) -> GltfDocument {
    let mut b = Builder {
        root: json::Root::default(),
        bin: Vec::new(),
    };
    let o = prep.origin;
    b.root.asset = json::Asset {
        generator: Some(format!("wellbim {}", env!("CARGO_PKG_VERSION"))),
        version: "2.0".into(),
        ..Default::default()
    };
    let crs = &prep.set.crs;
    b.root.extras = raw(j!({
        "crs": { "epsg": crs.epsg, "name": crs.name, "wkt": crs.wkt, "proj4": crs.proj4 },
        "origin": { "easting": o[0], "northing": o[1], "height": o[2] },
        "axes": "x = east, y = up, z = -north (metres from origin)",
        "links": prep.links.iter().map(|l| j!({
            "id": l.asset.id, "port_a": l.asset.port_a, "port_b": l.asset.port_b,
            "confidence": l.asset.confidence, "origin": l.asset.origin,
        })).collect::<Vec<_>>(),
        "runs": prep.runs.iter().enumerate().map(|(i, r)| j!({
            "id": r.asset.id,
            "cables": r.cables.iter().map(|&c| prep.cables[c].asset.id.clone()).collect::<Vec<_>>(),
            "wells": r.wells.iter().map(|&w| prep.wells[w].asset.id.clone()).collect::<Vec<_>>(),
            "color": PALETTE[i % PALETTE.len()],
        })).collect::<Vec<_>>(),
    }));
    let op = opts.chamber_opacity.clamp(0.0, 1.0);
    let chamber_mat = b.material("chamber", [0.78, 0.78, 0.72, op], op < 1.0, true);
    let free_mat = b.material("cable (no run)", [0.35, 0.35, 0.35, 1.0], false, false);
    let run_mats: Vec<_> = prep
        .runs
        .iter()
        .enumerate()
        .map(|(i, r)| {
            let c = PALETTE[i % PALETTE.len()];
            b.material(
                &format!("cable run {}", r.asset.id),
                [c[0], c[1], c[2], 1.0],
                false,
                false,
            )
        })
        .collect();

    // vertex data on all cores, buffer layout in order afterwards (deterministic)
    let well_meshes: Vec<MeshData> = prep
        .wells
        .par_iter()
        .map(|w| {
            let (lo, hi) = w.mesh.bounds().unwrap_or(([0.0; 3], [0.0; 3]));
            let anchor = mm(to_gltf(
                o,
                [(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0, w.shape.floor],
            ));
            let (flat, normals) = w.mesh.flat_shaded();
            vertex_data(o, anchor, &flat, &normals)
        })
        .collect();
    let cable_meshes: Vec<MeshData> = prep
        .cables
        .par_iter()
        .map(|c| {
            let anchor = mm(to_gltf(o, c.line[0]));
            let (m, normals) = tube_with_normals(&c.line, c.asset.radius, opts.tube_segments);
            vertex_data(o, anchor, &m, &normals)
        })
        .collect();
    let mut children = Vec::new();
    let mut ports_of: Vec<Vec<usize>> = vec![Vec::new(); prep.wells.len()];
    for (k, p) in prep.ports.iter().enumerate() {
        ports_of[p.well].push(k);
    }
    for (wi, w) in prep.wells.iter().enumerate() {
        let wa = w.asset;
        let (anchor, pos, nor, tris) = &well_meshes[wi];
        let anchor = *anchor;
        let mesh = b.mesh(&wa.id, pos, nor, tris, chamber_mat);
        let mut port_nodes = Vec::new();
        for &k in &ports_of[wi] {
            let p = prep.ports[k].asset;
            let g = to_gltf(o, p.position);
            let t = [g[0] - anchor[0], g[1] - anchor[1], g[2] - anchor[2]];
            let n = node(
                &p.id,
                None,
                t,
                j!({"type": "port", "well_id": p.well_id, "cable_id": p.cable_id,
                    "radius": p.radius, "direction_enh": p.direction, "position_enh": p.position}),
            );
            port_nodes.push(b.root.push(n));
        }
        let mut n = node(
            &wa.id,
            Some(mesh),
            anchor,
            j!({
                "type": "well", "kind": wa.kind.as_str(),
                "floor_elevation": w.shape.floor, "ceiling_elevation": w.shape.ceiling,
                "height": w.shape.ceiling - w.shape.floor,
                "area": crate::model::polygon::signed_area(&w.shape.outline),
                "volume": w.volume,
                "neck": wa.neck.map(|n| j!({"center_en": n.center, "radius": n.radius, "top_elevation": n.top_elevation})),
                "wall_thickness": wa.wall_thickness,
                "surveyed": wa.surveyed, "source_file": wa.source_file, "source_sha256": wa.source_sha256,
                "alpha": if wa.alpha.is_finite() { j!(wa.alpha) } else { j!(null) },
                "quality": wa.quality.iter().filter(|(_, v)| v.is_finite()).map(|(k, v)| (k.clone(), j!(v))).collect::<serde_json::Map<_, _>>(),
                "attrs": wa.attrs,
            }),
        );
        if !port_nodes.is_empty() {
            n.children = Some(port_nodes);
        }
        children.push(b.root.push(n));
    }
    for (ci, c) in prep.cables.iter().enumerate() {
        let ca = c.asset;
        let (anchor, pos, nor, tris) = &cable_meshes[ci];
        let anchor = *anchor;
        let mat = c.run.map(|r| run_mats[r]).unwrap_or(free_mat);
        let mesh = b.mesh(&ca.id, pos, nor, tris, mat);
        let n = node(
            &ca.id,
            Some(mesh),
            anchor,
            j!({
                "type": "cable", "well_id": ca.well_id, "radius": ca.radius, "diameter": 2.0 * ca.radius,
                "length": if ca.length.is_finite() { j!(ca.length) } else { j!(null) },
                "run_id": c.run.map(|r| prep.runs[r].asset.id.clone()),
                "centerline_enh": c.line,
            }),
        );
        children.push(b.root.push(n));
    }
    let top = b.root.push(json::Node {
        name: Some("wellbim".into()),
        children: Some(children),
        extras: raw(j!({
            "crs_epsg": crs.epsg,
            "origin": { "easting": o[0], "northing": o[1], "height": o[2] },
        })),
        ..Default::default()
    });
    let scene = b.root.push(json::Scene {
        extensions: None,
        extras: None,
        name: Some("wellbim".into()),
        nodes: vec![top],
    });
    b.root.scene = Some(scene);
    while b.bin.len() % 4 != 0 {
        b.bin.push(0);
    }
    b.root.buffers.push(json::Buffer {
        byte_length: USize64::from(b.bin.len()),
        name: None,
        uri: None,
        extensions: None,
        extras: None,
    });
    GltfDocument {
        root: b.root,
        bin: b.bin,
    }
}

/// The GLB container bytes of a document.
pub fn glb_bytes(doc: &GltfDocument) -> Result<Vec<u8>> {
    let mut js = serde_json::to_vec(&doc.root).map_err(|e| Error::Internal(format!("glTF JSON: {e}")))?;
    while js.len() % 4 != 0 {
        js.push(b' ');
    }
    let total = 12 + 8 + js.len() + 8 + doc.bin.len();
    let total32 =
        u32::try_from(total).map_err(|_| Error::Invalid("glTF output exceeds the 4 GiB GLB limit".into()))?;
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&total32.to_le_bytes());
    out.extend_from_slice(&(js.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&js);
    out.extend_from_slice(&(doc.bin.len() as u32).to_le_bytes());
    out.extend_from_slice(b"BIN\0");
    out.extend_from_slice(&doc.bin);
    Ok(out)
}

/// In memory: the GLB bytes.
pub fn to_glb(set: &AssetSet, opts: &GltfOptions) -> Result<(Vec<u8>, ExportStats)> {
    let prep = prepare(set, &opts.chamber)?;
    let doc = build(&prep, opts);
    let bytes = glb_bytes(&doc)?;
    let stats = prep.stats("glb", bytes.len() as u64);
    Ok((bytes, stats))
}

/// In memory: the `.gltf` JSON (referring to `bin_uri`) and the `.bin` bytes.
pub fn to_gltf_separate(
    set: &AssetSet,
    opts: &GltfOptions,
    bin_uri: &str,
) -> Result<(Vec<u8>, Vec<u8>, ExportStats)> {
    let prep = prepare(set, &opts.chamber)?;
    let mut doc = build(&prep, opts);
    doc.root.buffers[0].uri = Some(bin_uri.to_string());
    let js = serde_json::to_vec_pretty(&doc.root).map_err(|e| Error::Internal(format!("glTF JSON: {e}")))?;
    let stats = prep.stats("gltf", (js.len() + doc.bin.len()) as u64);
    Ok((js, doc.bin, stats))
}

/// Writes a `.glb`, or a `.gltf` plus `<stem>.bin` next to it, atomically (both complete before
/// either replaces an existing pair: [`crate::io::atomic::write_atomic_all`]).
pub fn write(path: &Path, set: &AssetSet, opts: &GltfOptions) -> Result<ExportStats> {
    let container = opts.container.unwrap_or_else(|| {
        if path.extension().is_some_and(|e| e.eq_ignore_ascii_case("gltf")) {
            GltfContainer::Separate
        } else {
            GltfContainer::Glb
        }
    });
    match container {
        GltfContainer::Glb => {
            let (bytes, mut stats) = to_glb(set, opts)?;
            stats.bytes = write_bytes(path, &bytes)?;
            Ok(stats)
        }
        GltfContainer::Separate => {
            let stem = path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "wellbim".into());
            let bin_name = format!("{stem}.bin");
            let bin_path = path.with_file_name(&bin_name);
            // the uri is relative; percent-encode what URIs do not allow
            let uri: String = bin_name
                .bytes()
                .map(|c| {
                    if c.is_ascii_alphanumeric() || b"-._~".contains(&c) {
                        (c as char).to_string()
                    } else {
                        format!("%{c:02X}")
                    }
                })
                .collect();
            let (js, bin, mut stats) = to_gltf_separate(set, opts, &uri)?;
            // both complete before either replaces a good pair; the .gltf, which refers to the
            // .bin, goes last
            crate::io::atomic::write_atomic_all(&[
                (bin_path.as_path(), bin.as_slice()),
                (path, js.as_slice()),
            ])?;
            stats.bytes = (bin.len() + js.len()) as u64;
            Ok(stats)
        }
    }
}
