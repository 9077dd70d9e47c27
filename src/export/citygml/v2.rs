//! CityGML 2.0 + Utility Network ADE 0.9.9: one `utility:Network` holding every well as a
//! `ConnectionComponent` (lod2 solid, lod0 point, feature graph with a node per port) and every
//! cable as a `Cable` (lod0 centreline, feature graph along it); each cable run is a sub-network;
//! the network graph connects cable ends to the ports they pass and ports to ports along links.

use super::{envelope, esc, escaped, num, pos, pos_list, surface_members, xs_date, CityGmlOptions};
use crate::export::{Prepared, XmlIds};
use rayon::prelude::*;
use std::fmt::Write;

const HEADER: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<core:CityModel xmlns:core="http://www.opengis.net/citygml/2.0"
    xmlns:gml="http://www.opengis.net/gml"
    xmlns:xlink="http://www.w3.org/1999/xlink"
    xmlns:gen="http://www.opengis.net/citygml/generics/2.0"
    xmlns:utility="http://www.citygml.org/ade/utility/0.9.9"
    xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
    xsi:schemaLocation="http://www.opengis.net/citygml/2.0 http://schemas.opengis.net/citygml/2.0/cityGMLBase.xsd http://www.opengis.net/citygml/generics/2.0 http://schemas.opengis.net/citygml/generics/2.0/generics.xsd http://www.citygml.org/ade/utility/0.9.9 http://www.citygml.org/ade/utility/0.9.9/CityGML_UtilityNetworkADE.xsd">
"#;

fn gen_double(out: &mut String, ind: &str, name: &str, v: f64) {
    if v.is_finite() {
        let _ = writeln!(
            out,
            "{ind}<gen:doubleAttribute name=\"{}\"><gen:value>{}</gen:value></gen:doubleAttribute>",
            escaped(name),
            num(v)
        );
    }
}

fn gen_measure(out: &mut String, ind: &str, name: &str, v: f64, uom: &str) {
    if v.is_finite() {
        let _ = writeln!(
            out,
            "{ind}<gen:measureAttribute name=\"{}\"><gen:value uom=\"{uom}\">{}</gen:value></gen:measureAttribute>",
            escaped(name),
            num(v)
        );
    }
}

fn gen_string(out: &mut String, ind: &str, name: &str, v: &str) {
    let _ = writeln!(
        out,
        "{ind}<gen:stringAttribute name=\"{}\"><gen:value>{}</gen:value></gen:stringAttribute>",
        escaped(name),
        escaped(v)
    );
}

fn point(out: &mut String, p: [f64; 3]) {
    out.push_str("<gml:Point srsDimension=\"3\"><gml:pos>");
    pos(out, p);
    out.push_str("</gml:pos></gml:Point>");
}

fn node(out: &mut String, ind: &str, id: &str, kind: &str, p: [f64; 3]) {
    let _ = write!(
        out,
        "{ind}<utility:node><utility:Node gml:id=\"{id}\"><utility:type>{kind}</utility:type><utility:realization>"
    );
    point(out, p);
    out.push_str("</utility:realization></utility:Node></utility:node>\n");
}

fn nearest_end(line: &[[f64; 3]], p: [f64; 3]) -> usize {
    let d = |q: [f64; 3]| crate::model::norm(crate::model::sub(q, p));
    if d(line[0]) <= d(line[line.len() - 1]) {
        0
    } else {
        1
    }
}

