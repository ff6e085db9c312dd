"""2D-IIDM (and the package's other models) in any SUMO scenario: the plugin.

- `assign`: which vTypes a model drives, with which parameters and share (vType params,
  `--vtype`, vTypeDistributions);
- `controller`: `Plugin`, the step listener that drives them in a user's own loop, one
  step top to bottom; it calls
  - `membership` (who is controlled) and `vehicles` (their state, one record of arrays),
  - `sense` (what SUMO tells us each step: speeds, lanes, leaders) and `ahead` (what lies
    ahead on a route: lights, stops, lane ends, junctions with foes, lower limits),
  - `constraints` (virtual leaders, limits ahead, the braking cap, speed modes),
    `zones` (rubbernecking), `merging` (yielding to mergers),
  - `accounting` (what summary.json counts);
- `options`: how the plugin drives (one record for `Plugin`, `run` and both commands);
- `sumocfg`: a user's .sumocfg read, checked and resolved for the command; `run` and
  `command`: `sumo-iidm sumo -c USER.sumocfg ... --out DIR`; `examples`: the bundled ones;
  `points`: the on-ramp sweep's runs.
"""

from .assign import MODEL_KEY, PREFIX
from .controller import DEFAULT_LOOKAHEAD, Plugin, Rubberneck
from .options import Options

__all__ = ["DEFAULT_LOOKAHEAD", "MODEL_KEY", "PREFIX", "Options", "Plugin", "Rubberneck"]
