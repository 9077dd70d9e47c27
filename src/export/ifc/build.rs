//! The IFC model, layer by layer: project, units and contexts → georeferencing → spatial tree →
//! elements with their representations → ports, connections and systems → property sets.

use super::guid::global_id;
use super::step::{Arena, Header, V};
use super::{ChamberBody, IfcOptions, IfcSchema};
use crate::export::{ExportStats, Prepared, PreparedWell};
use crate::model::normalize;
use std::collections::{BTreeMap, HashSet};

/// Rounds to the micrometre: keeps files short and stable without losing anything a scan has.
fn r6(x: f64) -> f64 {
    let v = (x * 1e6).round() / 1e6;
    if v == 0.0 {
        0.0
    } else {
        v
    }
}

struct Ctx {
    model: u32,
    body: u32,
    axis: u32,
    footprint: u32,
    dir_z: u32,
    site_placement: u32,
}

fn gid(key: &str) -> V {
    V::Str(global_id(key))
}

fn point3(a: &mut Arena, p: [f64; 3]) -> u32 {
    a.add("IFCCARTESIANPOINT", &[V::reals(&[r6(p[0]), r6(p[1]), r6(p[2])])])
}

fn point2(a: &mut Arena, p: [f64; 2]) -> u32 {
    a.add("IFCCARTESIANPOINT", &[V::reals(&[r6(p[0]), r6(p[1])])])
}

fn direction(a: &mut Arena, d: &[f64]) -> u32 {
    a.add("IFCDIRECTION", &[V::reals(d)])
}

fn placement3(a: &mut Arena, loc: [f64; 3], axis: Option<([f64; 3], [f64; 3])>) -> u32 {
    let p = point3(a, loc);
    match axis {
        None => a.add("IFCAXIS2PLACEMENT3D", &[V::Ref(p), V::Null, V::Null]),
        Some((z, x)) => {
            let dz = direction(a, &z);
            let dx = direction(a, &x);
            a.add("IFCAXIS2PLACEMENT3D", &[V::Ref(p), V::Ref(dz), V::Ref(dx)])
        }
    }
}

fn local_placement(
    a: &mut Arena,
    rel: Option<u32>,
    loc: [f64; 3],
    axis: Option<([f64; 3], [f64; 3])>,
) -> u32 {
    let ax = placement3(a, loc, axis);
    a.add(
        "IFCLOCALPLACEMENT",
        &[rel.map(V::Ref).unwrap_or(V::Null), V::Ref(ax)],
    )
}

/// A closed 2D polyline (first point repeated by reference, as GEM111 wants).
fn closed_polyline2(a: &mut Arena, pts: &[[f64; 2]]) -> u32 {
    let mut ids: Vec<u32> = pts.iter().map(|p| point2(a, *p)).collect();
    ids.push(ids[0]);
    a.add("IFCPOLYLINE", &[V::refs(&ids)])
}

/// Drops points that round to the same micrometre position as their predecessor.
fn dedup_rounded(pts: impl Iterator<Item = [f64; 3]>) -> Vec<[f64; 3]> {
    let mut out: Vec<[f64; 3]> = Vec::new();
    for p in pts {
        let q = [r6(p[0]), r6(p[1]), r6(p[2])];
        if out
            .last()
            .is_some_and(|l| crate::model::norm(crate::model::sub(*l, q)) <= 2e-5)
        {
            continue;
        }
        out.push(q);
    }
    out
}

fn prop(a: &mut Arena, name: &str, ty: &'static str, v: V) -> u32 {
    a.add(
        "IFCPROPERTYSINGLEVALUE",
        &[V::s(name), V::Null, V::typed(ty, v), V::Null],
    )
}

fn pset(a: &mut Arena, key: &str, name: &str, props: &[u32], objects: &[u32]) {
    if props.is_empty() || objects.is_empty() {
        return;
    }
    let ps = a.add(
        "IFCPROPERTYSET",
        &[
            gid(&format!("pset/{name}/{key}")),
            V::Null,
            V::s(name),
            V::Null,
            V::refs(props),
        ],
    );
    a.add(
        "IFCRELDEFINESBYPROPERTIES",
        &[
            gid(&format!("rel/pset/{name}/{key}")),
            V::Null,
            V::Null,
            V::Null,
            V::refs(objects),
            V::Ref(ps),
        ],
    );
}

