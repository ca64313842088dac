"""Result classes: numpy arrays with named axes, ``to_dict()`` and ``to_pandas()``.

Each is a plain dataclass of numpy arrays and lists, so it pickles as it is. The arrays'
axes are given in each field's comment; wheels are in the car's order (``Car.wheels``),
orders are engine orders (multiples of crank speed, half orders included).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, Dict, List, Optional, Tuple

import numpy as np


def _pandas():
    try:
        import pandas
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError("to_pandas() needs pandas: pip install pandas") from e
    return pandas


class _Result:
    def to_dict(self) -> Dict[str, Any]:
        """Every field, numpy arrays as (nested) lists: JSON-ready apart from complex
        values, which become ``[re, im]`` pairs."""

        def plain(v: Any) -> Any:
            if isinstance(v, np.ndarray):
                if np.iscomplexobj(v):
                    return np.stack([v.real, v.imag], axis=-1).tolist()
                return v.tolist()
            return v

        return {f.name: plain(getattr(self, f.name)) for f in dataclasses.fields(self)}


def _index(names: List[str], name: str, what: str) -> int:
    try:
        return names.index(name)
    except ValueError:
        raise KeyError(f"no {what} {name!r}: choose one of {', '.join(map(str, names))}") from None


def _order_index(orders: np.ndarray, order: float) -> int:
    # Orders are multiples of 1/2, exact in binary: the comparison is exact.
    hits = np.flatnonzero(orders == float(order))
    if hits.size == 0:
        raise KeyError(f"no engine order {order}: the listed orders are 0.5 … {orders[-1]} in steps of 0.5")
    return int(hits[0])


@dataclass(eq=False)
class Modes(_Result):
    """Natural frequencies, damped modes and shapes of one gear."""

    gear: Optional[int]
    frequencies_hz: np.ndarray  # [mode] undamped natural frequency
    damped_frequencies_hz: np.ndarray  # [mode] Im(s)/2π
    damping_ratios: np.ndarray  # [mode] −Re(s)/|s|; NaN for a rigid-body mode (undefined)
    eigenvalues: np.ndarray  # [mode] complex first-order eigenvalue s, upper half-plane
    relative_accuracy: np.ndarray  # [mode] bound on each frequency's relative error
    shapes: np.ndarray  # [body, mode] M-normalised
    body_names: List[str]
    spring_names: List[str]
    kinetic_energy_shares: np.ndarray  # [mode, body]
    strain_energy_shares: np.ndarray  # [mode, spring]
    # [mode] the body / spring with the largest energy share; among shares equal to within
    # DOMINANT_TIE_RELATIVE (symmetric wheels) the first listed, as the CLI's table; no spring
    # for a rigid-body mode (None).
    dominant_bodies: List[str]
    dominant_springs: List[Optional[str]]

    def __len__(self) -> int:
        return len(self.frequencies_hz)

    def to_pandas(self):
        """One row per mode: frequencies, damping, the body and spring with most energy."""
        pd = _pandas()
        return pd.DataFrame(
            {
                "mode": np.arange(1, len(self) + 1),
                "frequency_hz": self.frequencies_hz,
                "damped_frequency_hz": self.damped_frequencies_hz,
                "damping_ratio": self.damping_ratios,
                "dominant_body": self.dominant_bodies,
                "dominant_spring": self.dominant_springs,
            }
        )


@dataclass(eq=False)
class Sweep(_Result):
    """Steady states over gears × engine speeds."""

    gears: List[Optional[int]]
    speeds_rpm: np.ndarray  # [rpm]
    orders: np.ndarray  # [order]
    wheels: List[str]
    speed: np.ndarray  # [gear, rpm, wheel, order] complex wheel-speed amplitude [rad/s]
    mean_speed_rad_s: np.ndarray  # [gear, rpm, wheel]
    mean_torque_nm: np.ndarray  # [gear, rpm] mean engine torque
    frequencies_hz: np.ndarray  # [rpm, order]

    @property
    def amplitudes(self) -> np.ndarray:
        """``|speed|`` [rad/s], ``[gear, rpm, wheel, order]``."""
        return np.abs(self.speed)

    def amplitude(self, wheel: str, order: float) -> np.ndarray:
        """One wheel's amplitude at one engine order [rad/s], ``[gear, rpm]``."""
        return np.abs(self.speed[:, :, _index(self.wheels, wheel, "wheel"), _order_index(self.orders, order)])

    def to_pandas(self):
        """Long format: one row per gear × rpm × wheel × order."""
        pd = _pandas()
        g, r, w, o = self.speed.shape
        gi, ri, wi, oi = np.meshgrid(np.arange(g), np.arange(r), np.arange(w), np.arange(o), indexing="ij")
        gears = np.array([-1 if x is None else x for x in self.gears])
        v = self.speed.ravel()
        return pd.DataFrame(
            {
                "gear": gears[gi.ravel()],
                "speed_rpm": self.speeds_rpm[ri.ravel()],
                "wheel": np.array(self.wheels, dtype=object)[wi.ravel()],
                "order": self.orders[oi.ravel()],
                "frequency_hz": self.frequencies_hz[ri.ravel(), oi.ravel()],
                "amplitude_rad_s": np.abs(v),
                "phase_deg": np.degrees(np.angle(v)),
            }
        )


