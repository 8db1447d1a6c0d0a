"""ISA against the published standard-atmosphere table (ICAO Doc 7488 / US Std Atm 1976)."""

import numpy as np
import pytest

from uav_coop_env.common.atmosphere import (
    isa_density,
    isa_density_jit,
    isa_pressure,
    isa_temperature,
)


@pytest.mark.parametrize(("h", "t", "p", "rho"), [
    (0.0, 288.15, 101325.0, 1.2250),
    (1000.0, 281.65, 89874.6, 1.1117),
    (5000.0, 255.65, 54019.9, 0.73612),
    (11000.0, 216.65, 22632.1, 0.36392),
])
def test_isa_table(h, t, p, rho):
    assert isa_temperature(h) == pytest.approx(t, abs=0.01)
    assert isa_pressure(h) == pytest.approx(p, rel=2e-5)
    assert isa_density(h) == pytest.approx(rho, rel=2e-4)
    assert isa_density_jit(h) == pytest.approx(isa_density(h), rel=1e-15)


def test_isa_vectorised():
    h = np.array([0.0, 1000.0, 5000.0])
    np.testing.assert_allclose(isa_density(h), [isa_density(v) for v in h])
