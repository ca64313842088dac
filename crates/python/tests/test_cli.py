"""The Python results equal the CLI's JSON for the same inputs (one Rust computation behind
both: the tolerances are a few ulps, for numpy's `abs`/`angle` against Rust's `norm`/`arg`)."""

import numpy as np
import pytest

import wheelspeed as ws

# Two or three ulps of a double: the same number through two hypot/atan2 implementations.
ULPS = 1e-15 * 4


@pytest.mark.parametrize("vehicle,gear,rpm,load,cli_load", [
    ("a4-tdi-quattro", 4, 1750.0, None, None),
    ("a5-tfsi-quattro", 3, 2600.0, 80.0, "80Nm"),
    ("rabeih-2wd", None, 1500.0, "road", "road"),
])
def test_steady_state_equals_spectrum(cli, vehicle, gear, rpm, load, cli_load):
    args = ["spectrum", vehicle, "--rpm", rpm] + (["--gear", gear] if gear else []) + (
        ["--load", cli_load] if cli_load else [])
    if vehicle == "rabeih-2wd":
        args += ["--engine", "gm-family2-si"]
        car = ws.Car(ws.Driveline.preset(vehicle), ws.Engine.preset("gm-family2-si"))
    else:
        car = ws.Car.preset(vehicle)
    expected = cli(*args)
    ss = car.steady_state(gear, rpm, load=load)
    assert ss.mean_torque_nm == pytest.approx(expected["mean_torque_nm"], rel=ULPS)
    for wheel, rows in expected["wheels"].items():
        for row in rows:
            assert ss.amplitude(wheel, row["order"]) == pytest.approx(row["amplitude_rad_s"], rel=ULPS)
            assert ss.frequencies_hz[ss.orders == row["order"]][0] == row["frequency_hz"]
            if row["amplitude_rad_s"] > 0:
                assert ss.phase_deg(wheel, row["order"]) == pytest.approx(row["phase_deg"], abs=1e-10)


def test_modes_equal_cli(cli):
    expected = cli("modes", "a4-tdi-quattro", "--gear", 2)
    m = ws.Car.preset("a4-tdi-quattro").modes(2)
    np.testing.assert_allclose(m.frequencies_hz, expected["natural_frequencies_hz"], rtol=ULPS)
    for i, row in enumerate(expected["modes"]):
        assert m.damped_frequencies_hz[i] == pytest.approx(row["damped_frequency_hz"], rel=ULPS)
        if row["damping_ratio"] is None:
            assert np.isnan(m.damping_ratios[i])
        else:
            assert m.damping_ratios[i] == pytest.approx(row["damping_ratio"], rel=ULPS)
        shares = dict(zip(m.body_names, m.kinetic_energy_shares[i]))
        for body, share in row["kinetic_energy_share"].items():
            assert shares[body] == pytest.approx(share, rel=ULPS, abs=1e-300)


def test_tyre_model_modes_equal_cli(cli):
    expected = cli("modes", "a4-tdi-quattro-tyres", "--gear", 4)
    m = ws.Car.preset("a4-tdi-quattro-tyres").modes(4)
    np.testing.assert_allclose(m.frequencies_hz, expected["natural_frequencies_hz"], rtol=ULPS)


def test_search_pattern_equals_cli(cli):
    expected = cli("search-pattern", "a4-tdi-quattro-tyres", "--gears", "3-4", "--rpm", "1000:4000:250")
    car = ws.Car.preset("a4-tdi-quattro-tyres")
    sp = car.search_pattern([3, 4], np.arange(1000.0, 4001.0, 250.0))
    rows = expected["disturbances"]
    assert len(sp) == len(rows) > 0
    for i, row in enumerate(rows):
        assert (sp.gear[i], sp.speed_rpm[i], sp.source[i], sp.order[i]) == (
            row["gear"], row["speed_rpm"], row["source"], row["order"])
        assert sp.sensor_frequency_hz[i] == row["sensor_frequency_hz"]
        assert bool(sp.in_band[i]) == row["in_band"] and bool(sp.resonance[i]) == row["resonance"]
        for w, wheel in enumerate(sp.wheels):
            assert sp.amplitudes_rad_s[i, w] == row["amplitude_rad_s"][wheel]
    assert [(g, a, b) for g, a, b in sp.free_bands] == [
        (b["gear"], b["from_rpm"], b["to_rpm"]) for b in expected["free_bands"]]


def test_simulation_equals_cli(cli):
    expected = cli("simulate", "a4-tdi-quattro", "--gear", 4, "--rpm", 2000, "--duration", 0.05, "--step", 2e-5)
    sim = ws.Car.preset("a4-tdi-quattro").simulate(4, 2000.0, 0.05, step_s=2e-5)
    assert len(sim.times_s) == expected["samples"]
    for i, wheel in enumerate(sim.wheels):
        row = expected["wheels"][wheel]
        assert sim.speed_rad_s[i].min() == row["min_rad_s"]
        assert sim.speed_rad_s[i].max() == row["max_rad_s"]
        assert sim.speed_rad_s[i].mean() == pytest.approx(row["mean_rad_s"], rel=1e-14)
