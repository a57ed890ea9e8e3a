"""Type stubs of cdpr_wfw: the wrench-feasible workspace of cable-driven parallel robots."""

import os
from typing import Any, Dict, Iterable, List, Mapping, Optional, Sequence, Union

import numpy as np

__version__: str

ConfigLike = Union["Config", str, os.PathLike, Mapping[str, Any]]

class Config:
    """A robot and analysis config: a TOML file, or a dict with the same keys."""
    @classmethod
    def from_toml(cls, path: Union[str, os.PathLike]) -> "Config": ...
    @classmethod
    def from_dict(cls, config: Mapping[str, Any], name: str = "<dict>") -> "Config": ...
    def to_toml(self) -> str: ...
    @property
    def path(self) -> str: ...

class VoxelMap(Dict[str, np.ndarray]):
    """Column name to numpy array, one entry per grid point; `summary`, `warnings`."""
    summary: Dict[str, Any]
    warnings: List[str]
    @property
    def columns(self) -> List[str]: ...
    def to_pandas(self) -> Any: ...

def analyze(
    config: ConfigLike,
    columns: Iterable[str] = ...,
    accel: Optional[Sequence[float]] = ...,
    set: Optional[Mapping[str, Any]] = ...,
    threads: Optional[int] = ...,
) -> VoxelMap: ...
def pose(
    config: ConfigLike,
    at: Sequence[float],
    accel: Optional[Sequence[float]] = ...,
    set: Optional[Mapping[str, Any]] = ...,
) -> Dict[str, Any]: ...
def trajectory(
    config: ConfigLike,
    path: Union[str, os.PathLike],
    distribution: str = ...,
    reference_tension: Optional[float] = ...,
    between: Optional[float] = ...,
    set: Optional[Mapping[str, Any]] = ...,
) -> VoxelMap: ...
def fit(config: Union[Config, str, os.PathLike], measurements: Union[str, os.PathLike]) -> Dict[str, Any]: ...
