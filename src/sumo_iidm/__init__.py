"""sumo-iidm: the stochastic car-following models 2D-IDM and 2D-IIDM for Eclipse SUMO."""

__version__ = "0.1.0"
