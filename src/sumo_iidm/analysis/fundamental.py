"""Fundamental diagrams of ring sweeps (Figs 1 and 3) and the critical densities.

Two measurements of each run, both over its second half (the state it settled to):

(a) global ring averages: density N/L, space-mean speed of all vehicles, flow q = rho v;
    these are the run's summary stats, one point per run.
(b) the virtual loops' 1-minute intervals, one point per loop and minute: flow q as
    counted, speed the harmonic mean of the passing vehicles' speeds (an estimate of the
    space-mean speed), density q / v. When vehicles cross a loop at a crawl (v_h below
    `CRAWL_KMH`) q / v is ill-conditioned and the density comes from the occupancy
    instead, occ * 1000 / L_veh veh/km. Minutes in which no vehicle crossed are left out
    (SUMO reports no speed for them). The loops are SUMO's own E1 loops where the run has
    them, else the virtual loops (`run_loops`).

The initial condition (`traffic.init`: homogeneous or megajam) is the branch.

Critical densities. A run is *jammed* when some vehicle stops in its second half
(min speed below `STOP_KMH`): in both models a wide moving jam stops vehicles, while free
and synchronized flow do not (2D-IIDM's synchronized flow runs near v_c = 50 km/h).
For each branch and density, P_jam is the share of seeds that are jammed. A critical
density is where P_jam first crosses 1/2, linearly interpolated between the two grid
densities that bracket the crossing; the bracket is reported with it.

- 2D-IDM: K_c on the homogeneous branch (below it free flow survives, above it F->J).
- 2D-IIDM: K_1 on the megajam branch (below it the megajam dissolves: only free flow) and
  K_2 on the homogeneous branch (above it synchronized flow breaks down into jams, S->J).

Metastability makes P_jam depend on the observation time and the ring length, so the
values belong to the sweep's duration and ring (stated in the report).
"""

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from ..io import save_figure
from ..units import to_kmh

STOP_KMH = 5.0
CRAWL_KMH = 5.0
DENSITY = "traffic.density_veh_km"
BRANCH = "traffic.init"


def global_points(table: pd.DataFrame) -> pd.DataFrame:
    """(a): one point per complete run: branch, density, flow, speed, jammed."""
    t = table[table["complete"].astype(bool)]
    branch = t[BRANCH] if BRANCH in t else pd.Series("homogeneous", index=t.index)
    return pd.DataFrame(
        {
            "branch": branch.to_numpy(),
            "density_veh_km": t["density_veh_km"].to_numpy(float),
            "flow_veh_h": t["flow_veh_h"].to_numpy(float),
            "speed_kmh": t["mean_speed_kmh"].to_numpy(float),
            "jammed": (t["min_speed_kmh"].to_numpy(float) < STOP_KMH),
            "seed": t["seed"].to_numpy(),
            "nominal_density": t[DENSITY].to_numpy(float),
        }
    )


def run_loops(run_dir: Path) -> pd.DataFrame:
    """A run's loop intervals: SUMO's own E1 loops where the run has them (SUMO's models
    have only those), else the virtual loops, so that every model is measured by one kind
    of loop (both count the same vehicles where both exist)."""
    from ..record.detector_table import read_e1

    run_dir = Path(run_dir)
    sumo_file = run_dir / "detectors" / "e1.xml"
    return read_e1(sumo_file if sumo_file.is_file() else run_dir / "detectors.xml")


def loop_points(iv: pd.DataFrame, L_veh: float = 5.0) -> pd.DataFrame:
    """(b) for a table of E1 intervals with vehicles: count, flow, speeds and density."""
    iv = iv[iv["nVehContrib"] > 0]
    q = iv["flow"].to_numpy(float)
    vh = iv["harmonicMeanSpeed"].to_numpy(float)
    v = to_kmh(vh)
    with np.errstate(divide="ignore", invalid="ignore"):
        k = np.where(v >= CRAWL_KMH, q / v, iv["occupancy"].to_numpy(float) * 10.0 / L_veh)
    return pd.DataFrame(
        {
            "count": iv["nVehContrib"].to_numpy(int),
            "flow_veh_h": q,
            "speed_kmh": v,
            "density_veh_km": k,
            "harmonic_ms": vh,
            "speed_ms": iv["speed"].to_numpy(float),
        },
        index=iv.index,
    )


def detector_points(sweep_dir: Path, table: pd.DataFrame, L_veh: float = 5.0) -> pd.DataFrame:
    """(b): one point per loop and detector interval in the second half of each run."""
    frames = []
    for row in table[table["complete"].astype(bool)].to_dict("records"):
        iv = run_loops(Path(sweep_dir) / "runs" / row["run_id"])
        half = 0.5 * float(iv["end"].max()) if len(iv) else 0.0
        p = loop_points(iv[iv["begin"] >= half - 1e-6], L_veh)
        if p.empty:
            continue
        frames.append(
            pd.DataFrame(
                {
                    "branch": row.get(BRANCH, "homogeneous"),
                    "density_veh_km": p["density_veh_km"].to_numpy(),
                    "flow_veh_h": p["flow_veh_h"].to_numpy(),
                    "speed_kmh": p["speed_kmh"].to_numpy(),
                    "nominal_density": float(row[DENSITY]),
                    "seed": row["seed"],
                }
            )
        )
    cols = ["branch", "density_veh_km", "flow_veh_h", "speed_kmh", "nominal_density", "seed"]
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame(columns=cols)


