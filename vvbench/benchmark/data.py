"""Data of the benchmark (docs/benchmark.md, sections 2 and 5; paper, tables "Spacecraft data"
and "Controller tunable parameters").  SI units: kg, m, kg m^2, rad, rad/s, N m."""

from __future__ import annotations

import math
from dataclasses import replace
from types import MappingProxyType

import numpy as np

from ..lft import Parameter

# --- main body B ----------------------------------------------------------
MB_NOMINAL = 1000.0  # kg
JB_NOMINAL = np.array([[75.0, 1.0, 2.0], [1.0, 40.0, -1.0], [2.0, -1.0, 80.0]])  # kg m^2, at B, in R_b
OB_B = np.array([0.35, 1.50, 0.50])  # m, CoM B in R_b
OB_P1 = np.array([0.4, 1.4, 1.0])  # m, attachment of A1
OB_P2 = np.array([0.4, 1.4, 0.0])  # m, attachment of A2

# --- solar arrays A1, A2 (identical) --------------------------------------
MA = 43.0  # kg
JA = np.diag([17.0, 62.0, 80.0])  # kg m^2, at A, in R_a
OA_A = np.array([2.07, 0.0, 0.0])  # m, CoM A from the attachment point, in R_a
MODE_FREQUENCIES = (5.6, 19.3, 35.4)  # rad/s
MODE_DAMPING = 0.005
L_P = np.array(
    [
        [0.0, 0.0, -5.12, 0.0, 12.5, 0.0],
        [0.0, 0.0, 0.0, -3.84, 0.0, 0.0],
        [0.0, 0.0, -2.97, 0.0, 2.51, 0.0],
    ]
)  # sqrt(kg), m sqrt(kg): rows are modes
P_A1_0 = np.array([[0.0, -1.0, 0.0], [0.0, 0.0, -1.0], [1.0, 0.0, 0.0]])
P_A2_0 = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, -1.0], [-1.0, 0.0, 0.0]])
#: array i turns by theta about sign_i * x_ai
ARRAY_AXIS_SIGN = (+1.0, -1.0)

# --- the eight uncertain parameters -----------------------------------------
SPREAD = 0.2
PARAMETERS: tuple[Parameter, ...] = (
    Parameter.relative("mB", MB_NOMINAL, SPREAD, "kg", "mass of the main body"),
    Parameter.relative("JBxx", JB_NOMINAL[0, 0], SPREAD, "kg m^2", "main-body inertia, x axis"),
    Parameter.relative("JByy", JB_NOMINAL[1, 1], SPREAD, "kg m^2", "main-body inertia, y axis"),
    Parameter.relative("JBzz", JB_NOMINAL[2, 2], SPREAD, "kg m^2", "main-body inertia, z axis"),
    Parameter.relative("w1", MODE_FREQUENCIES[0], SPREAD, "rad/s", "first mode of both arrays"),
    Parameter.relative("w2", MODE_FREQUENCIES[1], SPREAD, "rad/s", "second mode of both arrays"),
    Parameter.relative("w3", MODE_FREQUENCIES[2], SPREAD, "rad/s", "third mode of both arrays"),
    # period pi: theta and theta + 180 deg give the same closed loop (docs/benchmark.md, section 2:
    # Rx(theta + pi) = Rx(theta) diag(1, -1, -1)); tests/benchmark/test_loop.py checks it on the closed loops
    Parameter("theta", 0.0, -math.pi, math.pi, "rad", "tan4", "array angle; LFT variable sigma4 = tan(theta/4)",
              period=math.pi, display_unit="deg", display_scale=180 / math.pi),
)
#: theta on one period, [-pi/2, pi/2], in the Cayley parameter tan(theta/2) itself (the realization
#: "folded", docs/benchmark.md, section 4): by the period, the same set of closed loops as the whole circle
THETA_ONE_PERIOD = replace(PARAMETERS[-1], low=-math.pi / 2, high=math.pi / 2, map="tan2",
                           description="array angle on one period; LFT variable tan(theta/2)")
PARAMETER_NAMES = tuple(p.name for p in PARAMETERS)
PARAMETERS_BY_NAME = MappingProxyType({p.name: p for p in PARAMETERS})

# --- loop (docs/benchmark.md, section 5) -------------------------------------
RW_OMEGA = 200 * math.pi  # rad/s, reaction wheels (100 Hz, damping 0.7)
RW_DAMPING = 0.7
SST_OMEGA = 16 * math.pi  # rad/s, star tracker (8 Hz)
GYRO_OMEGA = 400 * math.pi  # rad/s, gyro (200 Hz)
DELAY = 0.010  # s, 2nd-order Pade
PADE_ORDER = 2
T_EXT = np.array([0.03, 0.01, 0.02])  # N m, bound of the orbital disturbance
NOISE_SST = 1e-4  # rad sqrt(s): sqrt of the PSD 1e-8 rad^2 s
NOISE_GYRO = 1e-5  # rad / sqrt(s): sqrt of the PSD 1e-10 rad^2 / s
APE = np.array([4.0, 4.0, 20.0]) * math.pi / 180 * 1e-3  # rad
TUNING_DAMPING = 0.7  # closed-loop damping of the initial tuning
TUNING_FILTER_RATIO = 20.0  # filter frequency / bandwidth of the initial tuning

#: Controller gains per axis (Kp, Kv, w), paper table "Controller tunable parameters".
GAINS = MappingProxyType(
    {
        "initial": {
            "Kp": (429.7183, 143.2394, 57.2958),
            "Kv": (804.2055, 463.8107, 113.6789),
            "w": (14.9615, 8.6473, 14.1124),
        },
        "optimal": {
            "Kp": (430.9168, 143.2494, 57.2995),
            "Kv": (819.1336, 541.9954, 145.4465),
            "w": (13.1309, 13.4353, 2.6361),
        },
    }
)