@dataclass(eq=False)
class SteadyState(_Result):
    """The steady state at one engine speed in one gear."""

    gear: Optional[int]
    speed_rpm: float
    mean_torque_nm: float
    orders: np.ndarray  # [order]
    frequencies_hz: np.ndarray  # [order]
    wheels: List[str]
    speed: np.ndarray  # [wheel, order] complex wheel-speed amplitude [rad/s]
    mean_speed_rad_s: np.ndarray  # [wheel]

    @classmethod
    def _from_sweep(cls, d: Dict[str, Any]) -> "SteadyState":
        rpm = float(d["speeds_rpm"][0])
        return cls(
            gear=d["gears"][0],
            speed_rpm=rpm,
            mean_torque_nm=float(d["mean_torque_nm"][0, 0]),
            orders=d["orders"],
            frequencies_hz=d["frequencies_hz"][0],
            wheels=d["wheels"],
            speed=d["speed"][0, 0],
            mean_speed_rad_s=d["mean_speed_rad_s"][0, 0],
        )

    @property
    def amplitudes(self) -> np.ndarray:
        """``|speed|`` [rad/s], ``[wheel, order]``."""
        return np.abs(self.speed)

    def amplitude(self, wheel: str, order: float) -> float:
        """Wheel ``wheel``'s speed amplitude at engine ``order`` [rad/s] (the CLI's
        ``spectrum``'s ``amplitude_rad_s``)."""
        return float(abs(self.speed[_index(self.wheels, wheel, "wheel"), _order_index(self.orders, order)]))

    def phase_deg(self, wheel: str, order: float) -> float:
        """Its phase [deg], t = 0 at the first firing cylinder's top dead centre."""
        z = self.speed[_index(self.wheels, wheel, "wheel"), _order_index(self.orders, order)]
        return float(np.degrees(np.angle(z)))

    def to_pandas(self):
        """One row per wheel × order."""
        pd = _pandas()
        w, o = self.speed.shape
        wi, oi = np.meshgrid(np.arange(w), np.arange(o), indexing="ij")
        v = self.speed.ravel()
        return pd.DataFrame(
            {
                "wheel": np.array(self.wheels, dtype=object)[wi.ravel()],
                "order": self.orders[oi.ravel()],
                "frequency_hz": self.frequencies_hz[oi.ravel()],
                "amplitude_rad_s": np.abs(v),
                "phase_deg": np.degrees(np.angle(v)),
            }
        )


