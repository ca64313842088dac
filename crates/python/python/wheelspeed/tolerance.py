"""Tolerance studies from Python, on one process or on a Dask cluster.

A study draws ``samples`` variants of a car from a tolerance specification (the RON of
``data/tolerances/*.ron``): variant ``i`` of seed ``s`` is the same whichever shard,
process or machine evaluates it. :func:`run` splits the samples into shards, evaluates them
(here, or on the workers of a ``dask.distributed.Client``) and merges them; the merged
summary is bit-identical to the unsharded run and to ``wheelspeed tolerance … --json``.

>>> import wheelspeed
>>> from wheelspeed import tolerance
>>> car = wheelspeed.Car.preset("a4-tdi-quattro")
>>> spec = '(parameters: [(select: Name("k6"), distribution: Uniform(percent: 10.0))])'
>>> s = tolerance.run(car, spec, samples=8, gears=[4], rpms=[1500.0, 2500.0])
>>> mode = s.mode(4, 6)
>>> mode["drivers"][0]["parameter"], mode["drivers"][0]["spearman"] > 0.99
('k6', True)
"""

from __future__ import annotations

import json
import os
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np

from . import _core
from ._core import DEFAULT_SENSOR, DEFAULT_THRESHOLD_RAD_S, DEFAULT_TYRE_BAND_HZ

__all__ = ["Summary", "run", "run_shard", "merge", "DEFAULT_RPMS"]

DEFAULT_RPMS = np.arange(800.0, 5000.0 + 1.0, 25.0)
"""The CLI's default speeds, 800:5000:25 rpm (169 speeds)."""


class Summary:
    """A study's summary: ``json`` is exactly what ``wheelspeed tolerance … --json`` prints,
    ``to_dict()`` the parsed object; helpers pick out a mode's percentiles and the robust
    free bands."""

    def __init__(self, text: str):
        self.json = text
        self._data = json.loads(text)

    def to_dict(self) -> Dict[str, Any]:
        return self._data

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Summary) and other.json == self.json

    def __reduce__(self):
        return (Summary, (self.json,))

    def _gear(self, gear: Optional[int]) -> Dict[str, Any]:
        for g in self._data["per_gear"]:
            if g["gear"] == gear:
                return g
        raise KeyError(f"gear {gear} was not studied: {[g['gear'] for g in self._data['per_gear']]}")

    def mode(self, gear: Optional[int], mode: int) -> Dict[str, Any]:
        """Mode ``mode`` (from 1, elastic modes by frequency) in ``gear``: ``nominal_hz``,
        ``percentiles_hz`` at :attr:`quantiles`, and its ``drivers``."""
        return self._gear(gear)["modes"][mode - 1]

    def mode_near(self, gear: Optional[int], frequency_hz: float) -> Dict[str, Any]:
        """The mode whose nominal frequency is nearest ``frequency_hz`` in ``gear``."""
        return min(self._gear(gear)["modes"], key=lambda m: abs(m["nominal_hz"] - frequency_hz))

    def free_probability(self, gear: Optional[int]) -> np.ndarray:
        """Per speed, the share of variants free of tyre-band disturbances."""
        return np.array(self._gear(gear)["free_probability"])

    @property
    def quantiles(self) -> List[float]:
        return self._data["quantiles"]

    @property
    def speeds_rpm(self) -> np.ndarray:
        return np.array(self._data["speeds_rpm"])

    @property
    def robust_free_bands(self) -> List[Tuple[Optional[int], float, float]]:
        """``(gear, from_rpm, to_rpm)`` of every band free in ≥ 95 % of variants."""
        return [(b["gear"], b["from_rpm"], b["to_rpm"]) for b in self._data["robust_free_bands"]]


def _spec_text(spec: Union[str, os.PathLike]) -> str:
    """A spec given as RON text or as the path of a RON file."""
    if isinstance(spec, os.PathLike) or (isinstance(spec, str) and not spec.lstrip().startswith(("(", "//"))):
        with open(spec, encoding="utf-8") as f:
            return f.read()
    return str(spec)


def run_shard(
    car,
    spec: str,
    samples: int,
    seed: int,
    shard: Tuple[int, int],
    gears: Optional[Sequence[Optional[int]]] = None,
    rpms: Sequence[float] = DEFAULT_RPMS,
    load=None,
    band_hz: Tuple[float, float] = DEFAULT_TYRE_BAND_HZ,
    threshold_rad_s: float = DEFAULT_THRESHOLD_RAD_S,
    sensor: Tuple[int, float] = DEFAULT_SENSOR,
) -> str:
    """Evaluates shard ``(index, count)`` (index from 1) and returns its JSON text, the
    content of the CLI's ``shard-I-of-K.json``."""
    return car._tolerance_shard(
        _spec_text(spec),
        int(samples),
        int(seed),
        (int(shard[0]), int(shard[1])),
        None if gears is None else [None if g is None else int(g) for g in gears],
        [float(r) for r in rpms],
        load,
        tuple(band_hz),
        float(threshold_rad_s),
        tuple(sensor),
    )


def merge(shards: Sequence[str]) -> Summary:
    """Merges shard JSON texts (from :func:`run_shard` or the CLI's shard files)."""
    return Summary(_core._tolerance_merge(list(shards)))


def run(
    car,
    spec: Union[str, os.PathLike],
    samples: int,
    seed: int = 1,
    gears: Optional[Sequence[Optional[int]]] = None,
    rpms: Sequence[float] = DEFAULT_RPMS,
    load=None,
    band_hz: Tuple[float, float] = DEFAULT_TYRE_BAND_HZ,
    threshold_rad_s: float = DEFAULT_THRESHOLD_RAD_S,
    sensor: Tuple[int, float] = DEFAULT_SENSOR,
    shards: Optional[int] = None,
    client=None,
) -> Summary:
    """Runs a study and merges it. With ``client`` (a ``dask.distributed.Client``) the
    shards are mapped to its workers — the car travels pickled, as its RON — and gathered
    here; ``shards`` defaults to one per worker thread there, to 1 here. The summary is the
    same for any ``shards`` and ``client``.

    Batch the work so that a shard takes minutes, not milliseconds (``docs/scale-out.md``):
    each shard carries its amplitude sketches, about 1 MB for 169 speeds × 6 gears."""
    text = _spec_text(spec)
    common = dict(
        gears=gears, rpms=list(rpms), load=load, band_hz=band_hz, threshold_rad_s=threshold_rad_s, sensor=sensor
    )
    if client is None:
        count = shards or 1
        parts = [run_shard(car, text, samples, seed, (i, count), **common) for i in range(1, count + 1)]
    else:
        count = shards or max(1, sum(client.nthreads().values()))
        futures = client.map(
            lambda i: run_shard(car, text, samples, seed, (i, count), **common),
            range(1, count + 1),
            pure=False,
        )
        parts = client.gather(futures)
    return merge(parts)
