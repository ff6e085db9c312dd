"""The SUMO input files of one run: vehicle types, routes, vehicles, detectors, run.sumocfg.

The controller starts SUMO from the very `run.sumocfg` it writes, so the file reproduces the
run's network, detectors, vehicle types and initial vehicles in plain `sumo` or `sumo-gui`
(`sumo-gui -c DIR/run.sumocfg`). Without the Python controller the vehicles of a 2D-IDM/2D-IIDM
run are then driven by the `controlled` type's own model (Krauss, sigma 0); SUMO-model runs
replay as they ran.

Layout: DIR/run.sumocfg, DIR/sumo/{network.net.xml, types.add.xml, vehicles.rou.xml,
detectors.add.xml, state.xml}; SUMO's E1 output goes to DIR/detectors/e1.xml.

The clock. SUMO inserts a vehicle at the end of a step (MSNet::simulationStep: movements,
then insertion, then the clock advances), so a run that inserted its vehicles itself would
hold them at their t = 0 state while SUMO's clock read dt: every E1 entry and leave time,
and the interval each passage is counted in, would run one step ahead of the fleet (the
intervals are anchored at --begin, which cannot be negative). Instead a separate `sumo`
inserts the vehicles from `vehicles.rou.xml` and saves its state (`insertion_args`), and
`run.sumocfg` loads that state with the offset that puts it at t = 0: SUMO's step k then
moves the vehicles from t = k dt to (k + 1) dt, exactly as the fleet steps.
"""

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import io
from ..units import to_ms
from . import nets

CONTROLLED = "controlled"  # the vType of vehicles driven by the Python controller
SUMO_CF = {
    "sumo-krauss": "Krauss",
    "sumo-idm": "IDM",
    "sumo-eidm": "EIDM",
    "sumo-bkerner": "BKerner",
}
EMERGENCY_DECEL = 9.0  # m/s^2, SUMO's passenger-car default: a physical braking limit
# Under speed mode 32 SUMO clips nothing, but keep the type's own limits out of reach anyway.
_UNBOUNDED = 1000.0


@dataclass(frozen=True)
class VType:
    """One SUMO vehicle type; `extra` holds model-specific attributes (sigma, delta, ...)."""

    id: str
    car_follow_model: str
    length: float
    min_gap: float
    max_speed: float
    accel: float
    decel: float
    emergency_decel: float
    tau: float
    extra: tuple[tuple[str, str], ...] = ()

    def element(self, parent: ET.Element) -> ET.Element:
        attrib = {
            "id": self.id,
            "carFollowModel": self.car_follow_model,
            "length": repr(self.length),
            "minGap": repr(self.min_gap),
            "maxSpeed": repr(self.max_speed),
            "accel": repr(self.accel),
            "decel": repr(self.decel),
            "emergencyDecel": repr(self.emergency_decel),
            # What other vehicles assume this one can brake (SUMO's default: decel).
            "apparentDecel": repr(self.decel),
            "tau": repr(self.tau),
            # speedDev > 0 would make each vehicle's speedFactor random.
            "speedFactor": "1",
            "speedDev": "0",
        }
        attrib.update(dict(self.extra))
        return ET.SubElement(parent, "vType", attrib=attrib)


def representative_tau(params) -> float:
    """The mean high-speed time gap of 2D-IIDM, T3 + T4/2 (1.65 s with the paper's values).

    SUMO's models take one fixed tau; free and synchronised flow, which the detectors see most,
    are governed by the high-speed gaps T3 + r*T4, r ~ U(0, 1), whose mean this is under the
    literal reading of eq. (5). It is kept under the range reading too (whose mean is
    (T3 + T4)/2 = 1.2 s), so that SUMO's comparison rows do not move with the reading;
    `sumo.tau_s` sets another.
    """
    return params.T3 + 0.5 * params.T4


def controlled_vtype(params) -> VType:
    """Vehicles driven by the controller: only length, minGap and maxSpeed matter to SUMO."""
    return VType(
        CONTROLLED,
        "Krauss",
        params.L_veh,
        params.d0,
        to_ms(params.v_max_kmh),
        _UNBOUNDED,
        _UNBOUNDED,
        _UNBOUNDED,
        1.0,
        (("sigma", "0"),),
    )


