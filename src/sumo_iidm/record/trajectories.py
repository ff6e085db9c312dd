"""Trajectories to parquet, written so that what was recorded survives any end of the run.

A parquet file is readable only once its footer is written, at close; a run that is killed
(SIGKILL, the out-of-memory killer, a power cut) never closes it. So the run writes closed
parts: every `checkpoint()` (the run calls it at each detector interval, and at least every
few seconds of wall time) turns what is buffered into `trajectories.parts/part-NNNNNN.parquet`,
each a complete file that appears atomically. `close()` merges the parts, in order, into
`trajectories.parquet` with fixed row groups, so the final file's bytes depend only on the
rows (not on when checkpoints happened), and then removes the parts.

`read_trajectories(run_dir)` reads the merged file, or, after a run that was killed, the
parts it left.
"""

from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from .. import io
from ..errors import InputError

ROW_GROUP = 1 << 19
FILE = "trajectories.parquet"
PARTS = "trajectories.parts"


def schema(accelerations: bool) -> pa.Schema:
    fields = [
        pa.field("t", pa.float64()),
        pa.field("id", pa.int64()),
        pa.field("x", pa.float64()),
        pa.field("v", pa.float64()),
    ]
    if accelerations:
        fields += [pa.field("a", pa.float64()), pa.field("T", pa.float64())]
    return pa.schema(fields)


class TrajectoryWriter:
    """Columns t (s), id, x (m, front bumper; mod L on a ring), v (m/s); optionally a, T."""

    def __init__(self, path: Path, accelerations: bool = False):
        self.path = Path(path)
        self.parts_dir = self.path.with_name(PARTS)
        self.schema = schema(accelerations)
        self.accelerations = accelerations
        io.remove(self.parts_dir)
        self.parts_dir.mkdir()
        self._buffer: list[list[np.ndarray]] = []
        self._rows = 0
        self._parts = 0
        self.rows_written = 0
        self.closed = False

    def add(self, t: float, ids, x, v, a=None, T=None) -> None:
        n = len(ids)
        if n == 0:
            return
        cols = [np.full(n, t), np.asarray(ids, np.int64), np.asarray(x), np.asarray(v)]
        if self.accelerations:
            cols += [np.asarray(a), np.asarray(T)]
        self._buffer.append(cols)
        self._rows += n
        if self._rows >= ROW_GROUP:
            self.checkpoint()

    def checkpoint(self) -> None:
        """Write what is buffered as the next closed part."""
        if not self._buffer:
            return
        cols = [np.concatenate(c) for c in zip(*self._buffer, strict=True)]
        table = pa.Table.from_arrays(cols, schema=self.schema)
        part = self.parts_dir / f"part-{self._parts:06d}.parquet"
        with io.atomic_path(part) as tmp:
            # LZ4 without dictionaries: a part is read once, by `merge` (or after a killed
            # run), and zstd with dictionaries took 2.3-3.3 times as long to write and 2.5-3
            # times as long to read, for about the same size (12.6 against 12.4 bytes a row
            # of a fig5c run; plain parts, 32, fill a full disk before the first part
            # closes). The merged file is encoded as before: its bytes do not depend on how
            # the parts were.
            pq.write_table(table, tmp, compression="lz4", use_dictionary=False)
        self._parts += 1
        self.rows_written += self._rows
        self._buffer, self._rows = [], 0

    def close(self) -> None:
        """Write what is buffered and merge the parts into one file. Safe to call twice."""
        if self.closed:
            return
        self.checkpoint()
        with io.atomic_path(self.path) as tmp:
            merge(sorted(self.parts_dir.glob("part-*.parquet")), tmp, self.schema)
        io.remove(self.parts_dir)
        self.closed = True


def merge(parts: list[Path], out: Path, table_schema: pa.Schema) -> None:
    """Concatenate the parts into `out` in row groups of exactly ROW_GROUP rows (the last
    one shorter); memory stays within two row groups."""
    with pq.ParquetWriter(out, table_schema, compression="zstd") as writer:
        pending: list[pa.Table] = []
        rows = 0
        for part in parts:
            table = pq.read_table(part, schema=table_schema)
            pending.append(table)
            rows += table.num_rows
            while rows >= ROW_GROUP:
                whole = pa.concat_tables(pending)
                writer.write_table(whole.slice(0, ROW_GROUP), row_group_size=ROW_GROUP)
                rest = whole.slice(ROW_GROUP)
                pending, rows = [rest], rest.num_rows
        if rows:
            writer.write_table(pa.concat_tables(pending), row_group_size=ROW_GROUP)


def read_trajectories(source, columns=None) -> pd.DataFrame:
    """A run's trajectories: `source` is the run directory or its trajectories.parquet.

    After a run that was killed, the closed parts it left are read instead, in order.
    """
    source = Path(source)
    path = source / FILE if source.is_dir() else source
    if path.is_file():
        return pd.read_parquet(path, columns=columns)
    parts_dir = path.with_name(PARTS)
    parts = sorted(parts_dir.glob("part-*.parquet"))
    if parts:
        return pd.concat([pd.read_parquet(p, columns=columns) for p in parts], ignore_index=True)
    if parts_dir.is_dir():  # killed before its first checkpoint
        empty = schema(False).empty_table().to_pandas()
        return empty if columns is None else empty[list(columns)]
    raise InputError(f"no trajectories in {path.parent}")