pub fn build(prep: &Prepared, opts: &CityGmlOptions) -> String {
    let ids = XmlIds;
    let mut out = String::with_capacity(8192 + prep.wells.len() * 12_000 + prep.cables.len() * 3000);
    out.push_str(HEADER);
    out.push_str("  <gml:name>");
    esc(&mut out, &opts.name);
    out.push_str("</gml:name>\n");
    envelope(&mut out, prep, true);
    let net_id = ids.get("NET", "wellbim");
    let _ = writeln!(
        out,
        "  <core:cityObjectMember>\n    <utility:Network gml:id=\"{net_id}\">"
    );
    out.push_str("      <gml:name>");
    esc(&mut out, &opts.name);
    out.push_str("</gml:name>\n");
    // runs as sub-networks referring to their members
    for r in &prep.runs {
        let rid = ids.get("RUN", &r.asset.id);
        let _ = writeln!(
            out,
            "      <utility:subNetwork>\n        <utility:Network gml:id=\"{rid}\">"
        );
        let _ = writeln!(out, "          <gml:name>{}</gml:name>", escaped(&r.asset.id));
        for &w in &r.wells {
            let id = ids.get("W", &prep.wells[w].asset.id);
            let _ = writeln!(out, "          <utility:networkFeature xlink:href=\"#{id}\"/>");
        }
        for &c in &r.cables {
            let id = ids.get("C", &prep.cables[c].asset.id);
            let _ = writeln!(out, "          <utility:networkFeature xlink:href=\"#{id}\"/>");
        }
        out.push_str("        </utility:Network>\n      </utility:subNetwork>\n");
    }

    // ports per well
    let mut ports_of: Vec<Vec<usize>> = vec![Vec::new(); prep.wells.len()];
    for (k, p) in prep.ports.iter().enumerate() {
        ports_of[p.well].push(k);
    }
    let ind = "          ";
    let chunks: Vec<String> = prep.wells.par_iter().enumerate().map(|(wi, w)| {
        let mut out = String::with_capacity(16 * 1024);
        let wa = w.asset;
        let id = ids.get("W", &wa.id);
        let _ = writeln!(
            out,
            "      <utility:networkFeature>\n        <utility:ConnectionComponent gml:id=\"{id}\">"
        );
        let _ = writeln!(
            out,
            "{ind}<gml:description>{} cable well reconstructed from a laser scan</gml:description>",
            wa.kind
        );
        let _ = writeln!(out, "{ind}<gml:name>{}</gml:name>", escaped(&wa.id));
        if let Some(d) = xs_date(&wa.surveyed) {
            let _ = writeln!(out, "{ind}<core:creationDate>{d}</core:creationDate>");
        }
        let _ = writeln!(
            out,
            "{ind}<core:relativeToTerrain>entirelyBelowTerrain</core:relativeToTerrain>"
        );
        gen_string(&mut out, ind, "kind", wa.kind.as_str());
        gen_measure(&mut out, ind, "floorElevation", w.shape.floor, "m");
        gen_measure(&mut out, ind, "ceilingElevation", w.shape.ceiling, "m");
        gen_measure(&mut out, ind, "height", w.shape.ceiling - w.shape.floor, "m");
        gen_measure(
            &mut out,
            ind,
            "floorArea",
            crate::model::polygon::signed_area(&w.shape.outline),
            "m2",
        );
        gen_measure(&mut out, ind, "volume", w.volume, "m3");
        if let Some(t) = wa.wall_thickness {
            gen_measure(&mut out, ind, "wallThickness", t, "m");
        }
        if let Some(n) = &wa.neck {
            gen_measure(&mut out, ind, "neckRadius", n.radius, "m");
            gen_measure(&mut out, ind, "neckTopElevation", n.top_elevation, "m");
        }
        gen_double(&mut out, ind, "contourAlpha", wa.alpha);
        gen_string(&mut out, ind, "sourceFile", &wa.source_file);
        gen_string(&mut out, ind, "sourceSha256", &wa.source_sha256);
        gen_string(&mut out, ind, "surveyed", &wa.surveyed);
        for (k, v) in &wa.quality {
            gen_double(&mut out, ind, &format!("quality.{k}"), *v);
        }
        for (k, v) in &wa.attrs {
            gen_string(&mut out, ind, &format!("attr.{k}"), v);
        }
        let _ = writeln!(
            out,
            "{ind}<utility:function codeSpace=\"urn:wellbim:function\">cableWell</utility:function>"
        );
        let _ = writeln!(
            out,
            "{ind}<utility:locationQuality>surveyed</utility:locationQuality>"
        );
        let _ = writeln!(
            out,
            "{ind}<utility:elevationQuality>surveyed</utility:elevationQuality>"
        );
        // feature graph: interior node at the chamber centre, one exterior node per port
        let c = crate::model::centroid(&w.solid.vertices[..w.shape.outline.len()]);
        let centre = [c[0], c[1], (w.shape.floor + w.shape.ceiling) / 2.0];
        let fg = ids.get("FG_W", &wa.id);
        let cn = ids.get("N_W", &wa.id);
        let _ = writeln!(
            out,
            "{ind}<utility:featureGraph>\n{ind}  <utility:FeatureGraph gml:id=\"{fg}\">"
        );
        let i2 = format!("{ind}    ");
        node(&mut out, &i2, &cn, "interior", centre);
        for &k in &ports_of[wi] {
            let p = &prep.ports[k];
            let pid = ids.get("N_P", &p.asset.id);
            node(&mut out, &i2, &pid, "exterior", p.asset.position);
        }
        for &k in &ports_of[wi] {
            let p = &prep.ports[k];
            let pid = ids.get("N_P", &p.asset.id);
            let lid = ids.get("IL_P", &p.asset.id);
            let _ = writeln!(
                out,
                "{i2}<utility:interiorFeatureLink><utility:InteriorFeatureLink gml:id=\"{lid}\"><utility:startNode xlink:href=\"#{pid}\"/><utility:endNode xlink:href=\"#{cn}\"/></utility:InteriorFeatureLink></utility:interiorFeatureLink>"
            );
        }
        let _ = writeln!(
            out,
            "{ind}  </utility:FeatureGraph>\n{ind}</utility:featureGraph>"
        );
        let top = match (&wa.neck, &w.shape.neck) {
            (Some(n), Some(_)) => [n.center[0], n.center[1], n.top_elevation],
            _ => [c[0], c[1], w.shape.ceiling],
        };
        let _ = write!(out, "{ind}<utility:lod0Point>");
        point(&mut out, top);
        out.push_str("</utility:lod0Point>\n");
        let sid = ids.get("W_lod2", &wa.id);
        let _ = writeln!(
            out,
            "{ind}<utility:lod2Solid>\n{ind}  <gml:Solid gml:id=\"{sid}\">\n{ind}   <gml:exterior>\n{ind}    <gml:CompositeSurface>"
        );
        surface_members(&mut out, &w.solid, &format!("{ind}     "), None);
        let _ = writeln!(
            out,
            "{ind}    </gml:CompositeSurface>\n{ind}   </gml:exterior>\n{ind}  </gml:Solid>\n{ind}</utility:lod2Solid>"
        );
        let _ = writeln!(out, "{ind}<utility:isActive>true</utility:isActive>");
        let _ = writeln!(
            out,
            "{ind}<utility:class codeSpace=\"http://www.citygml.org/ade/utility/0.9.9/ConnectionComponentValue\">manhole</utility:class>"
        );
        out.push_str("        </utility:ConnectionComponent>\n      </utility:networkFeature>\n");

        out
    }).collect();
    for c in &chunks {
        out.push_str(c);
    }

    let chunks: Vec<String> = prep.cables.par_iter().map(|c| {
        let mut out = String::with_capacity(16 * 1024);
        let ca = c.asset;
        let id = ids.get("C", &ca.id);
        let _ = writeln!(
            out,
            "      <utility:networkFeature>\n        <utility:Cable gml:id=\"{id}\">"
        );
        let _ = writeln!(
            out,
            "{ind}<gml:description>cable in well {}</gml:description>",
            escaped(&ca.well_id)
        );
        let _ = writeln!(out, "{ind}<gml:name>{}</gml:name>", escaped(&ca.id));
        let _ = writeln!(
            out,
            "{ind}<core:relativeToTerrain>entirelyBelowTerrain</core:relativeToTerrain>"
        );
        gen_measure(&mut out, ind, "diameter", 2.0 * ca.radius, "m");
        gen_measure(&mut out, ind, "radius", ca.radius, "m");
        gen_string(&mut out, ind, "wellId", &ca.well_id);
        if let Some(r) = c.run {
            gen_string(&mut out, ind, "runId", &prep.runs[r].asset.id);
        }
        let _ = writeln!(
            out,
            "{ind}<utility:function codeSpace=\"urn:wellbim:function\">cable</utility:function>"
        );
        let _ = writeln!(
            out,
            "{ind}<utility:locationQuality>surveyed</utility:locationQuality>"
        );
        let _ = writeln!(
            out,
            "{ind}<utility:elevationQuality>surveyed</utility:elevationQuality>"
        );
        if ca.length.is_finite() && ca.length > 0.0 {
            let _ = writeln!(
                out,
                "{ind}<utility:measuredLength uom=\"m\">{}</utility:measuredLength>",
                num(ca.length)
            );
        }
        let fg = ids.get("FG_C", &ca.id);
        let na = ids.get("N_CA", &ca.id);
        let nb = ids.get("N_CB", &ca.id);
        let il = ids.get("IL_C", &ca.id);
        let i2 = format!("{ind}    ");
        let _ = writeln!(
            out,
            "{ind}<utility:featureGraph>\n{ind}  <utility:FeatureGraph gml:id=\"{fg}\">"
        );
        node(&mut out, &i2, &na, "exterior", c.line[0]);
        node(&mut out, &i2, &nb, "exterior", c.line[c.line.len() - 1]);
        let _ = write!(
            out,
            "{i2}<utility:interiorFeatureLink><utility:InteriorFeatureLink gml:id=\"{il}\"><utility:startNode xlink:href=\"#{na}\"/><utility:endNode xlink:href=\"#{nb}\"/><utility:realization><gml:LineString srsDimension=\"3\"><gml:posList>"
        );
        pos_list(&mut out, c.line.iter().copied());
        out.push_str("</gml:posList></gml:LineString></utility:realization></utility:InteriorFeatureLink></utility:interiorFeatureLink>\n");
        let _ = writeln!(
            out,
            "{ind}  </utility:FeatureGraph>\n{ind}</utility:featureGraph>"
        );
        let _ = write!(
            out,
            "{ind}<utility:lod0Curve><gml:LineString srsDimension=\"3\"><gml:posList>"
        );
        pos_list(&mut out, c.line.iter().copied());
        out.push_str("</gml:posList></gml:LineString></utility:lod0Curve>\n");
        let _ = writeln!(
            out,
            "{ind}<utility:crossSection uom=\"m2\">{}</utility:crossSection>",
            num(std::f64::consts::PI * ca.radius * ca.radius)
        );
        out.push_str("        </utility:Cable>\n      </utility:networkFeature>\n");

        out
    }).collect();
    for c in &chunks {
        out.push_str(c);
    }

    // the network graph
    let ng = ids.get("NG", "wellbim");
    let _ = writeln!(
        out,
        "      <utility:networkGraph>\n        <utility:NetworkGraph gml:id=\"{ng}\">"
    );
    for w in &prep.wells {
        let fg = ids.get("FG_W", &w.asset.id);
        let _ = writeln!(out, "          <utility:featureGraph xlink:href=\"#{fg}\"/>");
    }
    for c in &prep.cables {
        let fg = ids.get("FG_C", &c.asset.id);
        let _ = writeln!(out, "          <utility:featureGraph xlink:href=\"#{fg}\"/>");
    }
    let link = |out: &mut String, id: &str, a: &str, b: &str| {
        let _ = writeln!(
            out,
            "          <utility:interFeatureLink><utility:InterFeatureLink gml:id=\"{id}\"><utility:startNode xlink:href=\"#{a}\"/><utility:endNode xlink:href=\"#{b}\"/><utility:type>connects</utility:type></utility:InterFeatureLink></utility:interFeatureLink>"
        );
    };
    for p in &prep.ports {
        if let Some(ci) = p.cable {
            let c = &prep.cables[ci];
            let end = if nearest_end(&c.line, p.asset.position) == 0 {
                ids.get("N_CA", &c.asset.id)
            } else {
                ids.get("N_CB", &c.asset.id)
            };
            let pid = ids.get("N_P", &p.asset.id);
            let xid = ids.get("XP", &p.asset.id);
            link(&mut out, &xid, &end, &pid);
        }
    }
    for l in &prep.links {
        let a = ids.get("N_P", &prep.ports[l.a].asset.id);
        let b = ids.get("N_P", &prep.ports[l.b].asset.id);
        let xid = ids.get("XL", &l.asset.id);
        link(&mut out, &xid, &a, &b);
    }
    out.push_str("        </utility:NetworkGraph>\n      </utility:networkGraph>\n");
    out.push_str("    </utility:Network>\n  </core:cityObjectMember>\n</core:CityModel>\n");
    out
}
