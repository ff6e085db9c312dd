"""The controlled vehicles: membership and per-vehicle state as one record of arrays.

Every controlled vehicle has a slot; `Vehicles.state` holds one array per field of `FIELDS`,
and one list per name of `LISTS` (add a field there and it is grown, swapped on removal and
reset on entry with the others).
Removal moves the last vehicle into the freed slot, so slots are dense: [0, len) is the
fleet of this step, in no particular order.
"""

import numpy as np

# name -> (dtype, value a new vehicle gets unless `add` says otherwise)
FIELDS = {
    "group": (np.int64, 0),  # index into Vehicles.groups: the (model, parameters) batch
    "key": (np.uint64, 0),  # random-number key (rng.vehicle_key)
    "T": (np.float64, 0.0),  # the model's current time gap, s
    "rubbed": (np.uint8, 0),  # has rubbernecked in this pass through a zone
    "min_gap": (np.float64, 0.0),  # SUMO's minGap of the vehicle, m
    "length": (np.float64, 0.0),  # SUMO's length of the vehicle, m
    "d0": (np.float64, 0.0),  # the model's standstill gap, m
    "b": (np.float64, 0.0),  # the model's comfortable deceleration, m/s^2
    "decel": (np.float64, 0.0),  # vType decel, m/s^2
    "emergency": (np.float64, 0.0),  # vType emergencyDecel, m/s^2
    "sent": (np.float64, np.nan),  # the speed commanded last step (NaN: none yet)
    "v_seen": (np.float64, np.nan),  # the speed read last step (emergency brakings applied)
    "safe": (np.bool_, False),  # in speed mode SAFE (near a junction with foes)
    "v_hold": (np.float64, 0.0),  # m/s: the highest speed since it became SAFE
    # What lies ahead on the route, refreshed when the lane changes (ahead.py); positions
    # are lane positions on the current lane (they may exceed its length).
    "lane_end_at": (np.float64, np.inf),  # end of a lane the route must leave before
    "stop_at": (np.float64, np.inf),  # where the next stop ends
    "tls_at": (np.float64, np.inf),  # the next traffic light's stop line
    "tls": (np.int64, -1),  # its index in ahead.Lights (-1: none)
    "tls_link": (np.int64, -1),  # the vehicle's link index at that light
    "light_stop": (np.bool_, False),  # stopping for that light (it is a virtual leader)
    "was_virtual": (np.bool_, False),  # a lane end bound as a virtual leader last step
    "easing": (np.bool_, False),  # braking for it at constant deceleration (ease_standing)
    "conflict_at": (np.float64, np.inf),  # the stop line of the next link with foes
    "in_conflict": (np.bool_, False),  # on a junction's internal lane that has foes
    "lane_code": (np.int64, -1),  # the lane's number (sense.Sensor.code), read with it
    # the lanes a leader search from that lane passes (ahead.Path), read with it, as the
    # entries [path_lo, path_hi) of Vehicles.path_codes and path_starts; -1: unknown (SUMO's
    # getLeader searches); path_end as ahead.Path.end
    "path_lo": (np.int64, -1),
    "path_hi": (np.int64, -1),
    "path_end": (np.float64, np.inf),
    "limit_at": (np.float64, np.inf),  # start of the next lane with a lower speed limit
    "limit_lane": (np.int64, -1),  # that lane, as Ahead numbers its limit lanes
    "limit_brake": (np.bool_, False),  # braking for it (constraints.limits_ahead)
    "gap_seen": (np.float64, np.inf),  # the real leader's gap read last step, m
    "fresh": (np.bool_, False),  # its leader is new, and no braking beyond decel asked yet
    "speed_factor": (np.float64, 1.0),  # SUMO's speedFactor: lane limits count times this
    "allowed": (np.float64, np.nan),  # SUMO's allowed speed, read with the lane (sense.py)
    "v_cap": (np.float64, np.inf),  # min(the vehicle's maxSpeed, the model's v_max), m/s
    # Its vType as an index into Vehicles.vtypes when that vType carries the controlled
    # vehicles' SUMO settings (membership.Membership.group_of); -1: the vehicle carries them.
    "vtype": (np.int64, -1),
}


PATH_STORE = 4096  # entries the path store starts with

# Per-vehicle Python objects, one list each (name -> value a new vehicle gets). They are
# refreshed with the vehicle's lane, so a vehicle that comes back (after a stop) reads them
# again.
LISTS = {
    "lanes": "",  # the lane at the last refresh ("": none yet, read what lies ahead)
    "leaders": "",  # the leader read last step ("": none)
    "watched": None,  # the lanes its route ahead was read with (ahead.py)
    "routes": "",  # ... and the id of that route
}


