"""Apache Spark: drive files monitored on Spark's executors.

:func:`monitor_files` distributes the paths over the executors with ``mapInArrow``;
each executor imports ``tscx`` (the wheel must be installed there, see
``docs/fleet.md``), monitors its drives and hands back Arrow record batches. The result
has the columns of ``tscx batch``'s events table, as Spark reads that table.
"""
from __future__ import annotations

import os
from typing import Any, Iterator, Optional, Sequence, Union

import pyarrow as pa

#: The events table's columns as Spark reads ``tscx batch``'s Parquet file.
EVENTS_SCHEMA = (
    "drive int, path string, frame bigint, t double, event string, explanation string, "
    "context string, binding map<string,string>, others int, manoeuvre string, kind string, "
    "lead_time double, onset double, match_start double, certain boolean, predicted_in double, "
    "presentation string, recurrence_before bigint, recurrence_last_drive bigint, "
    "recurrence_ago double, field string, message string"
)


def monitor_files(
    spark: Any,
    spec: Union[str, "os.PathLike[str]"],
    paths: Sequence[Union[str, "os.PathLike[str]"]],
    map: Optional[Union[str, "os.PathLike[str]"]] = None,
    partitions: Optional[int] = None,
    **options: Any,
) -> Any:
    """Monitor every drive of ``paths`` on the executors; a DataFrame of their events.

    ``drive`` is the path's place in ``paths``, as ``tscx batch`` numbers its inputs, so
    that the two give the same rows. ``spec`` and ``map`` must be readable on every
    executor (a shared file system, or ``builtin:NAME``); ``options`` are those of
    :class:`tscx.Monitor`. A drive that fails raises its error on the executor.
    """
    from pyspark.sql.pandas.types import to_arrow_schema
    from pyspark.sql.types import _parse_datatype_string

    spec_s = os.fspath(spec)
    map_s = os.fspath(map) if map is not None else None
    schema = _parse_datatype_string(EVENTS_SCHEMA)
    arrow_schema = to_arrow_schema(schema)
    rows = [(i, os.fspath(p)) for i, p in enumerate(paths)]
    df = spark.createDataFrame(rows, "drive int, path string")
    n = partitions or max(1, min(len(rows), spark.sparkContext.defaultParallelism * 4))
    df = df.repartition(n)

    def run(batches: Iterator[pa.RecordBatch]) -> Iterator[pa.RecordBatch]:
        import tscx

        m = tscx.Monitor(spec_s, map=map_s, **options)
        for b in batches:
            for drive, path in zip(b.column("drive").to_pylist(), b.column("path").to_pylist()):
                t = m.run(path)
                t = t.set_column(0, "drive", pa.array([drive] * t.num_rows, pa.int32()))
                yield from t.cast(arrow_schema).to_batches()

    return df.mapInArrow(run, schema)