def sumo_vtype(model: str, params, sigma: float = 0.5, tau: float | None = None) -> VType:
    """SUMO's own model `model` parameterised from the scenario (see the README table)."""
    extra: list[tuple[str, str]] = []
    if model == "sumo-krauss":
        extra.append(("sigma", repr(float(sigma))))
    elif model in ("sumo-idm", "sumo-eidm"):
        extra.append(("delta", "4"))
        if model == "sumo-eidm":
            extra.append(("sigma", "0"))  # EIDM's own driver noise off: deterministic like IDM
    return VType(
        model,
        SUMO_CF[model],
        params.L_veh,
        params.d0,
        to_ms(params.v_max_kmh),
        params.a_max,
        params.b,
        max(EMERGENCY_DECEL, params.b),
        representative_tau(params) if tau is None else tau,
        tuple(extra),
    )


@dataclass(frozen=True)
class RunFiles:
    config: Path
    net: Path
    types: Path
    vehicles: Path
    detectors: Path
    detector_output: Path
    state: Path  # SUMO's state with every vehicle inserted (`insertion_args`)


def layout(out_dir: Path) -> RunFiles:
    out_dir = Path(out_dir)
    sumo = out_dir / "sumo"
    return RunFiles(
        out_dir / "run.sumocfg",
        sumo / "network.net.xml",
        sumo / "types.add.xml",
        sumo / "vehicles.rou.xml",
        sumo / "detectors.add.xml",
        out_dir / "detectors" / "e1.xml",
        sumo / "state.xml",
    )


def route_ids(road: nets.Road) -> list[str]:
    return [f"from_{e}" for e in road.edges]


def routes_xml(road: nets.Road, vtypes: list[VType], laps: int) -> str:
    """The vTypes, plus one route per start edge: round the ring `laps` more times, or to the end."""
    root = ET.Element("additional")
    for vt in vtypes:
        vt.element(root)
    n = len(road.edges)
    for k, rid in enumerate(route_ids(road)):
        if road.is_ring:
            edges = road.edges[k:] + road.edges[:k]
            ET.SubElement(root, "route", id=rid, edges=" ".join(edges), repeat=str(laps))
        else:
            ET.SubElement(root, "route", id=rid, edges=" ".join(road.edges[k:n]))
    return io.xml_text(root)


def vehicles_xml(road, ids, x, v, vtype: str, arrival_pos: float | None) -> str:
    """Every vehicle departs at time 0 at its exact lane position and speed (repr round-trips)."""
    root = ET.Element("routes")
    edge_index, lane_pos = road.locate(x)
    rids = route_ids(road)
    # Insert from the back, so that every vehicle is appended at the front of SUMO's lane list.
    for i in range(len(ids) - 1, -1, -1):
        attrib = {
            "id": str(int(ids[i])),
            "type": vtype,
            "route": rids[int(edge_index[i])],
            "depart": "0",
            "departLane": "0",
            "departPos": repr(float(lane_pos[i])),
            "departSpeed": repr(float(v[i])),
        }
        if arrival_pos is not None:
            attrib["arrivalPos"] = repr(arrival_pos)
        ET.SubElement(root, "vehicle", attrib=attrib)
    return io.xml_text(root)


def _options(dt: float, seed: int) -> dict[str, str]:
    """SUMO options shared by the run and the insertion run, in SUMO's option names."""
    return {
        "step-length": repr(float(dt)),
        "step-method.ballistic": "true",
        "time-to-teleport": "-1",
        "collision.action": "warn",
        "collision.mingap-factor": "0",
        # The scenario's initial states may be tighter than SUMO's insertion rules allow.
        "insertion-checks": "none",
        "max-depart-delay": "0",
        # SUMO's own --no-internal-links (not netconvert's): otherwise every vehicle runs the
        # junction-blocking check, which walks all vehicles on the lanes ahead of the next
        # junction, wherever it is: N_upstream x N_downstream work per step on the 700 km
        # road (100 ms -> 35 ms per step at 16k vehicles). Our nets have no internal lanes
        # and no conflicting links, so the check never changes a trajectory.
        "no-internal-links": "true",
        "seed": str(int(seed)),
        "no-step-log": "true",
        "duration-log.disable": "true",
    }