class Vehicles:
    """Slots of controlled vehicles; `state[name][:len(self)]` is the current fleet, and
    each list of `LISTS` (e.g. `self.lanes`) has one entry a slot."""

    def __init__(self, capacity: int = 64):
        self.ids: list[str] = []
        self.slot: dict[str, int] = {}
        self.groups: list = []  # membership Groups, indexed by the `group` field
        self.vtypes: list[str] = []  # vType ids, indexed by the `vtype` field
        for name in LISTS:
            setattr(self, name, [])
        # Every vehicle's path, end to end (`set_path`), so that the sensor searches the
        # paths of all lane fronts in one compiled call (sense.first_on_path). A new path is
        # appended; the store is compacted to the current fleet's when it is full.
        self.path_codes = np.empty(PATH_STORE, dtype=np.int64)
        self.path_starts = np.empty(PATH_STORE)
        self._path_top = 0
        self.state = {
            name: np.full(capacity, default, dtype=dtype)
            for name, (dtype, default) in FIELDS.items()
        }

    def __len__(self) -> int:
        return len(self.ids)

    def __contains__(self, vid: str) -> bool:
        return vid in self.slot

    def __getitem__(self, name: str) -> np.ndarray:
        """The field `name` of the current fleet (a view: writes go to the slots)."""
        return self.state[name][: len(self.ids)]

    def _grow(self) -> None:
        for name, arr in self.state.items():
            dtype, default = FIELDS[name]
            new = np.full(2 * arr.shape[0], default, dtype=dtype)
            new[: arr.shape[0]] = arr
            self.state[name] = new

    def add(self, vid: str, **values) -> int:
        """A new slot for `vid`; fields not in `values` take their defaults."""
        n = len(self.ids)
        if n == self.state["key"].shape[0]:
            self._grow()
        for name, arr in self.state.items():
            arr[n] = values.pop(name, FIELDS[name][1])
        if values:
            raise KeyError(f"unknown vehicle fields: {', '.join(values)}")
        # A path is read with the lane, as the LISTS are (a parked row's may be compacted away)
        self.state["path_lo"][n] = self.state["path_hi"][n] = -1
        self.ids.append(vid)
        for name, default in LISTS.items():
            getattr(self, name).append(default)
        self.slot[vid] = n
        return n

    def set_path(self, i: int, path) -> None:
        """Store the path (ahead.Path, or None: unknown) of the vehicle in slot i."""
        lo, hi = self["path_lo"], self["path_hi"]
        if path is None:
            lo[i] = hi[i] = -1
            return
        k = len(path.codes)
        if self._path_top + k > self.path_codes.shape[0]:
            lo[i] = hi[i] = -1
            self._compact_paths(k)
        top = self._path_top
        self.path_codes[top : top + k] = path.codes
        self.path_starts[top : top + k] = path.starts
        lo[i], hi[i] = top, top + k
        self["path_end"][i] = path.end
        self._path_top = top + k

    def path_codes_of(self, i: int):
        """The lane numbers of slot i's path (None: unknown)."""
        lo, hi = self["path_lo"][i], self["path_hi"][i]
        return None if lo < 0 else self.path_codes[lo:hi]

    def _compact_paths(self, more: int) -> None:
        """Keep only the current fleet's paths, with room for twice them and `more`."""
        lo, hi = self["path_lo"], self["path_hi"]
        live = np.flatnonzero(lo >= 0)
        size = int((hi[live] - lo[live]).sum())
        codes = np.empty(max(PATH_STORE, 2 * (size + more)), dtype=np.int64)
        starts = np.empty(codes.shape[0])
        top = 0
        for i in live.tolist():
            k = hi[i] - lo[i]
            codes[top : top + k] = self.path_codes[lo[i] : hi[i]]
            starts[top : top + k] = self.path_starts[lo[i] : hi[i]]
            lo[i], hi[i] = top, top + k
            top += k
        self.path_codes, self.path_starts, self._path_top = codes, starts, top

    def row(self, vid: str) -> dict:
        """Every field of one vehicle (to park it while SUMO drives it, then `add(**row)`)."""
        i = self.slot[vid]
        return {name: arr[i] for name, arr in self.state.items()}

    def remove(self, vid: str) -> None:
        """Free `vid`'s slot by moving the last vehicle into it: O(1)."""
        i = self.slot.pop(vid)
        last = len(self.ids) - 1
        lists = [getattr(self, name) for name in LISTS]
        if i != last:
            moved = self.ids[last]
            self.ids[i] = moved
            self.slot[moved] = i
            for values in lists:
                values[i] = values[last]
            for arr in self.state.values():
                arr[i] = arr[last]
        self.ids.pop()
        for values in lists:
            values.pop()
