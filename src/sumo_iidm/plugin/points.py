"""Sweep points of the bundled on-ramp, driven through the plugin: one model, the two
inflows, a seed and a duration per point (`sweep.Sweep` with backend "plugin").

A point's keys: `flow.main` and `flow.ramp` (veh/h), `run.duration_s` (s). The model is
the sweep's: a package model (2D-IIDM, ...) drives the vType through the plugin, with the
bundled vType's SUMO attributes for insertion and lane changes; SUMO's own models
(`sumo-krauss`, ...) get the vType `sumo.files.sumo_vtype` maps from the 2D-IIDM
parameters, and run through the same path with nothing for the plugin to drive. Same
network, routes, flows, detectors and SUMO options for every model.

Files of a point (DIR = the sweep's runs/<id>/):
- DIR/scenario/: the run's `onramp.sumocfg`, `onramp.rou.xml` (the bundled routes, the
  model's vType, the flows at the point's rates from 0 s to the end, arriving `RUNOFF_M`
  past the window; a zero rate has no flow) and `onramp.add.xml` (E1 loops on both main lanes, 1-minute periods, every 250 m
  from 250 m to 2500 m upstream of the merge);
- the plugin run's own outputs (`summary.json`, `run.sumocfg`, `sumo.log`, ...), SUMO's
  E1 output in DIR/outputs/loops.xml;
- DIR/field.npz: the main road's space-time speed field (30 s x 100 m), binned from SUMO's
  fcd output (Parquet, every 1 s: lane, lane position, speed), which is deleted once binned
  (6-7 MB a run) unless `keep_fcd`;
- `summary.json` gains `classification` (the open-road classifier on that field, the merge
  as the bottleneck; `scatter` of the congested loop data upstream of the merge) and
  `n_vehicles` (vehicles SUMO inserted).

The field's window is the road's start (2.97 km upstream of the merge: all the bundled
network has) to 2 km beyond the merge, the downstream extent of Fig. 5's window.
"""

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import io
from ..analysis.classify import (
    JAM,
    Thresholds,
    classify_cells,
    classify_field,
    open_road_thresholds,
)
from ..analysis.fcd_field import Grid, field_from_fcd, first_seen
from ..analysis.field import Field
from ..analysis.mainroad import MainRoad, cross_sections, main_road, upstream_scatter
from ..bundled import path as bundled_path
from ..errors import InputError, RunError
from ..models import MODELS, SUMO_MODELS, parameters
from ..record.detector_table import read_e1
from ..run import write_json
from ..scenario.config import parse_assignment
from ..sumo.files import sumo_vtype
from . import examples

NAME = "onramp"  # the one bundled scenario a plugin sweep runs
ROUTE = ("up", "merge", "down")  # the main road's route
FLOWS = ("main", "ramp")
DEFAULTS = {"flow.main": 3000.0, "flow.ramp": 500.0, "run.duration_s": 1800.0}
FCD_PERIOD_S = 1.0  # a cell of 30 s holds 30 samples of each vehicle in it
T_BIN_S, X_BIN_M = 30.0, 100.0  # the classifier's cells, as on the open road
DOWNSTREAM_M = 2000.0
# Vehicles arrive this far past the window's end: the 600-700 m of road beyond it would only
# cost time (nothing there reaches back into the window in free flow)
RUNOFF_M = 300.0
LOOP_SPACING_M, N_LOOPS = 250.0, 10
SETTLE_S = 300.0  # the delivered flows are counted after the empty road has filled
MODEL_NAMES = (*MODELS, *SUMO_MODELS)


@dataclass(frozen=True)
class Point:
    model: str
    main_veh_h: float
    ramp_veh_h: float
    duration_s: float
    seed: int


