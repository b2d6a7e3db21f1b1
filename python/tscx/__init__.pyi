import os
from typing import Any, Dict, Iterable, List, Mapping, Optional, Union

import pyarrow as pa

PathLike = Union[str, os.PathLike[str]]

class TscxError(Exception): ...

class Monitor:
    def __init__(
        self,
        spec: PathLike,
        map: Optional[PathLike] = ...,
        *,
        horizon: Optional[float] = ...,
        debounce: Optional[float] = ...,
        hysteresis: Optional[float] = ...,
        max_gap: Optional[float] = ...,
        params: Optional[Mapping[str, Any]] = ...,
    ) -> None: ...
    @property
    def explanations(self) -> List[str]: ...
    def run(self, path: PathLike) -> pa.Table: ...
    def run_frames(self, frames: Union[Iterable[Mapping[str, Any]], pa.Table]) -> pa.Table: ...

def check(spec: PathLike) -> List[Dict[str, Any]]: ...
def formulas(spec: PathLike) -> Dict[str, Any]: ...
