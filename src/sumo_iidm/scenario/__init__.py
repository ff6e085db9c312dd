"""Scenarios: what to simulate, as data."""

from .config import Scenario, bundled_names, load, to_dict

__all__ = ["Scenario", "bundled_names", "load", "to_dict"]
