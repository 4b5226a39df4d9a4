"""A 50-digit evaluation of the input sensitivity, straight from docs/benchmark.md, sections 3 and 5.

The reference for the exactness tests where double precision itself is the
question: it uses mpmath for every operation (DCMs, the array model, the
inverse of D_SC, the loop), so its result is exact to far below 1e-16.
"""

import mpmath as mp
import numpy as np

from vvbench.benchmark import data
from vvbench.mechanics import tau

mp.mp.dps = 50


def M(a):
    return mp.matrix([[mp.mpf(x) for x in row] for row in np.asarray(a)])


def rx(t):
    c, s = mp.cos(t), mp.sin(t)
    return mp.matrix([[1,0,0],[0,c,-s],[0,s,c]])


def S_mp(v, w, gains):
    """Input sensitivity (3x3 complex) at physical values ``v``, frequency ``w`` (rad/s)."""
    s = mp.mpc(0, w)
    J = data.JB_NOMINAL.copy(); J[0,0],J[1,1],J[2,2]=v["JBxx"],v["JByy"],v["JBzz"]
    D = mp.zeros(6,6)
    for i in range(3): D[i,i] = mp.mpf(v["mB"])
    for i in range(3):
        for j in range(3): D[3+i,3+j] = mp.mpf(J[i,j])
    # array model
    DP = M(tau(data.OA_A).T) * M(np.block([[data.MA*np.eye(3), np.zeros((3,3))],[np.zeros((3,3)), data.JA]])) * M(tau(data.OA_A))
    L = M(data.L_P)
    MP = DP - L.T*L
    for j, wj in enumerate((v["w1"], v["w2"], v["w3"])):
        wj = mp.mpf(wj); xi = mp.mpf(data.MODE_DAMPING)
        phi = (2*xi*wj*s + wj**2)/(s**2 + 2*xi*wj*s + wj**2)
        l = L[j,:]
        MP += phi * (l.T*l)
    for P0, r, sg in zip((data.P_A1_0, data.P_A2_0), (data.OB_P1, data.OB_P2), data.ARRAY_AXIS_SIGN):
        P = M(P0) * rx(sg*mp.mpf(v["theta"]))
        R6 = mp.zeros(6,6)
        for i in range(3):
            for j in range(3): R6[i,j]=P[i,j]; R6[3+i,3+j]=P[i,j]
        T = M(tau(r - data.OB_B))
        D += T.T*R6*MP*R6.T*T
    G = mp.inverse(D)
    Gr = mp.matrix([[G[3+i,3+j] for j in range(3)] for i in range(3)])
    wn, z = mp.mpf(data.RW_OMEGA), mp.mpf(data.RW_DAMPING)
    x = s*mp.mpf(data.DELAY)
    act = wn**2/(s**2+2*z*wn*s+wn**2) * (1 - x/2 + x**2/12)/(1 + x/2 + x**2/12)
    sst = mp.mpf(data.SST_OMEGA)/(s+mp.mpf(data.SST_OMEGA)); gy = mp.mpf(data.GYRO_OMEGA)/(s+mp.mpf(data.GYRO_OMEGA))
    Lg = mp.zeros(3,3)
    for i in range(3):
        F = mp.mpf(gains.w[i])/(s+mp.mpf(gains.w[i]))
        for j in range(3):
            Lg[i,j] = act*F*(mp.mpf(gains.Kp[i])*sst*Gr[i,j]/s**2 + mp.mpf(gains.Kv[i])*gy*Gr[i,j]/s)
    return np.array((mp.inverse(mp.eye(3)+Lg)).tolist(), dtype=complex)
