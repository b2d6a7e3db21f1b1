"""Spark in local mode (`local[2]`): the events of 20 simulated drives from
`tscx.spark.monitor_files` equal `tscx batch`'s Parquet table on the same files, row for
row. Needs pyspark, Java 17 and a tscx binary (TSCX) to simulate and batch.
"""
from __future__ import annotations

import subprocess
from pathlib import Path

import pytest
from drives import by_drive, simulate, tscx_bin

pyspark = pytest.importorskip("pyspark")

ROOT = Path(__file__).resolve().parents[2]
SPEC = str(ROOT / "examples" / "overtaking.tsc")


def test_spark_gives_exactly_the_batch_events(tmp_path: Path) -> None:
    from pyspark.sql import SparkSession

    import tscx.spark

    binary = tscx_bin()
    paths = simulate(binary, tmp_path, 20)
    out = tmp_path / "batch.parquet"
    subprocess.run([binary, "batch", SPEC, *paths, "--out", str(out)], check=True, capture_output=True)
    # Local mode on the loopback interface only.
    spark = (SparkSession.builder.master("local[2]").appName("tscx-test")
             .config("spark.ui.enabled", "false").config("spark.sql.session.timeZone", "UTC")
             .config("spark.driver.bindAddress", "127.0.0.1").config("spark.driver.host", "127.0.0.1")
             .getOrCreate())
    try:
        got = tscx.spark.monitor_files(spark, SPEC, paths)
        want = spark.read.parquet(str(out))
        assert [f.name for f in got.schema.fields] == [f.name for f in want.schema.fields]
        assert [f.dataType for f in got.schema.fields] == [f.dataType for f in want.schema.fields]
        g, w = by_drive([r.asDict() for r in got.collect()]), by_drive([r.asDict() for r in want.collect()])
        assert sorted(g) == list(range(20))
        assert g == w
    finally:
        spark.stop()
