"""tscx from Python: context-aware, ante-hoc explanations of driving behaviour from
Traffic Sequence Charts.

A :class:`Monitor` holds a checked spec; :meth:`Monitor.run` monitors a drive (JSON
Lines, CSV or a ROS 2 bag) and returns its events as a ``pyarrow.Table`` with the
columns of ``tscx batch``'s events table (``docs/fleet.md``);
:meth:`Monitor.run_frames` monitors frames given as dicts of the frame contract or as a
``pyarrow.Table`` in the CSV layout of a mapping. :func:`check` gives the checker's and
the analysis's findings, :func:`formulas` every context and manoeuvre as a formula.
Errors raise :class:`TscxError` with the command line's messages.
"""
from __future__ import annotations

import io
import json
import os
import tempfile
from typing import Any, Dict, Iterable, List, Mapping, Optional, Union

import pyarrow as pa
import pyarrow.parquet as pq

from ._tscx import Monitor as _Monitor
from ._tscx import TscxError
from ._tscx import check as _check
from ._tscx import formulas as _formulas

__all__ = ["Monitor", "TscxError", "check", "formulas"]

PathLike = Union[str, "os.PathLike[str]"]


class Monitor:
    """A spec, checked, ready to monitor drives.

    ``spec`` is a ``.tsc`` file or ``builtin:NAME`` of the explanation library;
    ``map`` a mapping for CSV data or for ROS 2 bags (JSON Lines need none). Options:
    ``horizon``, ``debounce``, ``hysteresis``, ``max_gap`` (seconds) and ``params``
    (a dict of parameter overrides, as ``--param`` takes them: ``{"safe_dist": 25}``).
    """

    _OPTIONS = ("horizon", "debounce", "hysteresis", "max_gap", "params")

    def __init__(self, spec: PathLike, map: Optional[PathLike] = None, **options: Any) -> None:
        unknown = sorted(set(options) - set(self._OPTIONS))
        if unknown:
            raise TscxError(
                f"unknown option {', '.join(unknown)}: Monitor takes {', '.join(self._OPTIONS)}"
            )
        params: Mapping[str, Any] = options.pop("params", None) or {}
        self._monitor = _Monitor(
            os.fspath(spec),
            os.fspath(map) if map is not None else None,
            [(str(k), str(v)) for k, v in params.items()],
            **options,
        )

    @property
    def explanations(self) -> List[str]:
        """The spec's explanations, in its order."""
        return list(self._monitor.explanations())

    def run(self, path: PathLike) -> pa.Table:
        """Monitor one drive file and return its events, one row per event."""
        return pq.read_table(io.BytesIO(self._monitor.run_parquet(os.fspath(path))))

    def run_frames(self, frames: Union[Iterable[Mapping[str, Any]], pa.Table]) -> pa.Table:
        """Monitor frames: dicts of the frame contract (``{"t": 0.0, "ego": "ego",
        "objects": [...]}``), or a ``pyarrow.Table`` with the columns of a CSV file that
        the Monitor's mapping reads."""
        with tempfile.TemporaryDirectory(prefix="tscx-") as d:
            if isinstance(frames, pa.Table):
                import pyarrow.csv as pacsv

                path = os.path.join(d, "frames.csv")
                pacsv.write_csv(frames, path)
                data = self._monitor.run_parquet(path, "csv")
            else:
                path = os.path.join(d, "frames.jsonl")
                with open(path, "w", encoding="utf-8") as f:
                    for frame in frames:
                        f.write(json.dumps(frame))
                        f.write("\n")
                data = self._monitor.run_parquet(path, "jsonl")
        return pq.read_table(io.BytesIO(data))


def check(spec: PathLike) -> List[Dict[str, Any]]:
    """The spec's findings: errors and warnings of the checker (each with its rendered
    report, as ``tscx check`` prints it) and of the SMT analysis (with its witness)."""
    return list(json.loads(_check(os.fspath(spec))))


def formulas(spec: PathLike) -> Dict[str, Any]:
    """Every context and manoeuvre of the spec as a formula in the paper's notation."""
    return dict(json.loads(_formulas(os.fspath(spec))))