def point_of(sweep, point: dict) -> Point:
    """The point's values over the sweep's overrides over DEFAULTS; InputError if bad."""
    if sweep.scenario != NAME:
        raise InputError(f"a plugin sweep runs the bundled {NAME!r}, not {sweep.scenario!r}")
    if sweep.model not in MODEL_NAMES:
        raise InputError(
            f"a plugin sweep needs a model, one of {', '.join(MODEL_NAMES)} (got {sweep.model!r})"
        )
    values = dict(DEFAULTS)
    for item in sweep.overrides:
        key, value = parse_assignment(item)
        values[key] = value
    values.update(point["values"])
    unknown = set(values) - set(DEFAULTS)
    if unknown:
        raise InputError(f"a plugin sweep varies only {sorted(DEFAULTS)}, not {sorted(unknown)}")
    for key, value in values.items():
        ok = isinstance(value, (int, float)) and not isinstance(value, bool)
        if (
            not ok
            or not np.isfinite(value)
            or value < 0
            or (key == "run.duration_s" and value == 0)
        ):
            raise InputError(f"{key} must be a non-negative number of veh/h or s (got {value!r})")
    return Point(
        sweep.model,
        float(values["flow.main"]),
        float(values["flow.ramp"]),
        float(values["run.duration_s"]),
        int(point["seed"]),
    )


def bundled_file(suffix: str) -> Path:
    return bundled_path("scenarios") / "sumo" / f"{NAME}.{suffix}"


def road() -> MainRoad:
    return main_road(examples.net_path(NAME), list(ROUTE))


def routes_xml(p: Point, r: MainRoad) -> ET.Element:
    """The bundled routes with the model's vType and the point's flows."""
    root = ET.parse(bundled_file("rou.xml")).getroot()
    (vt,) = root.findall("vType")
    if p.model in SUMO_MODELS:
        root.remove(vt)
        vtype = sumo_vtype(p.model, parameters(p.model))
        elem = vtype.element(ET.Element("routes"))
        root.insert(0, elem)
        type_id = vtype.id
    else:
        for param in vt.findall("param"):
            if param.get("key") == "sumo-iidm.model":
                param.set("value", p.model)
        type_id = vt.get("id")
    rates = {"main": p.main_veh_h, "ramp": p.ramp_veh_h}
    last = min(off for lane, off in r.offset_m.items() if lane.rsplit("_", 1)[0] == r.edges[-1])
    arrival = r.merge_m + DOWNSTREAM_M + RUNOFF_M - last
    for flow in root.findall("flow"):
        rate = rates[flow.get("id")]
        if rate == 0:
            root.remove(flow)
            continue
        flow.set("type", type_id)
        flow.set("begin", "0")
        flow.set("end", repr(p.duration_s))
        flow.set("vehsPerHour", repr(rate))
        flow.set("arrivalPos", f"{arrival:.2f}")
    return root


def loops_xml(r: MainRoad) -> ET.Element:
    """E1 loops on every main lane of the first edge, `loop_<x>_<lane index>`."""
    root = ET.Element("additional")
    first = [lane for lane in r.offset_m if lane.rsplit("_", 1)[0] == r.edges[0]]
    for k in range(1, N_LOOPS + 1):
        x = r.merge_m - k * LOOP_SPACING_M
        for lane in sorted(first):
            ET.SubElement(root, "inductionLoop", id=f"loop_{x:.2f}_{lane.rsplit('_', 1)[1]}",
                          lane=lane, pos=f"{x - r.offset_m[lane]:.2f}", period="60",
                          file="loops.xml")  # fmt: skip
    return root


def config_xml(p: Point) -> ET.Element:
    """The bundled configuration with this point's files, the end time and the fcd."""
    root = ET.parse(bundled_file("sumocfg")).getroot()
    values = {
        "net-file": str(examples.net_path(NAME)),
        "route-files": f"{NAME}.rou.xml",
        "additional-files": f"{NAME}.add.xml",
        "end": repr(p.duration_s),
    }
    for e in root.iter():
        if e.tag in values:
            e.set("value", values[e.tag])
    output = root.find("output")
    for e in list(output):  # trip and collision files: the plugin's summary counts both
        output.remove(e)
    for key, value in (
        ("fcd-output", "fcd.parquet"),
        ("fcd-output.attributes", "lane,pos,speed"),
        ("device.fcd.period", repr(FCD_PERIOD_S)),
    ):
        ET.SubElement(output, key, value=value)
    return root


