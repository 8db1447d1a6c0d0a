"""State layouts of the plants, defined once by name (``state[..., SixDof.V]``).

Plant states are float64 arrays shaped ``(B, N, n_columns)``: B episodes x N UAVs. Positions
are reported in the plane conventions of docs/design.md: ``X``, ``Z`` in metres with heading from
+x toward +z; ``ALT`` is altitude (up), m.
"""

from __future__ import annotations

from enum import IntEnum


class SixDof(IntEnum):
    """Columns of the 6-DOF state.

    The 12 rigid-body states of the paper's Eq. (1) (plane axes: the paper's ground frame has
    y up and z = x cross y, so its z is minus our plane z; azimuths agree), then actuator
    states, the autopilot's altitude reference, and outputs recomputed after every step.
    """

    X = 0          #: plane x, m
    ALT = 1        #: altitude y, m
    Z = 2          #: plane z, m
    V = 3          #: airspeed, m/s
    THETA = 4      #: path inclination theta, rad
    PSI_V = 5      #: path azimuth psi_V (air-relative heading), rad, from +x toward +z
    PITCH = 6      #: pitch angle (vartheta), rad
    YAW = 7        #: yaw angle psi, rad (same zero and sense as PSI_V)
    ROLL = 8       #: roll angle gamma, rad, positive = right wing down (turns toward -psi)
    OMEGA_X = 9    #: body roll rate, rad/s
    OMEGA_Y = 10   #: body yaw rate (about body up axis), rad/s
    OMEGA_Z = 11   #: body pitch rate (about body starboard axis), rad/s
    AILERON = 12   #: delta_x, rad
    RUDDER = 13    #: delta_y, rad
    ELEVATOR = 14  #: delta_z, rad
    THRUST = 15    #: P, N
    ALT_REF = 16   #: altitude the autopilot holds in the full (non-level) mode, m
    N_Z = 17       #: output: executed horizontal overload V cos(theta) dpsi_V/dt / g
    ALPHA = 18     #: output: angle of attack, rad
    BETA = 19      #: output: sideslip, rad


#: Integrated columns of the 6-DOF state (X .. THRUST).
SIX_DOF_INTEGRATED = 16


class PointMass(IntEnum):
    """Columns of the point-mass (3-DOF) state."""

    X = 0      #: plane x, m
    ALT = 1    #: altitude, m (constant: level flight)
    Z = 2      #: plane z, m
    V = 3      #: airspeed, m/s
    PSI_V = 4  #: air-relative heading, rad
    N_Z = 5    #: executed horizontal overload (first-order lag state)
