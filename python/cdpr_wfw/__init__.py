"""The wrench-feasible workspace of cable-driven parallel robots, from Python.

The Rust library ``cdpr_wfw`` does every computation; this package converts its answers
into numpy arrays and dicts. Errors are ``ValueError`` with the messages the
``cdpr-wfw`` command prints (file, line, key, what was wrong and what is expected).

    >>> import cdpr_wfw
    >>> m = cdpr_wfw.analyze("configs/paper.toml", columns=["margin"])
    >>> m["margin"].min(), m.summary["feasible"]
"""

from __future__ import annotations

import csv
import io
import json
import os
import tempfile
from typing import Any, Dict, Iterable, List, Mapping, Optional, Sequence, Union

import numpy as np

from . import _native

__all__ = ["Config", "VoxelMap", "analyze", "pose", "trajectory", "fit", "__version__"]

__version__ = _native.version()

#: Columns whose fields are ``true``/``false``.
_BOOLEAN_COLUMNS = {"feasible", "stable", "robust"}


class Config:
    """A robot and analysis config: a TOML file, or a dict with the same keys.

    ``set`` overrides keys by their dotted path with TOML values, as ``--set`` does
    (``{"grid.step": 0.05}``); ``accel`` replaces the load cases with one acceleration.
    """

    def __init__(self, path: str, text: Optional[str] = None, name: Optional[str] = None):
        self._path = os.fspath(path)
        self._text = text
        self._name = name or self._path
        self._keep: Optional[tempfile.TemporaryDirectory] = None

    @classmethod
    def from_toml(cls, path: Union[str, os.PathLike]) -> "Config":
        """The config in the TOML file ``path`` (read when it is used)."""
        return cls(os.fspath(path))

    @classmethod
    def from_dict(cls, config: Mapping[str, Any], name: str = "<dict>") -> "Config":
        """The config given as a dict (nested dicts for tables, lists of dicts for
        ``cables`` and ``load_cases``). It is checked now: a ``ValueError`` names the
        key, as for a file, with ``name`` in place of the file name."""
        text = _native.dict_to_toml(dict(config))
        _native.check_config(text, name)
        c = cls("", text=text, name=name)
        # The library reads configs from files: the dict's TOML lives in a private
        # directory as long as this object does.
        c._keep = tempfile.TemporaryDirectory(prefix="cdpr-wfw-")
        c._path = os.path.join(c._keep.name, "config.toml")
        with open(c._path, "w", encoding="utf-8") as f:
            f.write(text)
        return c

    def to_toml(self) -> str:
        """The config's TOML text."""
        if self._text is not None:
            return self._text
        with open(self._path, encoding="utf-8") as f:
            return f.read()

    @property
    def path(self) -> str:
        """The file the library reads."""
        return self._path

    def __repr__(self) -> str:
        return f"Config({self._name!r})"


def _config(config: Union[Config, str, os.PathLike, Mapping[str, Any]]) -> Config:
    if isinstance(config, Config):
        return config
    if isinstance(config, Mapping):
        return Config.from_dict(config)
    return Config.from_toml(config)


def _sets(set: Optional[Mapping[str, Any]]) -> List[str]:
    """``--set`` arguments from a dict of dotted keys and values."""
    out = []
    for key, value in (set or {}).items():
        # One-key dict to TOML gives "key = value"; the value part is what --set takes.
        line = _native.dict_to_toml({"v": value}).strip()
        out.append(f"{key}={line.split('=', 1)[1].strip()}")
    return out


def _accel(accel: Optional[Sequence[float]]) -> Optional[List[float]]:
    if accel is None:
        return None
    a = [float(x) for x in accel]
    if len(a) != 3:
        raise ValueError(f"accel: expected 3 components (m/s^2), got {len(a)}")
    return a


class VoxelMap(dict):
    """The voxel map: column name to numpy array, one entry per grid point (the CSV's
    columns and order). Numeric columns are float arrays (NaN where the CSV field is
    empty: the column does not apply there), ``feasible`` and ``stable`` are bool, the
    rest (``status``, ``worst_case``, ``cause``, ...) are arrays of str.

    ``summary`` is the run's summary (the command's ``--summary`` JSON) and
    ``warnings`` what the command would print as warnings."""

    def __init__(self, columns: Dict[str, np.ndarray], summary: Dict[str, Any], warnings: List[str]):
        super().__init__(columns)
        self.summary = summary
        self.warnings = warnings

    @property
    def columns(self) -> List[str]:
        """The column names, in the CSV's order."""
        return list(self.keys())

    def to_pandas(self):
        """The map as a pandas DataFrame (pandas must be installed)."""
        import pandas as pd

        return pd.DataFrame(dict(self))

    def __repr__(self) -> str:
        n = len(next(iter(self.values()))) if self else 0
        return f"VoxelMap({n} points, columns {self.columns})"