def write_inputs(p: Point, r: MainRoad, where: Path) -> Path:
    """DIR/scenario/: the run's configuration, routes and loops; returns the .sumocfg."""
    where.mkdir(parents=True, exist_ok=True)
    for name, root in (
        (f"{NAME}.rou.xml", routes_xml(p, r)),
        (f"{NAME}.add.xml", loops_xml(r)),
        (f"{NAME}.sumocfg", config_xml(p)),
    ):
        io.atomic_write(where / name, io.xml_text(root))
    return where / f"{NAME}.sumocfg"


def grid(r: MainRoad, duration_s: float) -> Grid:
    return Grid.regular((0.0, duration_s), T_BIN_S, (0.0, r.merge_m + DOWNSTREAM_M), X_BIN_M)


def classification(f: Field, r: MainRoad, loops, thresholds: Thresholds | None = None) -> dict:
    """The open-road label of the main road's field with the merge as the bottleneck, and
    the scatter of the congested loop data upstream of the merge."""
    th = thresholds or Thresholds()
    out = classify_field(f, "open_road", bottleneck_m=r.merge_m, thresholds=th)
    # the cells as the classifier labelled them: the wide moving jams' mask
    cc = classify_cells(f, periodic=False, thresholds=open_road_thresholds(f, th)[0])
    v_free = out["thresholds"]["v_free_kmh"]
    out["scatter"] = upstream_scatter(cc.labels == JAM, f, loops, r.merge_m, v_free)
    return out


def delivered(fcd: Path, r: MainRoad, p: Point) -> dict:
    """Per flow, the vehicles that reached the main road's last edge from SETTLE_S on, in
    veh/h, and that as a share of the flow's demand: a ramp whose vehicles can not merge
    delivers less than it is given (SUMO holds the rest on the ramp and at insertion)."""
    last = [lane for lane in r.offset_m if lane.rsplit("_", 1)[0] == r.edges[-1]]
    hours = (p.duration_s - SETTLE_S) / 3600.0
    seen = first_seen(fcd, last)
    demand = {"main": p.main_veh_h, "ramp": p.ramp_veh_h}
    out = {}
    for flow, rate in demand.items():
        n = sum(1 for vid, t in seen.items() if vid.rsplit(".", 1)[0] == flow and t >= SETTLE_S)
        q = n / hours if hours > 0 else None
        share = q / rate if q is not None and rate > 0 else None
        out[flow] = {"demand_veh_h": rate, "delivered_veh_h": q, "share": share}
    return out


def save_field(path: Path, f: Field) -> None:
    with io.atomic_path(path) as tmp:
        np.savez_compressed(tmp, t_edges=f.t_edges, x_edges=f.x_edges, speed_kmh=f.speed_kmh,
                            count=f.count)  # fmt: skip


def load_field(path: Path) -> Field:
    with np.load(path) as d:
        return Field(d["t_edges"], d["x_edges"], d["speed_kmh"], d["count"])


def run(p: Point, out: Path, keep_fcd: bool = False) -> dict:
    """Run point `p` into `out` through the plugin; return its summary (also written)."""
    from . import sumocfg
    from .run import run as plugin_run

    out = Path(out)
    r = road()
    io.remove(out / "field.npz")
    cfg = write_inputs(p, r, out / "scenario")
    req = sumocfg.Request(str(cfg), out, seed=p.seed, end=p.duration_s, redirect=True,
                          require_model=p.model not in SUMO_MODELS)  # fmt: skip
    summary = plugin_run(req)
    stats = summary.get("sumo_statistics") or {}
    summary["point"] = vars(p)
    summary["n_vehicles"] = stats.get("vehicles_inserted")
    fcd = out / "outputs" / "fcd.parquet"
    try:
        f = field_from_fcd(fcd, r.offset_m, grid(r, p.duration_s))
        loops = cross_sections(read_e1(out / "outputs" / "loops.xml"))
        summary["classification"] = classification(f, r, loops)
        summary["flows"] = delivered(fcd, r, p)
    except (InputError, RunError) as err:
        summary.update(complete=False, status="failed", reason=str(err))
        write_json(out / "summary.json", summary)
        raise
    save_field(out / "field.npz", f)
    if not keep_fcd:
        io.remove(fcd)
    write_json(out / "summary.json", summary)
    return summary


def run_point(sweep, point: dict, out: Path) -> dict:
    """`sweep.run_point`'s run of one plugin point."""
    return run(point_of(sweep, point), out)
