"""Physics and invariants through the Python API: independent routes agree, pickles
round-trip, errors are clear, computations release the GIL."""

import doctest
import pickle
import threading

import numpy as np
import pytest

import wheelspeed as ws


@pytest.fixture(scope="module")
def car():
    return ws.Car.preset("a4-tdi-quattro")


def test_module_doc_examples_run():
    for module, examples in ((ws, 3), (ws.tolerance, 5)):
        failures, tried = doctest.testmod(module, verbose=False)
        assert tried >= examples and failures == 0, module.__name__


def test_state_space_poles_are_the_damped_modes(car):
    """numpy's dense eig of the first-order A against the modal crate's damped modes (its
    own QEP route): the backward error of a 38 × 38 eig, ‖A‖ ε ≈ 1e-9 relative to the
    smallest |s| here."""
    ss = car.state_space(4)
    m = car.modes(4)
    poles = np.linalg.eigvals(ss.A)
    upper = np.sort_complex(poles[poles.imag > 0])
    expected = np.sort_complex(m.eigenvalues[m.eigenvalues.imag > 0])
    assert len(upper) == len(expected)
    np.testing.assert_allclose(upper, expected, rtol=1e-7)


def test_state_space_response_is_the_steady_state(car):
    """The steady state's wheel speed per order is the state-space frequency response to the
    cylinder torques, G(iω) u: a dense numpy solve of the first-order system against the
    tree harmonic solver of the second-order one. Tolerance: the dense solve's condition
    (‖A‖‖(iωI − A)⁻¹‖ ≲ 1e6 near the lightly damped modes) times ε."""
    ss = car.state_space(3)
    steady = car.steady_state(3, 2000.0, load=70.0)
    torques = car.cylinder_torques(3, 2000.0, load=70.0)
    np.testing.assert_array_equal(torques.orders, steady.orders)
    assert torques.mean_torque_nm == pytest.approx(steady.mean_torque_nm, rel=1e-12)
    for k, f in enumerate(steady.frequencies_hz):
        predicted = ss.frequency_response(f) @ torques.torque_nm[:, k]
        np.testing.assert_allclose(predicted, steady.speed[:, k], rtol=1e-8, atol=1e-10 * abs(steady.speed).max())


def test_sweep_equals_points(car):
    rpms = [1200.0, 2100.0, 3300.0]
    sweep = car.sweep([2, 5], rpms)
    assert sweep.speed.shape == (2, 3, 4, len(sweep.orders))
    for gi, gear in enumerate([2, 5]):
        for ri, rpm in enumerate(rpms):
            point = car.steady_state(gear, rpm)
            np.testing.assert_array_equal(sweep.speed[gi, ri], point.speed)
            assert sweep.mean_torque_nm[gi, ri] == point.mean_torque_nm
    np.testing.assert_array_equal(sweep.amplitude("front_right", 2.0), np.abs(sweep.speed[:, :, 3, 3]))


def test_loads(car):
    preset = car.steady_state(4, 2000.0)
    torque = car.steady_state(4, 2000.0, load=60.0)
    assert torque.mean_torque_nm == pytest.approx(60.0, rel=1e-6)
    same = car.steady_state(4, 2000.0, load={"mean_torque_nm": 60.0})
    np.testing.assert_array_equal(same.speed, torque.speed)
    road = car.steady_state(4, 2000.0, load="road")
    assert 0 < road.mean_torque_nm < preset.mean_torque_nm


def test_pickles_round_trip(car):
    for obj in (car.driveline, car.engine):
        back = pickle.loads(pickle.dumps(obj))
        assert back == obj and back.to_ron() == obj.to_ron()
    back = pickle.loads(pickle.dumps(car))
    assert isinstance(back, ws.Car)
    np.testing.assert_array_equal(back.steady_state(4, 1750.0).speed, car.steady_state(4, 1750.0).speed)
    for result in (car.modes(4), car.sweep(None, [1500.0, 2500.0]), car.search_pattern(4, [1500.0, 2500.0])):
        again = pickle.loads(pickle.dumps(result))
        for key, value in result.to_dict().items():
            assert again.to_dict()[key] == value