fn timestamp(prep: &Prepared, opts: &IfcOptions) -> String {
    if let Some(t) = &opts.timestamp {
        return t.clone();
    }
    let is_date = |s: &str| {
        let b = s.as_bytes();
        b.len() >= 10
            && b[..10].iter().enumerate().all(|(i, c)| {
                if i == 4 || i == 7 {
                    *c == b'-'
                } else {
                    c.is_ascii_digit()
                }
            })
    };
    prep.wells
        .iter()
        .map(|w| w.asset.surveyed.as_str())
        .filter(|s| is_date(s))
        .map(|s| &s[..10])
        .max()
        .map(|d| format!("{d}T00:00:00"))
        .unwrap_or_else(|| "1970-01-01T00:00:00".into())
}

fn header(prep: &Prepared, opts: &IfcOptions, file_name: &str) -> Header {
    Header {
        view_definition: match opts.schema {
            IfcSchema::Ifc4x3Add2 => "ViewDefinition [ReferenceView]".into(),
            IfcSchema::Ifc4 => "ViewDefinition [ReferenceView_V1.2]".into(),
        },
        file_name: file_name.to_string(),
        timestamp: timestamp(prep, opts),
        author: opts.author.clone(),
        organization: opts.organization.clone(),
        preprocessor: format!("wellbim {}", env!("CARGO_PKG_VERSION")),
        originating_system: format!("wellbim {}", env!("CARGO_PKG_VERSION")),
        schema: opts.schema.identifier().to_string(),
    }
}

/// Units, contexts, project; returns the contexts and the length unit.
fn project(a: &mut Arena, prep: &Prepared, opts: &IfcOptions) -> (Ctx, u32, u32) {
    let metre = a.add(
        "IFCSIUNIT",
        &[V::Derived, V::Enum("LENGTHUNIT"), V::Null, V::Enum("METRE")],
    );
    let area = a.add(
        "IFCSIUNIT",
        &[V::Derived, V::Enum("AREAUNIT"), V::Null, V::Enum("SQUARE_METRE")],
    );
    let volume = a.add(
        "IFCSIUNIT",
        &[V::Derived, V::Enum("VOLUMEUNIT"), V::Null, V::Enum("CUBIC_METRE")],
    );
    let radian = a.add(
        "IFCSIUNIT",
        &[V::Derived, V::Enum("PLANEANGLEUNIT"), V::Null, V::Enum("RADIAN")],
    );
    let units = a.add("IFCUNITASSIGNMENT", &[V::refs(&[metre, area, volume, radian])]);

    let wcs = placement3(a, [0.0; 3], None);
    let north = direction(a, &[0.0, 1.0]);
    let model = a.add(
        "IFCGEOMETRICREPRESENTATIONCONTEXT",
        &[
            V::Null,
            V::s("Model"),
            V::Int(3),
            V::Real(1e-5),
            V::Ref(wcs),
            V::Ref(north),
        ],
    );
    let sub = |a: &mut Arena, id: &str, view: &'static str| {
        a.add(
            "IFCGEOMETRICREPRESENTATIONSUBCONTEXT",
            &[
                V::s(id),
                V::s("Model"),
                V::Derived,
                V::Derived,
                V::Derived,
                V::Derived,
                V::Ref(model),
                V::Null,
                V::Enum(view),
                V::Null,
            ],
        )
    };
    let body = sub(a, "Body", "MODEL_VIEW");
    let axis = sub(a, "Axis", "GRAPH_VIEW");
    let footprint = sub(a, "FootPrint", "PLAN_VIEW");
    let proj = a.add(
        "IFCPROJECT",
        &[
            gid("project"),
            V::Null,
            V::s(&opts.project_name),
            V::s(format!(
                "{} cable wells, {} cables reconstructed from laser scans",
                prep.wells.len(),
                prep.cables.len()
            )),
            V::Null,
            V::Null,
            V::Null,
            V::refs(&[model]),
            V::Ref(units),
        ],
    );
    let dir_z = direction(a, &[0.0, 0.0, 1.0]);
    let site_placement = local_placement(a, None, [0.0; 3], None);
    (
        Ctx {
            model,
            body,
            axis,
            footprint,
            dir_z,
            site_placement,
        },
        proj,
        metre,
    )
}

/// Pulls `DATUM["name"` out of a WKT definition.
fn wkt_datum(wkt: &str) -> Option<String> {
    let i = wkt.find("DATUM[\"")? + 7;
    let j = wkt[i..].find('"')?;
    Some(wkt[i..i + j].to_string()).filter(|s| !s.is_empty())
}

