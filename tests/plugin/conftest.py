from contextlib import contextmanager

import pytest

from sumo_iidm.plugin import Plugin
from sumo_iidm.sumo.tools import sumo_binary


@contextmanager
def simulation(args, **plugin_options):
    """A libsumo simulation with a Plugin, the way a user's own loop would hold them."""
    import libsumo

    libsumo.start([sumo_binary(False), *args, "--no-warnings", "true"])
    plugin = None
    try:
        plugin = Plugin(libsumo, **plugin_options)
        yield libsumo, plugin
    finally:
        if plugin is not None:
            plugin.detach()
        libsumo.close()


@pytest.fixture
def sumo_simulation():
    return simulation