def test_ron_round_trip_is_the_same_model(car):
    line = ws.Driveline.from_ron(car.driveline.to_ron())
    other = ws.Car(line, ws.Engine.from_ron(car.engine.to_ron()))
    np.testing.assert_array_equal(other.modes(4).frequencies_hz, car.modes(4).frequencies_hz)


def test_errors_carry_the_rust_message(car):
    with pytest.raises(ws.WheelspeedError, match="not a bundled vehicle preset: choose one of .*a4-tdi-quattro"):
        ws.Car.preset("a4-tdi")
    with pytest.raises(ws.WheelspeedError, match=r"vehicle.ron:1:\d+: "):
        ws.Driveline.from_ron("(name: 3)", origin="vehicle.ron")
    with pytest.raises(ws.WheelspeedError, match="load=.*give None"):
        car.steady_state(4, 2000.0, load="full")
    with pytest.raises(ws.WheelspeedError, match="gear"):
        car.steady_state(9, 2000.0)
    with pytest.raises(ws.WheelspeedError, match="rpm|speed"):
        car.steady_state(4, -5.0)
    with pytest.raises(ws.WheelspeedError, match="no driveline source: choose from cardan"):
        car.search_pattern(4, [2000.0], sources=["belt"])
    with pytest.raises(KeyError, match="no wheel 'left'"):
        car.steady_state(4, 2000.0).amplitude("left", 2.0)
    with pytest.raises(ws.WheelspeedError, match="names no default engine"):
        ws.Car(ws.Driveline.preset("rabeih-2wd"))
    assert issubclass(ws.WheelspeedError, ValueError)


def test_to_pandas_long_format(car):
    import pandas as pd  # installed by `cargo xtask python-test`

    frame = car.sweep([3, 4], [1500.0, 2500.0]).to_pandas()
    assert isinstance(frame, pd.DataFrame)
    assert len(frame) == 2 * 2 * 4 * 24
    row = frame[(frame.gear == 4) & (frame.speed_rpm == 2500.0) & (frame.wheel == "rear_left") & (frame.order == 2.0)]
    assert row.amplitude_rad_s.iloc[0] == car.steady_state(4, 2500.0).amplitude("rear_left", 2.0)
    assert len(car.modes(4).to_pandas()) == 19


def test_dominant_parts_are_the_first_listed_of_equal_shares():
    # The symmetric wheels of the 4WD car hold equal shares to rounding; the frame names the
    # first listed of them, as the CLI's table (modal::DOMINANT_TIE_RELATIVE), not whichever
    # the solve's last bits favour.
    m = ws.Car.preset("a4-tdi-quattro").modes(4)
    frame = m.to_pandas()
    ties = 0
    for i in range(len(m)):
        for names, shares, column in [
            (m.body_names, m.kinetic_energy_shares[i], "dominant_body"),
            (m.spring_names, m.strain_energy_shares[i], "dominant_spring"),
        ]:
            largest = shares.max()
            if largest == 0.0:  # a rigid-body mode strains no spring
                assert frame[column][i] is None
                continue
            equal = np.flatnonzero(shares >= largest - ws.DOMINANT_TIE_RELATIVE * largest)
            ties += len(equal) > 1
            assert frame[column][i] == names[equal[0]]
    assert ties > 0, "the car has symmetric wheels: some mode's largest share is shared"


def test_computations_release_the_gil(car):
    """While one thread simulates, another runs Python: the counter moves during the call
    (with the GIL held it could not)."""
    counter = [0]
    seen = {}

    def work():
        seen["before"] = counter[0]
        car.simulate(4, 2000.0, 0.3, step_s=2e-5)
        seen["after"] = counter[0]

    thread = threading.Thread(target=work)
    thread.start()
    while thread.is_alive():
        counter[0] += 1
    thread.join()
    assert seen["after"] > seen["before"]
