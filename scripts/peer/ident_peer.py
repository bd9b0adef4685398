#!/usr/bin/env python3
"""A plain numpy + scipy peer of `omnitune ident --dead-time zero` on motor-step logs, for timing
only (docs/ident.md, issue 13): reads the 5DPO-style CSV logs named on the command line, turns
pwm and encoder counts into volts and rad/s, cuts the logs at every change of a wheel's input, and
fits y = y0 + K * du * (1 - exp(-(t - t0) / tau)) to each step between two non-zero levels with
scipy's curve_fit. Prints one line per fit. Not part of the tool; run with Debian's python3."""
import sys

import numpy as np
from scipy.optimize import curve_fit


def first_order(t, K, tau, y0, du):
    return y0 + K * du * (1.0 - np.exp(-t / tau))


def main(paths):
    fits = 0
    for path in paths:
        with open(path) as f:
            header = f.readline().strip().split(",")
        data = np.loadtxt(path, delimiter=",", skiprows=1)
        col = {name.split(" ")[0]: i for i, name in enumerate(header)}
        t = data[:, col["t"]]
        vbatt = data[:, col["vbatt"]]
        for wheel in (1, 2, 3):
            u = data[:, col[f"pwm{wheel}"]] * vbatt / 1023.0
            y = data[:, col[f"o{wheel}"]] * 2.0 * np.pi / 12288.0 / 0.01
            pwm = data[:, col[f"pwm{wheel}"]]
            edges = np.flatnonzero(np.diff(pwm) != 0) + 1
            bounds = np.concatenate(([0], edges, [len(t)]))
            for k in range(1, len(bounds) - 1):
                a, b, c = bounds[k - 1], bounds[k], bounds[k + 1]
                if pwm[a] == 0 or pwm[b] == 0 or c - b < 20:
                    continue  # steps from or to zero hold the dead zone: left out, as ident does
                tt = t[b:c] - t[b]
                du = u[b] - u[a]
                y0 = np.median(y[max(a, b - 50):b])
                try:
                    p, _ = curve_fit(lambda x, K, tau: first_order(x, K, tau, y0, du), tt, y[b:c],
                                     p0=(abs(np.median(y[c - 20:c]) - y0) / max(abs(du), 1e-9), 0.1),
                                     bounds=([0.0, 1e-3], [np.inf, 10.0]))
                except RuntimeError:
                    continue
                fits += 1
                print(f"{path.split('/')[-1]} w{wheel} t={t[b]:.2f} s K={p[0]:.4f} tau={p[1]:.4f} s")
    print(f"{fits} fits")


if __name__ == "__main__":
    main(sys.argv[1:])
