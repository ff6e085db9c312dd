"""The two kinds of failure a user sees.

`InputError` is bad input (exit code 2): an unknown name, a malformed file, a parameter out
of range. `RunError` is a run that started and then failed (exit code 1): SUMO refused a
vehicle, vehicles collided, the user pressed Ctrl-C.
"""


class InputError(ValueError):
    """Bad input: the message is one line that names the problem."""


class ParameterError(InputError):
    """A model parameter is out of range; the message names the parameter."""


class RunError(RuntimeError):
    """A run that had started failed; the message says why."""
