"""Unit conversions, written once: speeds are m/s inside the package, km/h at its edges;
times are seconds, read from SUMO's clock format too."""

KMH_PER_MS = 3.6


def to_ms(kmh):
    """km/h -> m/s (works on floats and numpy arrays)."""
    return kmh / KMH_PER_MS


def to_kmh(ms):
    """m/s -> km/h (works on floats and numpy arrays)."""
    return ms * KMH_PER_MS


def sumo_time_s(text: str) -> float:
    """A time as SUMO's options write it: seconds ("54000", "90.5") or its clock format
    "[D:]H:M:S" ("15:0:0" is 54000 s). ValueError for anything else, "M:S" too, which SUMO
    rejects as well."""
    parts = text.strip().split(":")
    if len(parts) == 1:
        return float(parts[0])
    if len(parts) not in (3, 4):
        raise ValueError(f"not a time: {text!r}")
    *whole, seconds = parts
    scale = (86400.0, 3600.0, 60.0)[-len(whole):]
    return sum(float(x) * f for x, f in zip(whole, scale, strict=True)) + float(seconds)
