"""How the plugin drives its vehicles: one record of its options, checked once.

`Plugin(**options)`, `run.run(req, options=...)`, `sumo-iidm sumo` and `compare -c` all pass
an `Options`; the command-line flags of the SUMO settings that both commands offer
(`--plan-decel`, `--min-gap`, `--jm-advance`) are registered here too, so that each has one
help text.
"""

import math
from dataclasses import dataclass, fields

from ..errors import InputError
from .constraints import RIGHT_OF_WAY
from .vtype_settings import JM_ADVANCE, MIN_GAP, PLAN_DECEL

DEFAULT_LOOKAHEAD = 500.0  # m; see README: beyond it the leader's pull is below 1 % of a_max

PLAN_DECEL_HELP = (
    "the decel SUMO plans the controlled vehicles' stops for junctions and "
    "lights, and checks their insertion, with: their vType's own (vtype, the "
    "default) or the model's b (b, as --match-params gives SUMO's models)"
)
MIN_GAP_HELP = (
    "SUMO's minGap of the controlled vehicles: d0 / 2 (half, the default) or d0 "
    "(d0: SUMO then finds the room beyond a junction that a queue standing d0 "
    "apart has; collisions are counted at contact, collision.mingap-factor 0, "
    "unless the config sets the factor)"
)
JM_ADVANCE_HELP = (
    "SUMO's jmAdvance of the controlled vehicles: 0 (the default: one that must let a "
    "crossing or merging junction foe pass waits at the stop line) or vtype (their vType's "
    "own; SUMO's default lets them advance to the crossing point behind the foe). A vType "
    "that sets jmAdvance in its files keeps it"
)


def check_choice(value: str, allowed, name: str) -> None:
    """InputError naming `name` (the option or argument) unless `value` is in `allowed`."""
    if value not in allowed:
        raise InputError(f"{name} must be one of {', '.join(allowed)} (got {value!r})")


@dataclass(frozen=True)
class Options:
    """The plugin's options of a run.

    rubberneck: `Rubberneck` zones (zones.py).
    lookahead: m; a vehicle without a leader (or light, stop, lane end) this close drives free.
    cooperate: controlled vehicles yield to vehicles merging from an ending lane.
    right_of_way: where SUMO's safe speed caps the model's: "junctions" (near links with
        foes, the default), "everywhere" (SAFE mode always), "none" (FREE mode always: the
        model ignores right of way, lights and foes; for comparison only).
    plan_decel: the decel SUMO plans the controlled vehicles' stops for junctions and lights
        with, and checks their insertion with: "vtype" (their vType's own, the default) or
        "b" (the model's b; vtype_settings.PLAN_DECEL).
    min_gap: SUMO's minGap of the controlled vehicles: "half" (d0 / 2, the default) or "d0"
        (for a simulation that counts collisions at contact, `collision.mingap-factor 0`;
        vtype_settings.MIN_GAP says why).
    jm_advance: SUMO's jmAdvance of the controlled vehicles' types: "0" (they wait at the
        stop line for junction foes, the default) or "vtype" (their vType's own;
        vtype_settings.JM_ADVANCE says why).
    """

    rubberneck: tuple = ()
    lookahead: float = DEFAULT_LOOKAHEAD
    cooperate: bool = True
    right_of_way: str = "junctions"
    plan_decel: str = "vtype"
    min_gap: str = "half"
    jm_advance: str = "0"

    def __post_init__(self):
        if not (self.lookahead > 0 and math.isfinite(self.lookahead)):
            raise InputError(
                f"lookahead must be a positive number of metres (got {self.lookahead})"
            )
        check_choice(self.right_of_way, RIGHT_OF_WAY, "right_of_way")
        check_choice(self.plan_decel, PLAN_DECEL, "plan_decel")
        check_choice(self.min_gap, MIN_GAP, "min_gap")
        check_choice(self.jm_advance, JM_ADVANCE, "jm_advance")
        # a list of zones is as good as a tuple; the record stays hashable and immutable
        object.__setattr__(self, "rubberneck", tuple(self.rubberneck))
        object.__setattr__(self, "lookahead", float(self.lookahead))
        object.__setattr__(self, "cooperate", bool(self.cooperate))

    def keywords(self) -> dict:
        """The options as Plugin's keywords (the zones stay Rubberneck records)."""
        return {f.name: getattr(self, f.name) for f in fields(self)}

    def differs(self) -> list[str]:
        """The options not at their defaults, by name."""
        return [f.name for f in fields(self) if getattr(self, f.name) != getattr(DEFAULTS, f.name)]


DEFAULTS = Options()


def add_sumo_settings(p, compare: bool = False) -> None:
    """Register --plan-decel, --min-gap and --jm-advance on parser `p` (of `sumo`, or of
    `compare`, where they go with -c)."""
    ours = "with -c, for the plugin's models" if compare else ""
    p.add_argument("--plan-decel", choices=PLAN_DECEL, default=Options.plan_decel,
                   help=(ours and ours + ": ") + PLAN_DECEL_HELP)  # fmt: skip
    p.add_argument("--min-gap", choices=tuple(MIN_GAP), default=Options.min_gap,
                   help=(ours and ours + " (and with d0 every model's runs count collisions "
                         "at contact): ") + MIN_GAP_HELP)  # fmt: skip
    p.add_argument("--jm-advance", choices=JM_ADVANCE, default=Options.jm_advance,
                   help=(ours and ours + ": ") + JM_ADVANCE_HELP)  # fmt: skip


def settings_from_args(args) -> "Options":
    """The Options that --plan-decel, --min-gap and --jm-advance name (the others at their
    defaults)."""
    return Options(plan_decel=args.plan_decel, min_gap=args.min_gap, jm_advance=args.jm_advance)