def jam_probability(points: pd.DataFrame, branch: str) -> pd.DataFrame:
    """Per nominal density of one branch: n runs and the share jammed."""
    p = points[points["branch"] == branch]
    g = p.groupby("nominal_density")["jammed"]
    return pd.DataFrame({"n": g.size(), "p_jam": g.mean()}).reset_index()


@dataclass
class Critical:
    name: str  # K_c, K_1, K_2
    value: float | None  # veh/km; None when P_jam never crosses 1/2 on the grid
    bracket: tuple[float, float] | None  # grid densities either side of the crossing
    branch: str
    method: str

    def text(self) -> str:
        if self.value is None:
            return f"{self.name}: not on the grid ({self.method})"
        lo, hi = self.bracket
        return f"{self.name} = {self.value:.1f} veh/km (between {lo:g} and {hi:g}; {self.method})"


def crossing(density: np.ndarray, p: np.ndarray, level: float = 0.5):
    """First upward crossing of `level` by p(density): (interpolated density, bracket)."""
    order = np.argsort(density)
    d, p = np.asarray(density, float)[order], np.asarray(p, float)[order]
    for i in range(len(d)):
        if p[i] >= level:
            if i == 0:
                return float(d[0]), (float(d[0]), float(d[0]))
            frac = (level - p[i - 1]) / (p[i] - p[i - 1])
            return float(d[i - 1] + frac * (d[i] - d[i - 1])), (float(d[i - 1]), float(d[i]))
    return None, None


def critical_density(points: pd.DataFrame, name: str, branch: str) -> Critical:
    jp = jam_probability(points, branch)
    value, bracket = crossing(jp["nominal_density"].to_numpy(), jp["p_jam"].to_numpy())
    method = (
        f"P(jammed) crosses 1/2 on the {branch} branch; jammed = a vehicle below "
        f"{STOP_KMH:g} km/h in the second half"
    )
    return Critical(name, value, bracket, branch, method)


def critical_densities(points: pd.DataFrame, model: str) -> list[Critical]:
    if model == "2d-idm":
        return [critical_density(points, "K_c", "homogeneous")]
    return [
        critical_density(points, "K_1", "megajam"),
        critical_density(points, "K_2", "homogeneous"),
    ]


_STYLE = {
    "homogeneous": {"color": "tab:blue", "marker": "o", "label": "from homogeneous"},
    "megajam": {"color": "tab:red", "marker": "^", "label": "from megajam"},
}


def plot(
    global_pts: pd.DataFrame,
    detector_pts: pd.DataFrame,
    out_png: Path,
    title: str,
    critical: list[Critical] = (),
    L_veh: float = 5.0,
) -> None:
    """2 x 2: flow- and speed-density, from (a) global averages and (b) 1-minute loop data."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(10, 7.5), constrained_layout=True)
    rows = (
        ("(a) global ring averages", global_pts, 18),
        ("(b) loop detectors, 1 min", detector_pts, 3),
    )
    for r, (name, pts, size) in enumerate(rows):
        for branch, sub in pts.groupby("branch"):
            st = _STYLE.get(branch, {"marker": "s", "label": branch})
            kw = dict(s=size, alpha=0.8 if size > 5 else 0.35, linewidths=0, **st)
            axes[r, 0].scatter(sub["density_veh_km"], sub["flow_veh_h"], **kw)
            axes[r, 1].scatter(sub["density_veh_km"], sub["speed_kmh"], **kw)
        axes[r, 0].set_ylabel("flow q (veh/h)")
        axes[r, 1].set_ylabel("speed v (km/h)")
        for ax in axes[r]:
            ax.set_title(name, fontsize=10)
            for i, c in enumerate(critical):
                if c.value is not None:
                    ax.axvline(c.value, color="0.3", ls="--", lw=0.8)
                    ax.annotate(
                        c.name,
                        (c.value, 1.0 - 0.06 * i),  # stacked: K_1 and K_2 may be close
                        xycoords=("data", "axes fraction"),
                        xytext=(2, -12),
                        textcoords="offset points",
                        fontsize=8,
                    )
            ax.grid(alpha=0.3)
        handles = axes[r, 0].get_legend_handles_labels()
        if handles[0]:
            axes[r, 0].legend(markerscale=2 if size > 5 else 4, fontsize=8)
    # (a) spans the sweep's densities; (b) up to the jam density 1000 / (L_veh + d0), which
    # minutes with a standing queue over the loop reach through the occupancy estimate
    k_max = float(global_pts["nominal_density"].max()) if len(global_pts) else 60.0
    for ax in axes[0]:
        ax.set_xlim(0.0, 1.05 * k_max)
    for ax in axes[1]:
        ax.set_xlim(0.0, 1000.0 / (L_veh + 2.0))
    for ax in axes.flat:
        ax.set_xlabel("density k (veh/km)")
    fig.suptitle(title)
    save_figure(fig, out_png, dpi=120)
    plt.close(fig)