def _parse_csv(text: str) -> Dict[str, np.ndarray]:
    lines = [line for line in text.splitlines() if not line.startswith("#")]
    rows = list(csv.reader(io.StringIO("\n".join(lines))))
    if not rows:
        return {}
    header, body = rows[0], rows[1:]
    out: Dict[str, np.ndarray] = {}
    for j, name in enumerate(header):
        fields = [r[j] if j < len(r) else "" for r in body]
        if name in _BOOLEAN_COLUMNS:
            out[name] = np.array([f == "true" for f in fields], dtype=bool)
            continue
        try:
            out[name] = np.array([float(f) if f != "" else np.nan for f in fields], dtype=float)
        except ValueError:
            out[name] = np.array(fields, dtype=object)
    return out


def analyze(
    config: Union[Config, str, os.PathLike, Mapping[str, Any]],
    columns: Iterable[str] = (),
    accel: Optional[Sequence[float]] = None,
    set: Optional[Mapping[str, Any]] = None,
    threads: Optional[int] = None,
) -> VoxelMap:
    """The wrench-feasible workspace of ``config`` on its grid, as ``cdpr-wfw analyze``
    computes it. ``columns`` adds column groups (``"cable"``, ``"margin"``,
    ``"interference"``); ``accel`` replaces the load cases with one acceleration
    (m/s^2); ``set`` overrides config keys; ``threads`` defaults to every core."""
    c = _config(config)
    text, summary, warnings = _native.analyze(
        c.path, _sets(set), _accel(accel), list(columns), threads
    )
    return VoxelMap(_parse_csv(text), json.loads(summary), list(warnings))


def pose(
    config: Union[Config, str, os.PathLike, Mapping[str, Any]],
    at: Sequence[float],
    accel: Optional[Sequence[float]] = None,
    set: Optional[Mapping[str, Any]] = None,
) -> Dict[str, Any]:
    """One position in detail, as ``cdpr-wfw pose --json``: cables, load cases and
    their tensions, interference, the equilibrium of an under-actuated robot."""
    c = _config(config)
    at = [float(x) for x in at]
    if len(at) != 3:
        raise ValueError(f"at: expected 3 coordinates (m), got {len(at)}")
    return json.loads(_native.pose(c.path, _sets(set), _accel(accel), at))


def trajectory(
    config: Union[Config, str, os.PathLike, Mapping[str, Any]],
    path: Union[str, os.PathLike],
    distribution: str = "min_norm",
    reference_tension: Optional[float] = None,
    between: Optional[float] = None,
    set: Optional[Mapping[str, Any]] = None,
) -> VoxelMap:
    """Inverse dynamics along the path CSV ``path`` (``time,x,y,z`` and optionally the
    orientation and derivatives), as ``cdpr-wfw trajectory``: one entry per sample
    (``time``, the pose, ``feasible``, ``status``, tensions ``t1..``, lengths ``l1..``,
    cable speeds ``ldot1..``). ``distribution`` is one of the command's methods;
    ``between`` checks between the samples to that tension step (N)."""
    c = _config(config)
    text, summary, warnings = _native.trajectory(
        c.path, _sets(set), os.fspath(path), distribution, reference_tension, between
    )
    return VoxelMap(_parse_csv(text), json.loads(summary), list(warnings))


def fit(
    config: Union[Config, str, os.PathLike],
    measurements: Union[str, os.PathLike],
) -> Dict[str, Any]:
    """Calibrates ``config`` against the measurement CSV, as ``cdpr-wfw fit`` with the
    config's ``[fit]`` settings. Returns the report (the ``--report`` JSON) with two
    more keys: ``table`` (the printed table) and ``fitted_toml`` (the fitted config)."""
    c = _config(config)
    report, table, fitted = _native.fit(c.path, os.fspath(measurements))
    out = json.loads(report)
    out["table"] = table
    out["fitted_toml"] = fitted
    return out
