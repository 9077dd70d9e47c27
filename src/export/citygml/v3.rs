//! CityGML 3.0 without the ADE: wells as `con:OtherConstruction` (lod2 solid, lod0 point), cables
//! as `gen:GenericOccupiedSpace` (lod0 centreline), ports as `gen:GenericLogicalSpace` points
//! related to their well and cable, links as `connectedTo` relations between ports, runs as
//! `grp:CityObjectGroup`s.

use super::{envelope, esc, escaped, num, pos, pos_list, surface_members, xs_date, CityGmlOptions};
use crate::export::{Prepared, XmlIds};
use rayon::prelude::*;
use std::fmt::Write;

const HEADER: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<CityModel xmlns="http://www.opengis.net/citygml/3.0"
    xmlns:con="http://www.opengis.net/citygml/construction/3.0"
    xmlns:gen="http://www.opengis.net/citygml/generics/3.0"
    xmlns:grp="http://www.opengis.net/citygml/cityobjectgroup/3.0"
    xmlns:gml="http://www.opengis.net/gml/3.2"
    xmlns:xlink="http://www.w3.org/1999/xlink"
    xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
    xsi:schemaLocation="http://www.opengis.net/citygml/3.0 http://schemas.opengis.net/citygml/3.0/core.xsd http://www.opengis.net/citygml/construction/3.0 http://schemas.opengis.net/citygml/construction/3.0/construction.xsd http://www.opengis.net/citygml/generics/3.0 http://schemas.opengis.net/citygml/generics/3.0/generics.xsd http://www.opengis.net/citygml/cityobjectgroup/3.0 http://schemas.opengis.net/citygml/cityobjectgroup/3.0/cityObjectGroup.xsd">
"#;

const IND: &str = "      ";

fn attr_double(out: &mut String, name: &str, v: f64) {
    if v.is_finite() {
        let _ = writeln!(
            out,
            "{IND}<genericAttribute><gen:DoubleAttribute><gen:name>{}</gen:name><gen:value>{}</gen:value></gen:DoubleAttribute></genericAttribute>",
            escaped(name),
            num(v)
        );
    }
}

fn attr_measure(out: &mut String, name: &str, v: f64, uom: &str) {
    if v.is_finite() {
        let _ = writeln!(
            out,
            "{IND}<genericAttribute><gen:MeasureAttribute><gen:name>{}</gen:name><gen:value uom=\"{uom}\">{}</gen:value></gen:MeasureAttribute></genericAttribute>",
            escaped(name),
            num(v)
        );
    }
}

fn attr_string(out: &mut String, name: &str, v: &str) {
    let _ = writeln!(
        out,
        "{IND}<genericAttribute><gen:StringAttribute><gen:name>{}</gen:name><gen:value>{}</gen:value></gen:StringAttribute></genericAttribute>",
        escaped(name),
        escaped(v)
    );
}

fn relation(out: &mut String, kind: &str, target: &str) {
    let _ = writeln!(
        out,
        "{IND}<relatedTo><CityObjectRelation><relationType codeSpace=\"urn:wellbim:relation\">{kind}</relationType><relatedTo xlink:href=\"#{target}\"/></CityObjectRelation></relatedTo>"
    );
}

fn point(out: &mut String, id: &str, p: [f64; 3]) {
    let _ = write!(out, "<gml:Point gml:id=\"{id}\" srsDimension=\"3\"><gml:pos>");
    pos(out, p);
    out.push_str("</gml:pos></gml:Point>");
}

