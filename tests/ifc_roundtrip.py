#!/usr/bin/env python3
"""Read a wellbim IFC back with IfcOpenShell and compare it with what was exported.

usage: ifc_roundtrip.py FILE.ifc EXPECTED.json

EXPECTED.json (written by tests/export_roundtrip.rs from the AssetSet):
  {"epsg": 4547,
   "wells":  {id: {"volume": m3, "bbox_min": [E, N, H], "bbox_max": [E, N, H]}},
   "cables": {id: {"radius": r}},
   "ports":  {id: host well id},
   "links":  [[port_a, port_b], ...],
   "runs":   {id: [member ids...]}}
Checks: the same wells, cables, ports (each nested under its well), links and runs; every chamber
body builds with a closed mesh whose volume is within 1 % of the solid's; chamber bounding boxes
put back on the map through IfcMapConversion match the footprint within 1 cm.
Prints a JSON report; exit 0 when everything matches, 1 otherwise.
"""
import json
import sys

import numpy as np
import ifcopenshell
import ifcopenshell.geom


def mesh_volume(shape):
    v = np.asarray(shape.geometry.verts, dtype=float).reshape(-1, 3)
    f = np.asarray(shape.geometry.faces, dtype=int).reshape(-1, 3)
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0), v


def main():
    path, exp_path = sys.argv[1], sys.argv[2]
    exp = json.load(open(exp_path))
    f = ifcopenshell.open(path)
    problems = []
    report = {"file": path, "schema": f.schema}

    def same(kind, got, want):
        got, want = set(got), set(want)
        if got != want:
            problems.append(f"{kind}: missing {sorted(want - got)}, unexpected {sorted(got - want)}")
        report[kind] = len(got)

    wells = {e.Name: e for e in f.by_type("IfcDistributionChamberElement")}
    cables = {e.Name: e for e in f.by_type("IfcCableSegment")}
    ports = {e.Name: e for e in f.by_type("IfcDistributionPort")}
    same("wells", wells, exp["wells"])
    same("cables", cables, exp["cables"])
    same("ports", ports, exp["ports"])

    for name, host in exp["ports"].items():
        p = ports.get(name)
        if p is None:
            continue
        hosts = [r.RelatingObject.Name for r in p.Nests]
        if hosts != [host]:
            problems.append(f"port {name}: nested under {hosts}, expected [{host}]")

    links = {(r.RelatingPort.Name, r.RelatedPort.Name) for r in f.by_type("IfcRelConnectsPorts")}
    same("links", [f"{a}->{b}" for a, b in links], [f"{a}->{b}" for a, b in exp["links"]])

    runs = {}
    for g in f.by_type("IfcDistributionSystem"):
        members = set()
        for rel in g.IsGroupedBy:
            members |= {o.Name for o in rel.RelatedObjects}
        runs[g.Name] = members
    same("runs", runs, exp["runs"])
    for name, members in exp["runs"].items():
        if name in runs and runs[name] != set(members):
            problems.append(f"run {name}: members {sorted(runs[name])} != {sorted(members)}")

    for name, c in cables.items():
        want = exp["cables"].get(name)
        if want is None:
            continue
        items = [i for r in c.Representation.Representations if r.RepresentationIdentifier == "Body" for i in r.Items]
        radii = [i.Radius for i in items if i.is_a("IfcSweptDiskSolid")]
        if not radii or abs(radii[0] - want["radius"]) > 1e-6:
            problems.append(f"cable {name}: swept disk radius {radii} != {want['radius']}")

    # georeferencing: local (x, y, z) -> map (E, N, H)
    mc = f.by_type("IfcMapConversion")[0]
    if mc.TargetCRS.Name != f"EPSG:{exp['epsg']}":
        problems.append(f"CRS {mc.TargetCRS.Name} != EPSG:{exp['epsg']}")
    a, o = mc.XAxisAbscissa or 1.0, mc.XAxisOrdinate or 0.0
    s = mc.Scale or 1.0
    n = (a * a + o * o) ** 0.5
    cos, sin = a / n, o / n

    def to_map(p):
        x, y, z = p[:, 0], p[:, 1], p[:, 2]
        return np.stack([mc.Eastings + s * (cos * x - sin * y),
                         mc.Northings + s * (sin * x + cos * y),
                         mc.OrthogonalHeight + s * z], axis=1)

    st = ifcopenshell.geom.settings()
    st.set("use-world-coords", True)
    vols = {}
    worst = 0.0
    for name, w in wells.items():
        want = exp["wells"].get(name)
        if want is None:
            continue
        try:
            sh = ifcopenshell.geom.create_shape(st, w)
        except Exception as ex:
            problems.append(f"well {name}: geometry failed: {ex}")
            continue
        vol, v = mesh_volume(sh)
        rel = abs(vol - want["volume"]) / want["volume"]
        worst = max(worst, rel)
        vols[name] = [round(vol, 5), want["volume"], round(rel * 100, 4)]
        if rel > 0.01:
            problems.append(f"well {name}: IFC volume {vol:.5f} vs solid {want['volume']:.5f} ({rel*100:.2f} %)")
        m = to_map(v)
        lo, hi = m.min(0), m.max(0)
        if np.abs(lo - np.array(want["bbox_min"])).max() > 0.01 or np.abs(hi - np.array(want["bbox_max"])).max() > 0.01:
            problems.append(f"well {name}: map bbox {lo.round(3).tolist()}..{hi.round(3).tolist()} != "
                            f"{want['bbox_min']}..{want['bbox_max']}")
    report["volumes"] = vols
    report["worst_volume_error_percent"] = round(worst * 100, 4)
    report["problems"] = problems
    print(json.dumps(report, indent=1))
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
