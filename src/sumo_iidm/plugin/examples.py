"""The bundled plugin examples: their networks (sumo_nets/) and scenarios (scenarios/sumo/).

| name | network | what it shows |
| --- | --- | --- |
| `motorway` | 5 km, two lanes, two edges | lane changes: cars and slower trucks, both 2D-IIDM |
| `onramp` | two-lane main road, a ramp and a 300 m acceleration lane | merging; E1 loops up- and downstream |
| `mixed` | the motorway | 30 % 2D-IIDM among Krauss cars (a vTypeDistribution) |

The networks are built by netconvert from plain-XML sources committed next to them
(`*.nod.xml`, `*.edg.xml`, and `onramp.con.xml` for the lane mapping at the merge); unlike
the bundled ring and road they keep SUMO's junction internal lanes, which the plugin's
leaders cross. `python tools/build_nets.py` rebuilds them.

A bundled scenario's `.sumocfg` points at its network by the relative path of a source
checkout (`../../sumo_nets/`), so plain `sumo -c scenarios/sumo/onramp.sumocfg` works there;
`sumo-iidm sumo -c onramp` passes the installed network explicitly, which also works from a
wheel.
"""

from pathlib import Path

from .. import io
from ..bundled import path as bundled_path
from ..sumo import nets, tools

NETS = {"motorway": ("nod", "edg"), "onramp": ("nod", "edg", "con")}
SCENARIOS = {"motorway": "motorway", "onramp": "onramp", "mixed": "motorway"}
_SOURCE_OPTION = {"nod": "--node-files", "edg": "--edge-files", "con": "--connection-files"}
# Plain netconvert; the geometry is what the sources say.
_OPTIONS = ("--no-turnarounds", "true", "--offset.disable-normalization", "true",
            "--no-warnings", "true")  # fmt: skip


def build_net(name: str, sources: Path, out: Path) -> Path:
    """netconvert `sources/NAME.*.xml` into `out/NAME.net.xml` (written atomically)."""
    args = [nets.netconvert_binary()]
    for kind in NETS[name]:
        args += [_SOURCE_OPTION[kind], str(Path(sources) / f"{name}.{kind}.xml")]
    net = Path(out) / f"{name}.net.xml"
    net.parent.mkdir(parents=True, exist_ok=True)
    with io.atomic_path(net) as tmp:
        tools.run([*args, "--output-file", str(tmp), *_OPTIONS], f"netconvert failed for {name}",
                  user_input=False)  # fmt: skip
    return net


def net_path(name: str) -> Path:
    return nets.bundled_dir() / f"{name}.net.xml"


def scenario_path(name: str) -> Path | None:
    """The bundled scenario's .sumocfg, or None if `name` is not one."""
    if name not in SCENARIOS:
        return None
    return bundled_path("scenarios") / "sumo" / f"{name}.sumocfg"


def motorway_sources(length_m: float, n_edges: int) -> tuple[str, str]:
    """Node and edge XML of a straight two-lane motorway of n_edges equal edges (benchmark)."""
    nodes = ["<nodes>"]
    edges = ["<edges>"]
    for k in range(n_edges + 1):
        x = length_m * k / n_edges
        nodes.append(f'    <node id="n{k}" x="{x:.2f}" y="0.00" type="priority"/>')
    for k in range(n_edges):
        edges.append(f'    <edge id="e{k}" from="n{k}" to="n{k + 1}" numLanes="2" speed="33.33"/>')
    return "\n".join([*nodes, "</nodes>", ""]), "\n".join([*edges, "</edges>", ""])


def build_motorway(out: Path, length_m: float, n_edges: int) -> Path:
    """A longer motorway for the benchmark, built into `out` as motorway.net.xml."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    nodes, edges = motorway_sources(length_m, n_edges)
    io.atomic_write(out / "motorway.nod.xml", nodes)
    io.atomic_write(out / "motorway.edg.xml", edges)
    return build_net("motorway", out, out)
