"""International Standard Atmosphere (ISA, ICAO Doc 7488), troposphere 0-11 km.

``isa_density`` is written with plain arithmetic so the same source serves numpy arrays and,
compiled by numba, the plant kernels (one source per formula).
"""

from __future__ import annotations

from numba import njit

SEA_LEVEL_TEMPERATURE_K = 288.15
SEA_LEVEL_PRESSURE_PA = 101325.0
LAPSE_RATE_K_PER_M = 0.0065
GAS_CONSTANT_J_PER_KG_K = 287.053
GRAVITY_MPS2 = 9.80665
#: Exponent g / (R * L) of the troposphere pressure law.
_PRESSURE_EXPONENT = GRAVITY_MPS2 / (GAS_CONSTANT_J_PER_KG_K * LAPSE_RATE_K_PER_M)
TROPOPAUSE_M = 11000.0


def isa_temperature(altitude_m):
    """Temperature, K, at geopotential altitude ``altitude_m`` (0-11 km; scalar or array)."""
    return SEA_LEVEL_TEMPERATURE_K - LAPSE_RATE_K_PER_M * altitude_m


def isa_pressure(altitude_m):
    """Static pressure, Pa (0-11 km; scalar or array)."""
    return SEA_LEVEL_PRESSURE_PA * (isa_temperature(altitude_m) / SEA_LEVEL_TEMPERATURE_K) ** \
        _PRESSURE_EXPONENT


def isa_density(altitude_m):
    """Air density, kg/m^3, from the ideal-gas law (0-11 km; scalar or array)."""
    temperature = SEA_LEVEL_TEMPERATURE_K - LAPSE_RATE_K_PER_M * altitude_m
    pressure = SEA_LEVEL_PRESSURE_PA * (temperature / SEA_LEVEL_TEMPERATURE_K) ** \
        _PRESSURE_EXPONENT
    return pressure / (GAS_CONSTANT_J_PER_KG_K * temperature)


isa_density_jit = njit(cache=True, inline="always")(isa_density)
