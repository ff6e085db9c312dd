"""Trajectories to parquet, streamed in row groups so a long run never sits in memory."""

from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

_ROW_GROUP = 1 << 19


class TrajectoryWriter:
    """Columns t (s), id, x (m, front bumper; mod L on a ring), v (m/s); optionally a, T."""

    def __init__(self, path: Path, accelerations: bool = False):
        fields = [
            pa.field("t", pa.float64()),
            pa.field("id", pa.int64()),
            pa.field("x", pa.float64()),
            pa.field("v", pa.float64()),
        ]
        if accelerations:
            fields += [pa.field("a", pa.float64()), pa.field("T", pa.float64())]
        self.schema = pa.schema(fields)
        self.accelerations = accelerations
        self._writer = pq.ParquetWriter(path, self.schema, compression="zstd")
        self._parts: list[list[np.ndarray]] = []
        self._rows = 0
        self.rows_written = 0

    def add(self, t: float, ids, x, v, a=None, T=None) -> None:
        n = len(ids)
        if n == 0:
            return
        cols = [np.full(n, t), np.asarray(ids, np.int64), np.asarray(x), np.asarray(v)]
        if self.accelerations:
            cols += [np.asarray(a), np.asarray(T)]
        self._parts.append(cols)
        self._rows += n
        if self._rows >= _ROW_GROUP:
            self.flush()

    def flush(self) -> None:
        if not self._parts:
            return
        cols = [np.concatenate(c) for c in zip(*self._parts, strict=True)]
        self._writer.write_table(pa.Table.from_arrays(cols, schema=self.schema))
        self.rows_written += self._rows
        self._parts, self._rows = [], 0

    def close(self) -> None:
        """Write what is buffered and close the file: valid parquet even after a failure."""
        if self._writer is not None:
            self.flush()
            self._writer.close()
            self._writer = None