def insertion_args(files: RunFiles, dt: float, seed: int) -> list[str]:
    """`sumo` arguments that insert the vehicles and save SUMO's state with them at their
    departure state: inserted in the step at 0, saved at the start of the step at dt
    (before it moves anyone), with full double precision so that it reloads to the bit."""
    args = [
        "--net-file",
        str(files.net),
        "--additional-files",
        str(files.types),
        "--route-files",
        str(files.vehicles),
        "--begin",
        "0",
        "--end",
        repr(2.0 * dt),
        "--save-state.times",
        repr(float(dt)),
        "--save-state.files",
        str(files.state),
        "--save-state.precision",
        "17",
    ]
    for key, value in _options(dt, seed).items():
        args += [f"--{key}", value]
    return args


def config_xml(files: RunFiles, dt: float, seed: int, end: float, from_state: bool = True) -> str:
    """run.sumocfg; paths are relative to DIR so the directory can be moved.

    `from_state`: the vehicles come from the saved state (which holds their routes, types
    and exact positions and speeds), shifted back by the step that inserted them; else from
    `vehicles.rou.xml`, inserted by the first step (SUMO's clock then runs a step ahead).
    """
    base = files.config.parent

    def rel(p: Path) -> str:
        return str(p.relative_to(base))

    root = ET.Element("configuration")
    inp = ET.SubElement(root, "input")
    ET.SubElement(inp, "net-file", value=rel(files.net))
    ET.SubElement(inp, "additional-files", value=f"{rel(files.types)},{rel(files.detectors)}")
    if from_state:
        ET.SubElement(inp, "load-state", value=rel(files.state))
        ET.SubElement(inp, "load-state.offset", value=repr(float(dt)))
    else:
        ET.SubElement(inp, "route-files", value=rel(files.vehicles))
    time = ET.SubElement(root, "time")
    ET.SubElement(time, "begin", value="0")
    ET.SubElement(time, "end", value=repr(float(end)))
    proc = ET.SubElement(root, "processing")
    for key, value in _options(dt, seed).items():
        ET.SubElement(proc, key, value=value)
    return io.xml_text(root)


def write_run_files(
    out_dir: Path,
    road: nets.Road,
    vtypes: list[VType],
    vehicle_type: str,
    ids,
    x,
    v,
    det_pos,
    dt: float,
    seed: int,
    duration: float,
    arrival_pos: float | None,
    det_period: float = 60.0,
    from_state: bool = False,
) -> RunFiles:
    """The run's SUMO files. With `from_state` run.sumocfg loads `state.xml`, which
    `insertion_args` makes (the Controller's way: SUMO's clock is the fleet's); without, it
    inserts the vehicles itself in its first step, and ends one step later to make up."""
    files = layout(out_dir)
    files.net.parent.mkdir(parents=True, exist_ok=True)
    files.detector_output.parent.mkdir(parents=True, exist_ok=True)
    io.atomic_copy(road.net, files.net)
    # Enough laps for a vehicle at v_max for the whole run, plus one spare.
    laps = 1
    if road.is_ring:
        v_cap = max(max((vt.max_speed for vt in vtypes), default=0.0), float(np.max(v, initial=0)))
        laps = math.ceil(duration * v_cap / road.ring_length) + 2
    io.atomic_write(files.types, routes_xml(road, vtypes, laps))
    io.atomic_write(files.vehicles, vehicles_xml(road, ids, x, v, vehicle_type, arrival_pos))
    output = Path("..") / files.detector_output.relative_to(out_dir)
    io.atomic_write(files.detectors, nets.detectors_xml(road, det_pos, output, det_period))
    end = duration if from_state else duration + dt
    io.atomic_write(files.config, config_xml(files, dt, seed, end, from_state))
    return files
