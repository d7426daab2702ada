"""ControlledConverter on its own (the machine controllers drive it in
tests/blocks/machines/): the dq voltage commands limited to the converter's
modulation of the bus, the bus current from the dq power through the
efficiency in both directions."""

import math

import pytest

from helpers import Slave, fmu_named


@pytest.fixture(scope="module")
def converter():
    return fmu_named("ControlledConverter")


def test_the_converter_balances_power_in_both_directions(converter):
    k = Slave(converter).initialize({"vqs.command": 250.0, "vds.command": -120.0,
                                                      "iqs": 200.0, "ids": -40.0})
    p = 1.5 * (250.0 * 200.0 + 120.0 * 40.0)
    assert k.get("bus.current") * 600.0 == pytest.approx(p / 0.97, rel=1e-12)
    k.set({"iqs": -200.0, "ids": 40.0})
    assert k.get("bus.current") * 600.0 == pytest.approx(-0.97 * p, rel=1e-12)
    assert k.get("power.loss") == pytest.approx(0.03 * p, rel=1e-9)
    k.set({"vqs.command": 500.0, "vds.command": 0.0})
    assert k.get("saturated") and k.get("vqs") == pytest.approx(0.95 * 600 / math.sqrt(3), rel=1e-12)
    k.free()
