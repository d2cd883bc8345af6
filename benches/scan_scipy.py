#!/usr/bin/env python3
"""The reference for `glidelab scan`'s speed: the same steady-glide equations solved with SciPy.

usage: scan_scipy.py GLIDER.toml WING M0_START:M0_STOP:N RP1_START:RP1_STOP:N OUT.csv [--cold]

For every control pair of the grid (both ends included, SI units), scipy.optimize.fsolve solves the
three steady-glide residuals of docs/model.md (x force, z force, pitch moment) in the body velocity
(v1, v3) and the pitch theta, and one CSV row is written per pair. Each solve starts from the
previous pair's solution along the row (a warm start, which helps SciPy), the row's first from a
glide at alpha = 0; with --cold every pair starts from that glide at alpha = 0 (what a script that
solves each pair on its own does). SciPy finds one glide per pair and tests no stability, so it does less than
glidelab, which finds every glide and tests each one: the comparison favours SciPy.
benches/scan_vs_scipy.sh runs both in one run.
"""
import csv
import math
import sys
import tomllib

import numpy as np
from scipy.optimize import fsolve


def grid(spec):
    a, b, n = spec.split(":")
    return np.linspace(float(a), float(b), int(n))


def main():
    glider_path, wing_name, m0_spec, rp1_spec, out = sys.argv[1:6]
    cold = "--cold" in sys.argv[6:]
    with open(glider_path, "rb") as f:
        doc = tomllib.load(f)
    env, body, wing = doc["environment"], doc["body"], doc["wings"][wing_name]
    rho, grav = env["water_density_kg_m3"], env["gravity_m_s2"]
    half_rho_s = 0.5 * rho * body["reference_area_m2"]
    m_s = body["displaced_mass_kg"] - body["movable_mass_kg"]
    m_bar = body["movable_mass_kg"]
    munk = body["added_mass_normal_kg"] - body["added_mass_axial_kg"]

    def residuals(x, m0, rp1):
        v1, v3, theta = x
        speed2 = v1 * v1 + v3 * v3
        alpha = math.atan2(v3, v1)
        q = half_rho_s * speed2
        drag = q * (wing["cd0"] + wing["cd_alpha2"] * alpha * alpha)
        lift = q * (wing["cl0"] + wing["cl_alpha"] * alpha)
        moment = q * (wing["cm0"] + wing["cm_alpha"] * alpha)
        sa, ca = math.sin(alpha), math.cos(alpha)
        st, ct = math.sin(theta), math.cos(theta)
        arm = (m_s * body["cg_offset_m"] * st
               + m_bar * (rp1 * ct + body["movable_mass_z_m"] * st)
               + m0 * (body["excess_mass_x_m_per_kg"] * m0 * ct + body["excess_mass_z_m"] * st))
        return [
            -m0 * grav * st + lift * sa - drag * ca,
            m0 * grav * ct - lift * ca - drag * sa,
            moment + munk * v1 * v3 - grav * arm,
        ]

    rows, solved = [], 0
    for m0 in grid(m0_spec):
        # A first guess: the glide at alpha = 0 (drag balances the along-track weight).
        speed = math.sqrt(abs(m0) * grav / (half_rho_s * math.hypot(wing["cd0"], wing["cl0"] + 1e-3)))
        start = [speed, 0.0, -math.copysign(0.5, m0)]
        guess = start
        for rp1 in grid(rp1_spec):
            if cold:
                guess = start
            x, info, ier, _ = fsolve(residuals, guess, args=(m0, rp1), full_output=True)
            v1, v3, theta = x
            if ier == 1 and v1 > 0.0:
                speed = math.hypot(v1, v3)
                alpha = math.atan2(v3, v1)
                glide = theta - alpha
                res = max(abs(r) for r in info["fvec"])
                rows.append([m0, rp1, speed, math.degrees(alpha), math.degrees(theta), math.degrees(glide),
                             speed * math.cos(glide), speed * math.sin(glide), res])
                guess = list(x)
                solved += 1
            else:
                rows.append([m0, rp1] + [""] * 7)
    with open(out, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["m0_kg", "rp1_m", "speed_m_s", "alpha_deg", "pitch_deg", "glide_angle_deg",
                    "horizontal_speed_m_s", "vertical_speed_m_s", "residual"])
        w.writerows(rows)
    print(f"{len(rows)} control pairs, {solved} solved, written to {out}")


if __name__ == "__main__":
    main()
