"""Progress bars on stderr, shown on a terminal only unless asked for."""

import sys


class _NoBar:
    def update(self, n):
        pass

    def close(self):
        pass


def bar(total: int, unit: str, enabled: bool | None = None, delay: float = 0.0):
    """A tqdm bar; `enabled` None means only when stderr is a terminal, False never.

    `delay` seconds pass before it appears, so short jobs never show one.
    """
    if enabled is False or (enabled is None and not sys.stderr.isatty()):
        return _NoBar()
    from tqdm import tqdm

    return tqdm(total=total, unit=unit, file=sys.stderr, delay=delay, dynamic_ncols=True)
