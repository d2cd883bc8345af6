"""gliderflight 1.2.0 on the Slocum comet (tests/data/slocum-comet), its example settings: the steady
fit of Cd0 and mg, the combined fit of Cd0, mg and ah on the depth rate and the ADCP speed (weights
0.5 and 0.5) with gliderflight's own defaults and with its minimiser run to convergence, and with
--dynamic the dynamic fit (k1 0.2, k2 0.98). Prints one line per fit: name, seconds, values, cost.

Used by benches/flight_vs_gliderflight.sh; needs `pip install gliderflight==1.2.0 numpy scipy`.
"""

import sys
import time

import gliderflight
import numpy as np
from gliderflight.gliderflight import REFERENCE_VALUES
from scipy.optimize import fmin

DATA = sys.argv[1]
NAMES = ("Cd0", "mg", "ah")


def model(kind=gliderflight.SteadyStateCalibrate):
    t, p, pitch, drive, density, u_adcp = np.load(DATA)
    gm = kind(rho0=1004)
    gm.define(ah=3.8, Cd1=10.5)
    if kind is gliderflight.DynamicCalibrate:
        gm.define(k1=0.2, k2=0.98)
    gm.set_input_data(
        time=t, pressure=p, pitch=pitch, buoyancy_change=drive, density=density, U_relative=u_adcp
    )
    gm.OR(p * 10 < 10)
    gm.OR(p * 10 > 35)
    gm.define(Cd0=0.15, mg=70, Vg=70 / 1004)
    return gm


def show(name, seconds, values, cost):
    text = " ".join(f"{k} {v:.7g}" for k, v in values.items())
    print(f"{name}\t{seconds:.2f}\t{text}\tcost {cost:.8g}")


def combined_cost(gm, values):
    scaled = [values[n] / REFERENCE_VALUES[n] for n in NAMES]
    return gm.cost_function(scaled, NAMES, ("dhdt", "U_relative"), (0.5, 0.5), False)


gm = model()
t0 = time.perf_counter()
r = gm.calibrate("Cd0", "mg")
show("gliderflight steady", time.perf_counter() - t0, {k: r[k] for k in ("Cd0", "mg")}, float("nan"))

gm = model()
t0 = time.perf_counter()
r = gm.calibrate(*NAMES, constraints=("dhdt", "U_relative"), weights=(0.5, 0.5))
values = {k: r[k] for k in NAMES}
show("gliderflight combined (defaults)", time.perf_counter() - t0, values, combined_cost(model(), values))

gm = model()
t0 = time.perf_counter()
start = [v / REFERENCE_VALUES[n] for v, n in zip((0.15, 70.0, 3.8), NAMES)]
args = (NAMES, ("dhdt", "U_relative"), (0.5, 0.5), False)
x, cost, _, _, _ = fmin(gm.cost_function, start, args=args, xtol=1e-9, ftol=1e-14,
                        maxiter=20000, maxfun=40000, disp=False, full_output=True)
values = {n: v * REFERENCE_VALUES[n] for v, n in zip(x, NAMES)}
show("gliderflight combined (converged)", time.perf_counter() - t0, values, cost)

if "--dynamic" in sys.argv:
    gm = model(gliderflight.DynamicCalibrate)
    t0 = time.perf_counter()
    r = gm.calibrate("Cd0", "mg")
    show("gliderflight dynamic", time.perf_counter() - t0, {k: r[k] for k in ("Cd0", "mg")}, float("nan"))