/// Pulls `PROJECTION["name"` (WKT1) or `METHOD["name"` (WKT2) out of a WKT definition.
fn wkt_projection(wkt: &str) -> Option<String> {
    for key in ["PROJECTION[\"", "METHOD[\""] {
        if let Some(i) = wkt.find(key) {
            let i = i + key.len();
            let j = wkt[i..].find('"')?;
            return Some(wkt[i..i + j].to_string()).filter(|s| !s.is_empty());
        }
    }
    None
}

fn georeference(a: &mut Arena, prep: &Prepared, ctx: &Ctx, metre: u32) {
    let crs = &prep.set.crs;
    let pcrs = a.add(
        "IFCPROJECTEDCRS",
        &[
            V::s(format!("EPSG:{}", crs.epsg)),
            V::opt_s(Some(crs.name.as_str()).filter(|s| !s.is_empty())),
            V::opt_s(wkt_datum(&crs.wkt).as_deref()),
            V::Null,
            V::opt_s(wkt_projection(&crs.wkt).as_deref()),
            V::Null,
            V::Ref(metre),
        ],
    );
    // local x axis = grid east: no rotation (abscissa 1, ordinate 0), scale 1
    a.add(
        "IFCMAPCONVERSION",
        &[
            V::Ref(ctx.model),
            V::Ref(pcrs),
            V::Real(prep.origin[0]),
            V::Real(prep.origin[1]),
            V::Real(prep.origin[2]),
            V::Real(1.0),
            V::Real(0.0),
            V::Real(1.0),
        ],
    );
}

