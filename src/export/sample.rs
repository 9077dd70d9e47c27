//! A hand-built, georeferenced asset network (EPSG:4547, around E 500000, N 3400000) for tests,
//! benches and examples of the exporters: a chain of alternating straight and tee wells with
//! filleted floor outlines and necks, one cable through every well (all in one run), a branch
//! cable in each tee, ports where cables pass the walls, and links between neighbouring wells.

use crate::db::assets::{
    AssetSet, CableAsset, CableRun, CrsInfo, LinkAsset, NeckAsset, PortAsset, WellAsset,
};
use crate::types::WellKind;
use std::collections::BTreeMap;

/// Rounds the convex corners of a counter-clockwise polygon with arcs of `radius` (`segs` chords
/// per arc); concave corners stay sharp.
pub fn fillet(poly: &[[f64; 2]], radius: f64, segs: usize) -> Vec<[f64; 2]> {
    let n = poly.len();
    let mut out = Vec::with_capacity(n * (segs + 1));
    for i in 0..n {
        let p = poly[(i + n - 1) % n];
        let v = poly[i];
        let q = poly[(i + 1) % n];
        let a = [p[0] - v[0], p[1] - v[1]];
        let b = [q[0] - v[0], q[1] - v[1]];
        let (la, lb) = (a[0].hypot(a[1]), b[0].hypot(b[1]));
        let turn = (v[0] - p[0]) * (q[1] - v[1]) - (v[1] - p[1]) * (q[0] - v[0]);
        if turn <= 0.0 || la == 0.0 || lb == 0.0 {
            out.push(v);
            continue;
        }
        let (ua, ub) = ([a[0] / la, a[1] / la], [b[0] / lb, b[1] / lb]);
        let cos = (ua[0] * ub[0] + ua[1] * ub[1]).clamp(-1.0, 1.0);
        let half = cos.acos() / 2.0;
        let d = (radius / half.tan()).min(0.45 * la.min(lb));
        let r = d * half.tan();
        let t1 = [v[0] + ua[0] * d, v[1] + ua[1] * d];
        let t2 = [v[0] + ub[0] * d, v[1] + ub[1] * d];
        let bis = [ua[0] + ub[0], ua[1] + ub[1]];
        let lbis = bis[0].hypot(bis[1]);
        let h = r / half.sin();
        let c = [v[0] + bis[0] / lbis * h, v[1] + bis[1] / lbis * h];
        let a1 = (t1[1] - c[1]).atan2(t1[0] - c[0]);
        let mut a2 = (t2[1] - c[1]).atan2(t2[0] - c[0]);
        // counter-clockwise polygon, convex corner: the arc runs counter-clockwise
        while a2 < a1 {
            a2 += std::f64::consts::TAU;
        }
        for k in 0..=segs {
            let t = a1 + (a2 - a1) * k as f64 / segs as f64;
            out.push([c[0] + r * t.cos(), c[1] + r * t.sin()]);
        }
    }
    out
}

fn crs_4547() -> CrsInfo {
    CrsInfo {
        epsg: 4547,
        name: "CGCS2000 / 3-degree Gauss-Kruger CM 114E".into(),
        wkt: "PROJCS[\"CGCS2000 / 3-degree Gauss-Kruger CM 114E\",GEOGCS[\"China Geodetic Coordinate System 2000\",DATUM[\"China_2000\",SPHEROID[\"CGCS2000\",6378137,298.257222101]],PRIMEM[\"Greenwich\",0],UNIT[\"degree\",0.0174532925199433]],PROJECTION[\"Transverse_Mercator\"],PARAMETER[\"latitude_of_origin\",0],PARAMETER[\"central_meridian\",114],PARAMETER[\"scale_factor\",1],PARAMETER[\"false_easting\",500000],PARAMETER[\"false_northing\",0],UNIT[\"metre\",1],AUTHORITY[\"EPSG\",\"4547\"]]".into(),
        proj4: "+proj=tmerc +lat_0=0 +lon_0=114 +k=1 +x_0=500000 +y_0=0 +ellps=GRS80 +units=m +no_defs".into(),
    }
}

/// A sagging cable between two wall points (9 points).
fn sag(a: [f64; 3], b: [f64; 3], depth: f64) -> Vec<[f64; 3]> {
    (0..9)
        .map(|k| {
            let t = k as f64 / 8.0;
            [
                a[0] + (b[0] - a[0]) * t,
                a[1] + (b[1] - a[1]) * t,
                a[2] + (b[2] - a[2]) * t - depth * 4.0 * t * (1.0 - t),
            ]
        })
        .collect()
}

fn length(line: &[[f64; 3]]) -> f64 {
    line.windows(2)
        .map(|w| crate::model::norm(crate::model::sub(w[1], w[0])))
        .sum()
}

