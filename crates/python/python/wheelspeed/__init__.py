"""Engine and driveline disturbances on car wheel speed, from Python.

The Rust tool's facade: a car is a torsional driveline (bodies, springs, dampers, gears,
tyres) driven by a reciprocating engine; its modes, steady states over engine speed and
gear, time simulations, the search pattern of disturbances in the wheel-speed sensor's
spectrum, and its state-space matrices for scipy.signal or python-control.

>>> import wheelspeed
>>> car = wheelspeed.Car.preset("a4-tdi-quattro")
>>> ss = car.steady_state(4, 1750.0)
>>> f"{ss.amplitude('rear_left', 2.0):.3e} rad/s"
'4.377e-03 rad/s'

Every computation releases the GIL; results hold numpy arrays (no per-point Python
objects), have ``to_dict()`` and, with pandas installed, ``to_pandas()``; drivelines,
engines, cars and results pickle. Errors the model raises are :class:`WheelspeedError`
(a ``ValueError``) with the Rust message.
"""

from __future__ import annotations

from typing import Iterable, Optional, Sequence, Tuple, Union

import numpy as np

from . import _core
from ._core import (
    DEFAULT_MAX_ORDER,
    DEFAULT_SENSOR,
    DEFAULT_THRESHOLD_RAD_S,
    DEFAULT_TYRE_BAND_HZ,
    DOMINANT_TIE_RELATIVE,
    Driveline,
    Engine,
    WheelspeedError,
)
from . import tolerance
from ._results import CylinderTorques, Modes, SearchPattern, Simulation, StateSpace, SteadyState, Sweep

__all__ = [
    "Car",
    "CylinderTorques",
    "Driveline",
    "Engine",
    "Modes",
    "SearchPattern",
    "Simulation",
    "StateSpace",
    "SteadyState",
    "Sweep",
    "WheelspeedError",
    "tolerance",
    "DEFAULT_MAX_ORDER",
    "DEFAULT_SENSOR",
    "DEFAULT_THRESHOLD_RAD_S",
    "DEFAULT_TYRE_BAND_HZ",
    "DOMINANT_TIE_RELATIVE",
]

Gear = Optional[int]
Load = Union[None, float, str, dict]
"""An engine load: ``None`` (the engine's preset operating point), a mean engine torque in
N m, ``"road"`` (the road load that holds each speed in each gear), or a one-key dict
``{"mean_torque_nm" | "intake_pressure_pa" | "lambda": value}``."""


def _rpms(rpms: Union[float, Iterable[float]]) -> list:
    values = np.atleast_1d(np.asarray(rpms, dtype=float))
    if values.ndim != 1:
        raise WheelspeedError(f"rpms: give a 1-D sequence of engine speeds, not an array of shape {values.shape}")
    return values.tolist()


def _gears(gears: Union[None, int, Sequence[Gear]]) -> Optional[list]:
    if gears is None:
        return None
    if isinstance(gears, (int, np.integer)):
        return [int(gears)]
    return [None if g is None else int(g) for g in gears]


class Car(_core.CarCore):
    """A whole car: ``Car(driveline, engine=None)`` (``None``: the vehicle's default engine)
    or ``Car.preset(name)``.

    Gears are numbered from 1; ``gear=None`` for a driveline without gearbox.
    """

    def modes(self, gear: Gear = None, count: Optional[int] = None, max_frequency_hz: Optional[float] = None) -> Modes:
        """Natural frequencies, damped modes and mode shapes in ``gear``: every mode, the
        lowest ``count``, or those below ``max_frequency_hz``."""
        return Modes(**self._modes(gear, count, max_frequency_hz))

    def steady_state(
        self,
        gear: Gear,
        rpm: float,
        load: Load = None,
        max_order: float = DEFAULT_MAX_ORDER,
        tyre_slip_damping: bool = False,
    ) -> SteadyState:
        """The steady state at ``rpm`` in ``gear``: the wheel-speed amplitude per engine
        order (the CLI's ``spectrum``)."""
        return SteadyState._from_sweep(self._steady_state(gear, float(rpm), load, max_order, tyre_slip_damping))

    def cylinder_torques(
        self, gear: Gear, rpm: float, load: Load = None, max_order: float = DEFAULT_MAX_ORDER
    ) -> CylinderTorques:
        """Each cylinder's crank-torque harmonic per engine order [N m] at the operating
        point ``load`` resolves to: the input ``u`` of :meth:`state_space` that gives
        :meth:`steady_state`."""
        return CylinderTorques(**self._cylinder_torques(gear, float(rpm), load, max_order))

    def sweep(
        self,
        gears: Union[None, int, Sequence[Gear]],
        rpms: Union[float, Iterable[float]],
        load: Load = None,
        max_order: float = DEFAULT_MAX_ORDER,
        tyre_slip_damping: bool = False,
    ) -> Sweep:
        """Steady states over every (gear, rpm) pair, in parallel (``gears=None``: every
        gear)."""
        return Sweep(**self._sweep(_gears(gears), _rpms(rpms), load, max_order, tyre_slip_damping))

    def simulate(
        self,
        gear: Gear,
        rpm: float,
        duration_s: float,
        rpm_end: Optional[float] = None,
        load: Load = None,
        step_s: float = 1e-5,
        output_rate_hz: float = 10_000.0,
        start: str = "steady",
        sensor: Optional[Tuple[int, float]] = None,
    ) -> Simulation:
        """Time integration at constant ``rpm`` or a linear run-up to ``rpm_end``; ``start``
        is ``"steady"`` (on the steady orbit), ``"static"`` or ``"rest"``; ``sensor=(teeth,
        rate_hz)`` adds what a tone-ring sensor reports."""
        return Simulation(
            **self._simulate(gear, float(rpm), float(duration_s), rpm_end, load, step_s, output_rate_hz, start, sensor)
        )

    def search_pattern(
        self,
        gears: Union[None, int, Sequence[Gear]],
        rpms: Union[float, Iterable[float]],
        load: Load = None,
        band_hz: Tuple[float, float] = DEFAULT_TYRE_BAND_HZ,
        threshold_rad_s: float = DEFAULT_THRESHOLD_RAD_S,
        max_order: float = DEFAULT_MAX_ORDER,
        sensor: Tuple[int, float] = DEFAULT_SENSOR,
        sources: Optional[Sequence[str]] = None,
    ) -> SearchPattern:
        """Where engine and driveline disturbances show in the sensor's spectrum over gears
        and speeds, and the speed bands free of them (the CLI's ``search-pattern``;
        ``sources=None``: every driveline source the vehicle has, ``[]``: engine only)."""
        return SearchPattern(
            **self._search_pattern(
                _gears(gears),
                _rpms(rpms),
                load,
                tuple(band_hz),
                threshold_rad_s,
                max_order,
                tuple(sensor),
                None if sources is None else list(sources),
            )
        )

    def state_space(self, gear: Gear, rpm: Optional[float] = None, tyre_slip_damping: bool = False) -> StateSpace:
        """``A, B, C, D`` in ``gear``: states the body angles then speeds (model coordinates),
        inputs the cylinder torques [N m], outputs the wheel speeds [rad/s]; with
        ``tyre_slip_damping`` the slip damping at ``rpm``."""
        return StateSpace(**self._state_space(gear, rpm, tyre_slip_damping))