/// Placement origin of a well in project coordinates: its outline's bounding-box centre at
/// floor level.
fn well_origin(prep: &Prepared, w: &PreparedWell) -> [f64; 3] {
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in &w.shape.outline {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    [
        r6((lo[0] + hi[0]) / 2.0 - prep.origin[0]),
        r6((lo[1] + hi[1]) / 2.0 - prep.origin[1]),
        r6(w.shape.floor - prep.origin[2]),
    ]
}

fn chamber_body(
    a: &mut Arena,
    ctx: &Ctx,
    w: &PreparedWell,
    o: [f64; 3],
    map0: [f64; 3],
    body: ChamberBody,
) -> u32 {
    let ox = map0[0] + o[0];
    let oy = map0[1] + o[1];
    let oz = map0[2] + o[2];
    match body {
        ChamberBody::Extrusion if w.structure.is_some() => {
            // One closed CSG solid: (outer prism ∪ neck shaft) − (chamber space ∪ neck bore).
            // The operands overlap instead of touching, so no faces coincide.
            let st = &w.structure.as_ref().expect("checked by the guard").0;
            let rel = |p: &[f64; 2]| [p[0] - ox, p[1] - oy];
            let inner: Vec<[f64; 2]> = w.shape.outline.iter().map(rel).collect();
            let outer: Vec<[f64; 2]> = st.outer.iter().map(rel).collect();
            let h = w.shape.ceiling - w.shape.floor;
            let t = st.thickness;
            let id = &w.asset.id;
            let extrude = |a: &mut Arena, profile: u32, z0: f64, depth: f64| {
                let at = placement3(a, [0.0, 0.0, r6(z0)], None);
                a.add(
                    "IFCEXTRUDEDAREASOLID",
                    &[V::Ref(profile), V::Ref(at), V::Ref(ctx.dir_z), V::Real(r6(depth))],
                )
            };
            let boolean = |a: &mut Arena, op: &'static str, x: u32, y: u32| {
                a.add("IFCBOOLEANRESULT", &[V::Enum(op), V::Ref(x), V::Ref(y)])
            };
            let outer_curve = closed_polyline2(a, &outer);
            let outer_prof = a.add(
                "IFCARBITRARYCLOSEDPROFILEDEF",
                &[
                    V::Enum("AREA"),
                    V::s(format!("{id} outer outline")),
                    V::Ref(outer_curve),
                ],
            );
            let inner_curve = closed_polyline2(a, &inner);
            let inner_prof = a.add(
                "IFCARBITRARYCLOSEDPROFILEDEF",
                &[
                    V::Enum("AREA"),
                    V::s(format!("{id} floor outline")),
                    V::Ref(inner_curve),
                ],
            );
            let mut solid_part = extrude(a, outer_prof, -t, h + st.roof + t);
            let mut void_part = extrude(a, inner_prof, 0.0, h);
            if let Some((c, r, top)) = st.neck {
                let cp = point2(a, [c[0] - ox, c[1] - oy]);
                let cpos = a.add("IFCAXIS2PLACEMENT2D", &[V::Ref(cp), V::Null]);
                let top = top - w.shape.floor;
                let len = st.shaft_length(&w.shape);
                if len > 1e-3 {
                    let shaft = a.add(
                        "IFCCIRCLEPROFILEDEF",
                        &[
                            V::Enum("AREA"),
                            V::s(format!("{id} neck shaft")),
                            V::Ref(cpos),
                            V::Real(r6(r + t)),
                        ],
                    );
                    let shaft = extrude(a, shaft, h, top - h);
                    solid_part = boolean(a, "UNION", solid_part, shaft);
                }
                let bore = a.add(
                    "IFCCIRCLEPROFILEDEF",
                    &[
                        V::Enum("AREA"),
                        V::s(format!("{id} neck opening")),
                        V::Ref(cpos),
                        V::Real(r6(r)),
                    ],
                );
                let d = 0.25 * h.min(t);
                let bore = extrude(a, bore, h - d, top - h + 2.0 * d);
                void_part = boolean(a, "UNION", void_part, bore);
            }
            let body = boolean(a, "DIFFERENCE", solid_part, void_part);
            a.add(
                "IFCSHAPEREPRESENTATION",
                &[V::Ref(ctx.body), V::s("Body"), V::s("CSG"), V::refs(&[body])],
            )
        }
        ChamberBody::Extrusion => {
            let pts: Vec<[f64; 2]> = w.shape.outline.iter().map(|p| [p[0] - ox, p[1] - oy]).collect();
            let pl = closed_polyline2(a, &pts);
            let prof = a.add(
                "IFCARBITRARYCLOSEDPROFILEDEF",
                &[
                    V::Enum("AREA"),
                    V::s(format!("{} floor outline", w.asset.id)),
                    V::Ref(pl),
                ],
            );
            let h = w.shape.ceiling - w.shape.floor;
            let mut items = vec![a.add(
                "IFCEXTRUDEDAREASOLID",
                &[V::Ref(prof), V::Null, V::Ref(ctx.dir_z), V::Real(r6(h))],
            )];
            if let (Some(neck), Some((_, top))) = (&w.asset.neck, &w.shape.neck) {
                let c = point2(a, [neck.center[0] - ox, neck.center[1] - oy]);
                let pos2 = a.add("IFCAXIS2PLACEMENT2D", &[V::Ref(c), V::Null]);
                let circ = a.add(
                    "IFCCIRCLEPROFILEDEF",
                    &[
                        V::Enum("AREA"),
                        V::s(format!("{} neck", w.asset.id)),
                        V::Ref(pos2),
                        V::Real(r6(neck.radius)),
                    ],
                );
                let pos3 = placement3(a, [0.0, 0.0, r6(h)], None);
                items.push(a.add(
                    "IFCEXTRUDEDAREASOLID",
                    &[
                        V::Ref(circ),
                        V::Ref(pos3),
                        V::Ref(ctx.dir_z),
                        V::Real(r6(top - w.shape.ceiling)),
                    ],
                ));
            }
            a.add(
                "IFCSHAPEREPRESENTATION",
                &[
                    V::Ref(ctx.body),
                    V::s("Body"),
                    V::s("SweptSolid"),
                    V::refs(&items),
                ],
            )
        }
        ChamberBody::Tessellated => {
            let mesh = w.structure.as_ref().map(|s| &s.1).unwrap_or(&w.mesh);
            let coords: Vec<V> = mesh
                .positions
                .iter()
                .map(|p| V::reals(&[r6(p[0] - ox), r6(p[1] - oy), r6(p[2] - oz)]))
                .collect();
            let list = a.add_point_list(coords);
            let idx: Vec<V> = mesh
                .triangles
                .iter()
                .map(|t| V::List(t.iter().map(|&i| V::Int(i as i64 + 1)).collect()))
                .collect();
            let fs = a.add(
                "IFCTRIANGULATEDFACESET",
                &[V::Ref(list), V::Null, V::Bool(true), V::List(idx), V::Null],
            );
            a.add(
                "IFCSHAPEREPRESENTATION",
                &[
                    V::Ref(ctx.body),
                    V::s("Body"),
                    V::s("Tessellation"),
                    V::refs(&[fs]),
                ],
            )
        }
    }
}