@dataclass(eq=False)
class Simulation(_Result):
    """A time integration: every wheel's angle and speed, and what the sensor reports."""

    gear: Optional[int]
    times_s: np.ndarray  # [t]
    engine_rpm: np.ndarray  # [t]
    wheels: List[str]
    speed_rad_s: np.ndarray  # [wheel, t] mean included
    angle_rad: np.ndarray  # [wheel, t] mean rotation included
    step_s: float
    sensor_times_s: Optional[np.ndarray] = None  # [report] with sensor=(teeth, rate)
    sensor_speed_rad_s: Optional[np.ndarray] = None  # [wheel, report]

    def to_pandas(self):
        """One column per wheel's speed, indexed by time."""
        pd = _pandas()
        columns = {"engine_rpm": self.engine_rpm}
        columns.update({f"{w}_speed_rad_s": self.speed_rad_s[i] for i, w in enumerate(self.wheels)})
        return pd.DataFrame(columns, index=pd.Index(self.times_s, name="time_s"))


@dataclass(eq=False)
class SearchPattern(_Result):
    """Every disturbance above the threshold, as columns (one entry per disturbance), and
    the free speed bands per gear."""

    gears: List[Optional[int]]
    speeds_rpm: np.ndarray
    wheels: List[str]
    band_hz: Tuple[float, float]
    threshold_rad_s: float
    gear: np.ndarray  # [disturbance] 0 for a driveline without gearbox
    speed_rpm: np.ndarray
    order: np.ndarray
    frequency_hz: np.ndarray
    sensor_frequency_hz: np.ndarray
    sensor_gain: np.ndarray
    source: List[str]  # "engine", "cardan k10", "gear_mesh k8", "nonuniformity 1", "tooth_pitch 3"
    nearest_mode: np.ndarray
    in_band: np.ndarray
    resonance: np.ndarray
    amplitudes_rad_s: np.ndarray  # [disturbance, wheel] sensor-seen
    free_bands: List[Tuple[Optional[int], float, float]]  # (gear, from_rpm, to_rpm)

    def __len__(self) -> int:
        return len(self.order)

    def to_pandas(self):
        """One row per disturbance, one amplitude column per wheel."""
        pd = _pandas()
        columns = {
            name: getattr(self, name)
            for name in (
                "gear",
                "speed_rpm",
                "source",
                "order",
                "frequency_hz",
                "sensor_frequency_hz",
                "sensor_gain",
                "nearest_mode",
                "in_band",
                "resonance",
            )
        }
        columns.update({f"{w}_rad_s": self.amplitudes_rad_s[:, i] for i, w in enumerate(self.wheels)})
        return pd.DataFrame(columns)


@dataclass(eq=False)
class CylinderTorques(_Result):
    """Each cylinder's torque harmonic per engine order at one operating point: cylinder
    ``c``'s torque is ``Re(Σ torque_nm[c, k] e^{i 2π f_k t})`` with t = 0 at the first firing
    cylinder's top dead centre (gas and reciprocating-inertia parts)."""

    orders: np.ndarray  # [order]
    torque_nm: np.ndarray  # [cylinder, order] complex
    mean_torque_nm: float


@dataclass(eq=False)
class StateSpace(_Result):
    """``ẋ = A x + B u``, ``y = C x + D u`` in one gear: x the body angles then speeds (model
    coordinates), u the cylinder torques [N m], y the wheel-speed deviations [rad/s].
    ``scipy.signal.StateSpace(*ss)`` or ``control.ss(*ss)`` take it as it is."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    states: List[str]
    inputs: List[str]
    outputs: List[str]

    def __iter__(self):
        return iter((self.A, self.B, self.C, self.D))

    def frequency_response(self, frequency_hz: float) -> np.ndarray:
        """``C (iωI − A)⁻¹ B + D`` at one frequency, ``[output, input]``."""
        s = 2j * np.pi * frequency_hz
        n = self.A.shape[0]
        return self.C @ np.linalg.solve(s * np.eye(n) - self.A, self.B) + self.D