/// `n` wells (at least 1) 20 m apart along grid east; even ones straight, odd ones tee.
pub fn sample_network(n: usize) -> AssetSet {
    let n = n.max(1);
    let (e0, n0) = (500_000.0, 3_400_000.0);
    let mut set = AssetSet {
        crs: crs_4547(),
        wells: Vec::new(),
        cables: Vec::new(),
        ports: Vec::new(),
        links: Vec::new(),
        runs: Vec::new(),
    };
    let mut run = CableRun {
        id: "R-1".into(),
        cables: Vec::new(),
        wells: Vec::new(),
    };
    for i in 0..n {
        let id = format!("W-{:04}", i + 1);
        let tee = i % 2 == 1;
        let (cx, cy) = (e0 + 20.0 * i as f64, n0 + 0.37 * i as f64);
        let ground = 20.0 + 0.05 * i as f64;
        let floor = ground - 2.6;
        let ceiling = floor + 1.9;
        let (hx, hy) = if tee { (1.5, 0.6) } else { (1.0, 0.6) };
        let local: Vec<[f64; 2]> = if tee {
            vec![
                [-hx, -hy],
                [hx, -hy],
                [hx, hy],
                [0.6, hy],
                [0.6, 1.8],
                [-0.6, 1.8],
                [-0.6, hy],
                [-hx, hy],
            ]
        } else {
            vec![[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]]
        };
        let footprint: Vec<[f64; 2]> = fillet(&local, 0.15, 4)
            .into_iter()
            .map(|p| [cx + p[0], cy + p[1]])
            .collect();
        let area = crate::model::polygon::signed_area(&footprint);
        let mut quality = BTreeMap::new();
        quality.insert("points".into(), 250_000.0 + i as f64);
        quality.insert("georef_rms_m".into(), 0.012);
        let mut attrs = BTreeMap::new();
        attrs.insert("owner".into(), "Grid Co. \"East\"".into());
        set.wells.push(WellAsset {
            id: id.clone(),
            kind: if tee { WellKind::Tee } else { WellKind::Straight },
            footprint,
            floor_elevation: floor,
            ceiling_elevation: ceiling,
            height: ceiling - floor,
            area,
            neck: Some(NeckAsset {
                center: [cx, cy],
                radius: 0.35,
                top_elevation: ground,
            }),
            wall_thickness: Some(0.2),
            surveyed: format!("2025-06-{:02}", 1 + i % 28),
            source_file: format!("scans/{id}.e57"),
            source_sha256: format!("{:064x}", i + 1),
            alpha: 0.08,
            quality,
            attrs,
        });
        // main cable, west wall to east wall
        let z = floor + 0.6;
        let west = [cx - hx, cy + 0.1, z];
        let east = [cx + hx, cy + 0.1, z + 0.02];
        let line = sag(west, east, 0.08);
        let cid = format!("C-{:04}-M", i + 1);
        set.cables.push(CableAsset {
            id: cid.clone(),
            well_id: id.clone(),
            radius: 0.025,
            length: length(&line),
            centerline: line,
            run_id: Some("R-1".into()),
        });
        run.cables.push(cid.clone());
        run.wells.push(id.clone());
        set.ports.push(PortAsset {
            id: format!("P-{:04}-W", i + 1),
            well_id: id.clone(),
            cable_id: cid.clone(),
            position: west,
            direction: [-1.0, 0.0, 0.0],
            radius: 0.04,
            unseen: 0.0,
            level: None,
        });
        set.ports.push(PortAsset {
            id: format!("P-{:04}-E", i + 1),
            well_id: id.clone(),
            cable_id: cid.clone(),
            position: east,
            direction: [1.0, 0.0, 0.0],
            radius: 0.04,
            unseen: 0.0,
            level: None,
        });
        if tee {
            // branch from the main cable's middle to the north arm's wall
            let a = [cx - 0.2, cy + 0.1, z - 0.05];
            let m = [cx - 0.2, cy + 0.9, z + 0.1];
            let b = [cx - 0.2, cy + 1.8, z + 0.15];
            let line = vec![a, [cx - 0.2, cy + 0.5, z], m, [cx - 0.2, cy + 1.4, z + 0.15], b];
            let bid = format!("C-{:04}-N", i + 1);
            set.cables.push(CableAsset {
                id: bid.clone(),
                well_id: id.clone(),
                radius: 0.018,
                length: length(&line),
                centerline: line,
                run_id: None,
            });
            set.ports.push(PortAsset {
                id: format!("P-{:04}-N", i + 1),
                well_id: id.clone(),
                cable_id: bid,
                position: b,
                direction: [0.0, 1.0, 0.0],
                radius: 0.03,
                unseen: 0.0,
                level: None,
            });
        }
        if i > 0 {
            set.links.push(LinkAsset {
                id: format!("L-{:04}", i),
                port_a: format!("P-{:04}-E", i),
                port_b: format!("P-{:04}-W", i + 1),
                confidence: if i % 3 == 0 { 1.0 } else { 0.93 },
                origin: if i % 3 == 0 { "user".into() } else { "auto".into() },
            });
        }
    }
    set.runs.push(run);
    set
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fillet_keeps_polygon_ccw_and_shrinks_area_a_bit() {
        let sq = vec![[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [0.0, 1.0]];
        let f = fillet(&sq, 0.1, 4);
        assert_eq!(f.len(), 20);
        let a = crate::model::polygon::signed_area(&f);
        let expect = 2.0 - 4.0 * (0.01 - std::f64::consts::PI * 0.01 / 4.0);
        assert!((a - expect).abs() < 2e-3, "{a} vs {expect}");
    }
}