pub fn build(prep: &Prepared, opts: &CityGmlOptions) -> String {
    let ids = XmlIds;
    let mut out = String::with_capacity(8192 + prep.wells.len() * 12_000 + prep.cables.len() * 2000);
    out.push_str(HEADER);
    out.push_str("  <gml:name>");
    esc(&mut out, &opts.name);
    out.push_str("</gml:name>\n");
    envelope(&mut out, prep, true);

    let mut ports_of: Vec<Vec<usize>> = vec![Vec::new(); prep.wells.len()];
    let mut ports_of_cable: Vec<Vec<usize>> = vec![Vec::new(); prep.cables.len()];
    for (k, p) in prep.ports.iter().enumerate() {
        ports_of[p.well].push(k);
        if let Some(c) = p.cable {
            ports_of_cable[c].push(k);
        }
    }
    let chunks: Vec<String> = prep.wells.par_iter().enumerate().map(|(wi, w)| {
        let mut out = String::with_capacity(16 * 1024);
        let wa = w.asset;
        let id = ids.get("W", &wa.id);
        let _ = writeln!(
            out,
            "  <cityObjectMember>\n    <con:OtherConstruction gml:id=\"{id}\">"
        );
        let _ = writeln!(
            out,
            "{IND}<gml:description>{} cable well reconstructed from a laser scan</gml:description>",
            wa.kind
        );
        let _ = writeln!(out, "{IND}<gml:name>{}</gml:name>", escaped(&wa.id));
        if let Some(d) = xs_date(&wa.surveyed) {
            let _ = writeln!(out, "{IND}<creationDate>{d}T00:00:00Z</creationDate>");
        }
        let _ = writeln!(
            out,
            "{IND}<relativeToTerrain>entirelyBelowTerrain</relativeToTerrain>"
        );
        for &k in &ports_of[wi] {
            let pid = ids.get("P", &prep.ports[k].asset.id);
            relation(&mut out, "hasPort", &pid);
        }
        attr_string(&mut out, "kind", wa.kind.as_str());
        attr_measure(&mut out, "floorElevation", w.shape.floor, "m");
        attr_measure(&mut out, "ceilingElevation", w.shape.ceiling, "m");
        if let Some(t) = wa.wall_thickness {
            attr_measure(&mut out, "wallThickness", t, "m");
        }
        if let Some(n) = &wa.neck {
            attr_measure(&mut out, "neckRadius", n.radius, "m");
            attr_measure(&mut out, "neckTopElevation", n.top_elevation, "m");
        }
        attr_double(&mut out, "contourAlpha", wa.alpha);
        attr_string(&mut out, "sourceFile", &wa.source_file);
        attr_string(&mut out, "sourceSha256", &wa.source_sha256);
        attr_string(&mut out, "surveyed", &wa.surveyed);
        for (k, v) in &wa.quality {
            attr_double(&mut out, &format!("quality.{k}"), *v);
        }
        for (k, v) in &wa.attrs {
            attr_string(&mut out, &format!("attr.{k}"), v);
        }
        let _ = writeln!(out, "{IND}<volume><QualifiedVolume><volume uom=\"m3\">{}</volume><typeOfVolume>grossVolume</typeOfVolume></QualifiedVolume></volume>", num(w.volume));
        let _ = writeln!(out, "{IND}<area><QualifiedArea><area uom=\"m2\">{}</area><typeOfArea>grossArea</typeOfArea></QualifiedArea></area>", num(crate::model::polygon::signed_area(&w.shape.outline)));
        let c = crate::model::centroid(&w.solid.vertices[..w.shape.outline.len()]);
        let top = match (&wa.neck, &w.shape.neck) {
            (Some(n), Some(_)) => [n.center[0], n.center[1], n.top_elevation],
            _ => [c[0], c[1], w.shape.ceiling],
        };
        let _ = write!(out, "{IND}<lod0Point>");
        point(&mut out, &ids.get("W_lod0", &wa.id), top);
        out.push_str("</lod0Point>\n");
        let sid = ids.get("W_lod2", &wa.id);
        let _ = writeln!(out, "{IND}<lod2Solid>\n{IND}  <gml:Solid gml:id=\"{sid}\">\n{IND}   <gml:exterior>\n{IND}    <gml:Shell>");
        surface_members(&mut out, &w.solid, &format!("{IND}     "), Some(&sid));
        let _ = writeln!(
            out,
            "{IND}    </gml:Shell>\n{IND}   </gml:exterior>\n{IND}  </gml:Solid>\n{IND}</lod2Solid>"
        );
        let _ = writeln!(
            out,
            "{IND}<con:class codeSpace=\"urn:wellbim:class\">cableWell</con:class>"
        );
        let _ = writeln!(
            out,
            "{IND}<con:function codeSpace=\"urn:wellbim:function\">manhole</con:function>"
        );
        out.push_str("    </con:OtherConstruction>\n  </cityObjectMember>\n");

        out
    }).collect();
    for c in &chunks {
        out.push_str(c);
    }

    let chunks: Vec<String> = prep.cables.par_iter().enumerate().map(|(ci, c)| {
        let mut out = String::with_capacity(16 * 1024);
        let ca = c.asset;
        let id = ids.get("C", &ca.id);
        let _ = writeln!(
            out,
            "  <cityObjectMember>\n    <gen:GenericOccupiedSpace gml:id=\"{id}\">"
        );
        let _ = writeln!(
            out,
            "{IND}<gml:description>cable in well {}</gml:description>",
            escaped(&ca.well_id)
        );
        let _ = writeln!(out, "{IND}<gml:name>{}</gml:name>", escaped(&ca.id));
        let _ = writeln!(
            out,
            "{IND}<relativeToTerrain>entirelyBelowTerrain</relativeToTerrain>"
        );
        if let Some(wi) = prep.wells.iter().position(|w| w.asset.id == ca.well_id) {
            relation(&mut out, "inWell", &ids.get("W", &prep.wells[wi].asset.id));
        }
        for &k in &ports_of_cable[ci] {
            relation(&mut out, "passesPort", &ids.get("P", &prep.ports[k].asset.id));
        }
        attr_measure(&mut out, "diameter", 2.0 * ca.radius, "m");
        attr_measure(&mut out, "radius", ca.radius, "m");
        if ca.length.is_finite() {
            attr_measure(&mut out, "length", ca.length, "m");
        }
        if let Some(r) = c.run {
            attr_string(&mut out, "runId", &prep.runs[r].asset.id);
        }
        let mc = ids.get("C_lod0", &ca.id);
        let ax = ids.get("C_axis", &ca.id);
        let _ = write!(
            out,
            "{IND}<lod0MultiCurve><gml:MultiCurve gml:id=\"{mc}\"><gml:curveMember><gml:LineString gml:id=\"{ax}\" srsDimension=\"3\"><gml:posList>"
        );
        pos_list(&mut out, c.line.iter().copied());
        out.push_str("</gml:posList></gml:LineString></gml:curveMember></gml:MultiCurve></lod0MultiCurve>\n");
        let _ = writeln!(
            out,
            "{IND}<gen:class codeSpace=\"urn:wellbim:class\">cable</gen:class>"
        );
        out.push_str("    </gen:GenericOccupiedSpace>\n  </cityObjectMember>\n");

        out
    }).collect();
    for c in &chunks {
        out.push_str(c);
    }

    // links by port
    let mut links_of: Vec<Vec<(usize, usize)>> = vec![Vec::new(); prep.ports.len()];
    for (li, l) in prep.links.iter().enumerate() {
        links_of[l.a].push((li, l.b));
        links_of[l.b].push((li, l.a));
    }
    for (k, p) in prep.ports.iter().enumerate() {
        let pa = p.asset;
        let id = ids.get("P", &pa.id);
        let _ = writeln!(
            out,
            "  <cityObjectMember>\n    <gen:GenericLogicalSpace gml:id=\"{id}\">"
        );
        let _ = writeln!(
            out,
            "{IND}<gml:description>passage of cable {} through the wall of well {}</gml:description>",
            escaped(&pa.cable_id),
            escaped(&pa.well_id)
        );
        let _ = writeln!(out, "{IND}<gml:name>{}</gml:name>", escaped(&pa.id));
        relation(&mut out, "portOf", &ids.get("W", &prep.wells[p.well].asset.id));
        if let Some(c) = p.cable {
            relation(&mut out, "cable", &ids.get("C", &prep.cables[c].asset.id));
        }
        for &(li, other) in &links_of[k] {
            let l = prep.links[li].asset;
            let target = ids.get("P", &prep.ports[other].asset.id);
            let _ = writeln!(
                out,
                "{IND}<relatedTo><CityObjectRelation><genericAttribute><gen:StringAttribute><gen:name>linkId</gen:name><gen:value>{}</gen:value></gen:StringAttribute></genericAttribute><genericAttribute><gen:DoubleAttribute><gen:name>confidence</gen:name><gen:value>{}</gen:value></gen:DoubleAttribute></genericAttribute><genericAttribute><gen:StringAttribute><gen:name>origin</gen:name><gen:value>{}</gen:value></gen:StringAttribute></genericAttribute><relationType codeSpace=\"urn:wellbim:relation\">connectedTo</relationType><relatedTo xlink:href=\"#{target}\"/></CityObjectRelation></relatedTo>",
                escaped(&l.id),
                num(l.confidence),
                escaped(&l.origin)
            );
        }
        attr_measure(&mut out, "radius", pa.radius, "m");
        attr_string(
            &mut out,
            "direction",
            &format!(
                "{} {} {}",
                num(pa.direction[0]),
                num(pa.direction[1]),
                num(pa.direction[2])
            ),
        );
        let _ = write!(out, "{IND}<lod0Point>");
        point(&mut out, &ids.get("P_lod0", &pa.id), pa.position);
        out.push_str("</lod0Point>\n");
        let _ = writeln!(
            out,
            "{IND}<gen:class codeSpace=\"urn:wellbim:class\">cablePort</gen:class>"
        );
        out.push_str("    </gen:GenericLogicalSpace>\n  </cityObjectMember>\n");
    }

    for r in &prep.runs {
        let id = ids.get("RUN", &r.asset.id);
        let _ = writeln!(
            out,
            "  <cityObjectMember>\n    <grp:CityObjectGroup gml:id=\"{id}\">"
        );
        let _ = writeln!(out, "{IND}<gml:name>{}</gml:name>", escaped(&r.asset.id));
        let _ = writeln!(
            out,
            "{IND}<grp:class codeSpace=\"urn:wellbim:class\">cableRun</grp:class>"
        );
        for &w in &r.wells {
            let _ = writeln!(
                out,
                "{IND}<grp:groupMember><grp:Role><grp:role>well</grp:role><grp:groupMember xlink:href=\"#{}\"/></grp:Role></grp:groupMember>",
                ids.get("W", &prep.wells[w].asset.id)
            );
        }
        for &c in &r.cables {
            let _ = writeln!(
                out,
                "{IND}<grp:groupMember><grp:Role><grp:role>cable</grp:role><grp:groupMember xlink:href=\"#{}\"/></grp:Role></grp:groupMember>",
                ids.get("C", &prep.cables[c].asset.id)
            );
        }
        out.push_str("    </grp:CityObjectGroup>\n  </cityObjectMember>\n");
    }
    out.push_str("</CityModel>\n");
    out
}