impl Arena {
    fn add_point_list(&mut self, coords: Vec<V>) -> u32 {
        // IFC4X3 added an optional TagList; the arena does not know the schema, so the caller's
        // schema is kept in a thread-free flag set by `build`.
        if self.schema_4x3 {
            self.add("IFCCARTESIANPOINTLIST3D", &[V::List(coords), V::Null])
        } else {
            self.add("IFCCARTESIANPOINTLIST3D", &[V::List(coords)])
        }
    }
}

/// Builds the whole file.
pub fn build(prep: &Prepared, opts: &IfcOptions, file_name: &str) -> (String, ExportStats) {
    let mut a = Arena::with_capacity(4096 + prep.wells.len() * 6000 + prep.cables.len() * 3000);
    a.schema_4x3 = opts.schema == IfcSchema::Ifc4x3Add2;
    let mut stats = prep.stats("ifc", 0);
    let (ctx, proj, metre) = project(&mut a, prep, opts);
    georeference(&mut a, prep, &ctx, metre);

    let site = a.add(
        "IFCSITE",
        &[
            gid("site"),
            V::Null,
            V::s("Site"),
            V::s(format!("cable well network, {}", prep.set.crs.name)),
            V::Null,
            V::Ref(ctx.site_placement),
            V::Null,
            V::Null,
            V::Enum("ELEMENT"),
            V::Null,
            V::Null,
            V::Real(prep.origin[2]),
            V::Null,
            V::Null,
        ],
    );
    a.add(
        "IFCRELAGGREGATES",
        &[
            gid("rel/aggregates/project"),
            V::Null,
            V::Null,
            V::Null,
            V::Ref(proj),
            V::refs(&[site]),
        ],
    );

    // ---- chambers
    let mut well_ids = Vec::with_capacity(prep.wells.len());
    let mut well_placements = Vec::with_capacity(prep.wells.len());
    let mut well_origins = Vec::with_capacity(prep.wells.len());
    let mut by_kind: BTreeMap<&'static str, Vec<u32>> = BTreeMap::new();
    for w in &prep.wells {
        let wa = w.asset;
        let o = well_origin(prep, w);
        let pl = local_placement(&mut a, Some(ctx.site_placement), o, None);
        let body = chamber_body(&mut a, &ctx, w, o, prep.origin, opts.body);
        let fp_pts: Vec<[f64; 2]> = w
            .shape
            .outline
            .iter()
            .map(|p| [p[0] - prep.origin[0] - o[0], p[1] - prep.origin[1] - o[1]])
            .collect();
        let fp = closed_polyline2(&mut a, &fp_pts);
        let fp_rep = a.add(
            "IFCSHAPEREPRESENTATION",
            &[
                V::Ref(ctx.footprint),
                V::s("FootPrint"),
                V::s("Curve2D"),
                V::refs(&[fp]),
            ],
        );
        let pds = a.add(
            "IFCPRODUCTDEFINITIONSHAPE",
            &[V::Null, V::Null, V::refs(&[body, fp_rep])],
        );
        let el = a.add(
            "IFCDISTRIBUTIONCHAMBERELEMENT",
            &[
                gid(&format!("well/{}", wa.id)),
                V::Null,
                V::s(&wa.id),
                V::s(format!("{} cable well reconstructed from laser scan", wa.kind)),
                V::Null,
                V::Ref(pl),
                V::Ref(pds),
                V::s(&wa.id),
                V::Enum("MANHOLE"),
            ],
        );
        by_kind.entry(wa.kind.as_str()).or_default().push(el);
        well_ids.push(el);
        well_placements.push(pl);
        well_origins.push(o);
    }

    // ---- cables
    let mut cable_ids = Vec::with_capacity(prep.cables.len());
    for c in &prep.cables {
        let pts = dedup_rounded(c.line.iter().map(|p| {
            [
                p[0] - prep.origin[0],
                p[1] - prep.origin[1],
                p[2] - prep.origin[2],
            ]
        }));
        let o = pts[0];
        let local: Vec<[f64; 3]> = pts
            .iter()
            .map(|p| [r6(p[0] - o[0]), r6(p[1] - o[1]), r6(p[2] - o[2])])
            .collect();
        let local = dedup_rounded(local.into_iter());
        let pl = local_placement(&mut a, Some(ctx.site_placement), o, None);
        let ids: Vec<u32> = local.iter().map(|p| point3(&mut a, *p)).collect();
        let line = a.add("IFCPOLYLINE", &[V::refs(&ids)]);
        let disk = a.add(
            "IFCSWEPTDISKSOLID",
            &[
                V::Ref(line),
                V::Real(r6(c.asset.radius)),
                V::Null,
                V::Null,
                V::Null,
            ],
        );
        let axis = a.add(
            "IFCSHAPEREPRESENTATION",
            &[V::Ref(ctx.axis), V::s("Axis"), V::s("Curve3D"), V::refs(&[line])],
        );
        let body = a.add(
            "IFCSHAPEREPRESENTATION",
            &[
                V::Ref(ctx.body),
                V::s("Body"),
                V::s("AdvancedSweptSolid"),
                V::refs(&[disk]),
            ],
        );
        let pds = a.add(
            "IFCPRODUCTDEFINITIONSHAPE",
            &[V::Null, V::Null, V::refs(&[axis, body])],
        );
        let el = a.add(
            "IFCCABLESEGMENT",
            &[
                gid(&format!("cable/{}", c.asset.id)),
                V::Null,
                V::s(&c.asset.id),
                V::s(format!("cable in well {}", c.asset.well_id)),
                V::Null,
                V::Ref(pl),
                V::Ref(pds),
                V::s(&c.asset.id),
                V::Enum("CABLESEGMENT"),
            ],
        );
        cable_ids.push(el);
    }

    // ---- spatial containment
    let mut contained: Vec<u32> = well_ids.clone();
    contained.extend_from_slice(&cable_ids);
    if !contained.is_empty() {
        a.add(
            "IFCRELCONTAINEDINSPATIALSTRUCTURE",
            &[
                gid("rel/contained/site"),
                V::Null,
                V::s("Site contents"),
                V::Null,
                V::refs(&contained),
                V::Ref(site),
            ],
        );
    }

    // ---- types
    let mut types = Vec::new();
    for (kind, els) in &by_kind {
        let ty = a.add(
            "IFCDISTRIBUTIONCHAMBERELEMENTTYPE",
            &[
                gid(&format!("type/chamber/{kind}")),
                V::Null,
                V::s(format!("Cable well ({kind})")),
                V::s(format!("{kind} underground cable well (manhole)")),
                V::Null,
                V::Null,
                V::Null,
                V::Null,
                V::s(*kind),
                V::Enum("MANHOLE"),
            ],
        );
        a.add(
            "IFCRELDEFINESBYTYPE",
            &[
                gid(&format!("rel/type/chamber/{kind}")),
                V::Null,
                V::Null,
                V::Null,
                V::refs(els),
                V::Ref(ty),
            ],
        );
        types.push(ty);
    }
    if !cable_ids.is_empty() {
        let ty = a.add(
            "IFCCABLESEGMENTTYPE",
            &[
                gid("type/cable"),
                V::Null,
                V::s("Cable segment"),
                V::s("cable segment measured in a cable well"),
                V::Null,
                V::Null,
                V::Null,
                V::Null,
                V::Null,
                V::Enum("CABLESEGMENT"),
            ],
        );
        a.add(
            "IFCRELDEFINESBYTYPE",
            &[
                gid("rel/type/cable"),
                V::Null,
                V::Null,
                V::Null,
                V::refs(&cable_ids),
                V::Ref(ty),
            ],
        );
        types.push(ty);
    }
    if !types.is_empty() {
        a.add(
            "IFCRELDECLARES",
            &[
                gid("rel/declares/types"),
                V::Null,
                V::s("Types"),
                V::Null,
                V::Ref(proj),
                V::refs(&types),
            ],
        );
    }

    // ---- ports, nested on their wells
    let mut port_ids = vec![0u32; prep.ports.len()];
    let mut nested: BTreeMap<usize, Vec<u32>> = BTreeMap::new();
    for (k, p) in prep.ports.iter().enumerate() {
        let pa = p.asset;
        let o = well_origins[p.well];
        let loc = [
            r6(pa.position[0] - prep.origin[0] - o[0]),
            r6(pa.position[1] - prep.origin[1] - o[1]),
            r6(pa.position[2] - prep.origin[2] - o[2]),
        ];
        let axis = normalize(pa.direction).map(|z| {
            let helper = if z[2].abs() < 0.9 {
                [0.0, 0.0, 1.0]
            } else {
                [1.0, 0.0, 0.0]
            };
            let x = normalize(crate::model::cross(helper, z)).unwrap_or([1.0, 0.0, 0.0]);
            let x = crate::model::cross(z, x);
            (z, normalize(x).unwrap_or([1.0, 0.0, 0.0]))
        });
        let pl = local_placement(&mut a, Some(well_placements[p.well]), loc, axis);
        let id = a.add(
            "IFCDISTRIBUTIONPORT",
            &[
                gid(&format!("port/{}", pa.id)),
                V::Null,
                V::s(&pa.id),
                V::s(format!(
                    "passage of cable {} through the wall of well {} (radius {:.3} m)",
                    pa.cable_id, pa.well_id, pa.radius
                )),
                V::Null,
                V::Ref(pl),
                V::Null,
                V::Enum("SOURCEANDSINK"),
                V::Enum("CABLE"),
                V::Enum("ELECTRICAL"),
            ],
        );
        port_ids[k] = id;
        nested.entry(p.well).or_default().push(id);
    }
    for (w, ports) in &nested {
        a.add(
            "IFCRELNESTS",
            &[
                gid(&format!("rel/nests/{}", prep.wells[*w].asset.id)),
                V::Null,
                V::s("Ports"),
                V::Null,
                V::Ref(well_ids[*w]),
                V::refs(ports),
            ],
        );
    }

    // ---- links: a port can be the relating side of one connection and the related side of one
    let mut relating = HashSet::new();
    let mut related = HashSet::new();
    let mut links = 0;
    for l in &prep.links {
        if !relating.insert(l.a) || !related.insert(l.b) {
            stats.skipped.push(format!(
                "link {} (IFC allows one connection per port side; port already connected)",
                l.asset.id
            ));
            continue;
        }
        a.add(
            "IFCRELCONNECTSPORTS",
            &[
                gid(&format!("link/{}", l.asset.id)),
                V::Null,
                V::s(&l.asset.id),
                V::s(format!(
                    "{} link, confidence {:.3}",
                    l.asset.origin, l.asset.confidence
                )),
                V::Ref(port_ids[l.a]),
                V::Ref(port_ids[l.b]),
                V::Null,
            ],
        );
        links += 1;
    }
    stats.links = links;

    // ---- runs as distribution systems
    for r in &prep.runs {
        let sys = a.add(
            "IFCDISTRIBUTIONSYSTEM",
            &[
                gid(&format!("run/{}", r.asset.id)),
                V::Null,
                V::s(&r.asset.id),
                V::s(format!("cable run through {} wells", r.wells.len())),
                V::Null,
                V::Null,
                V::Enum("ELECTRICAL"),
            ],
        );
        let mut members: Vec<u32> = r.cables.iter().map(|&c| cable_ids[c]).collect();
        members.extend(r.wells.iter().map(|&w| well_ids[w]));
        a.add(
            "IFCRELASSIGNSTOGROUP",
            &[
                gid(&format!("rel/group/{}", r.asset.id)),
                V::Null,
                V::Null,
                V::Null,
                V::refs(&members),
                V::Null,
                V::Ref(sys),
            ],
        );
        a.add(
            "IFCRELSERVICESBUILDINGS",
            &[
                gid(&format!("rel/services/{}", r.asset.id)),
                V::Null,
                V::Null,
                V::Null,
                V::Ref(sys),
                V::refs(&[site]),
            ],
        );
    }

    // ---- property sets
    for (k, w) in prep.wells.iter().enumerate() {
        let wa = w.asset;
        let el = [well_ids[k]];
        let mut props = vec![
            prop(
                &mut a,
                "InvertLevel",
                "IFCLENGTHMEASURE",
                V::Real(r6(w.shape.floor)),
            ),
            prop(
                &mut a,
                "SoffitLevel",
                "IFCLENGTHMEASURE",
                V::Real(r6(w.shape.ceiling)),
            ),
        ];
        if let Some(t) = wa.wall_thickness.filter(|t| t.is_finite() && *t > 0.0) {
            props.push(prop(
                &mut a,
                "WallThickness",
                "IFCPOSITIVELENGTHMEASURE",
                V::Real(r6(t)),
            ));
        }
        if let Some(n) = &wa.neck {
            props.push(prop(
                &mut a,
                "AccessLengthOrRadius",
                "IFCPOSITIVELENGTHMEASURE",
                V::Real(r6(n.radius)),
            ));
        }
        pset(
            &mut a,
            &wa.id,
            "Pset_DistributionChamberElementTypeManhole",
            &props,
            &el,
        );

        let q = |a: &mut Arena, ty: &'static str, name: &str, v: f64| {
            a.add(ty, &[V::s(name), V::Null, V::Null, V::Real(r6(v)), V::Null])
        };
        let area = crate::model::polygon::signed_area(&w.shape.outline);
        let (net, body_extra) = match &w.structure {
            Some((st, _)) => (st.volume(&w.shape), st.volume(&w.shape)),
            None => (w.volume, 0.0),
        };
        let quantities = vec![
            q(
                &mut a,
                "IFCQUANTITYLENGTH",
                "Depth",
                w.shape.ceiling - w.shape.floor,
            ),
            q(
                &mut a,
                "IFCQUANTITYAREA",
                "GrossSurfaceArea",
                w.structure.as_ref().map(|s| &s.1).unwrap_or(&w.mesh).area(),
            ),
            // with a wall thickness the body is the structure: gross = inside the outer faces,
            // net = the concrete; without, both are the chamber's inner space
            q(&mut a, "IFCQUANTITYVOLUME", "GrossVolume", w.volume + body_extra),
            q(&mut a, "IFCQUANTITYVOLUME", "NetVolume", net),
        ];
        let qto = a.add(
            "IFCELEMENTQUANTITY",
            &[
                gid(&format!("qto/{}", wa.id)),
                V::Null,
                V::s("Qto_DistributionChamberElementBaseQuantities"),
                V::Null,
                V::s("wellbim: closed chamber solid (floor outline extruded to the ceiling, plus neck)"),
                V::refs(&quantities),
            ],
        );
        a.add(
            "IFCRELDEFINESBYPROPERTIES",
            &[
                gid(&format!("rel/qto/{}", wa.id)),
                V::Null,
                V::Null,
                V::Null,
                V::refs(&el),
                V::Ref(qto),
            ],
        );

        let mut props = vec![
            prop(&mut a, "WellKind", "IFCLABEL", V::s(wa.kind.as_str())),
            prop(&mut a, "SourceFile", "IFCTEXT", V::s(&wa.source_file)),
            prop(&mut a, "SourceSHA256", "IFCIDENTIFIER", V::s(&wa.source_sha256)),
            prop(&mut a, "SurveyDate", "IFCTEXT", V::s(&wa.surveyed)),
            prop(&mut a, "FloorArea", "IFCAREAMEASURE", V::Real(r6(area))),
            prop(
                &mut a,
                "Height",
                "IFCLENGTHMEASURE",
                V::Real(r6(w.shape.ceiling - w.shape.floor)),
            ),
            prop(&mut a, "ChamberVolume", "IFCVOLUMEMEASURE", V::Real(r6(w.volume))),
        ];
        if wa.alpha.is_finite() {
            props.push(prop(&mut a, "ContourAlpha", "IFCREAL", V::Real(wa.alpha)));
        }
        for (key, v) in &wa.quality {
            if v.is_finite() {
                props.push(prop(&mut a, &format!("Quality.{key}"), "IFCREAL", V::Real(*v)));
            }
        }
        for (key, v) in &wa.attrs {
            props.push(prop(&mut a, &format!("Attr.{key}"), "IFCTEXT", V::s(v)));
        }
        pset(
            &mut a,
            &format!("well/{}", wa.id),
            "WellBIM_Reconstruction",
            &props,
            &el,
        );
    }
    for (k, c) in prep.cables.iter().enumerate() {
        let ca = c.asset;
        let el = [cable_ids[k]];
        let d = prop(
            &mut a,
            "OverallDiameter",
            "IFCPOSITIVELENGTHMEASURE",
            V::Real(r6(2.0 * ca.radius)),
        );
        pset(&mut a, &ca.id, "Pset_CableSegmentTypeCableSegment", &[d], &el);
        let mut props = vec![
            prop(&mut a, "WellId", "IFCIDENTIFIER", V::s(&ca.well_id)),
            prop(
                &mut a,
                "Radius",
                "IFCPOSITIVELENGTHMEASURE",
                V::Real(r6(ca.radius)),
            ),
        ];
        if ca.length.is_finite() {
            props.push(prop(&mut a, "Length", "IFCLENGTHMEASURE", V::Real(r6(ca.length))));
        }
        if let Some(r) = c.run {
            props.push(prop(
                &mut a,
                "RunId",
                "IFCIDENTIFIER",
                V::s(&prep.runs[r].asset.id),
            ));
        }
        pset(
            &mut a,
            &format!("cable/{}", ca.id),
            "WellBIM_Reconstruction",
            &props,
            &el,
        );
    }

    let h = header(prep, opts, file_name);
    (a.finish(&h), stats)
}
