"""How a sensor-suite FMU's outputs are compared with a recorded trace of ours (`adcs-cosim
test-fmu sensors`, orchestration/testbench/signal_checks.py): one entry per output of interface.py.

Noisy outputs are never compared value by value (another noise generator draws other numbers
with the same statistics). Kind `noise` compares the candidate's measurement error, its output
against the truth it was given, with the noise the trace's parameters declare:
  truth    the input holding the truth, or f(inputs, parameters) -> the noise-free output
  error    "difference" (output - truth, the default), "relative" (output / truth - 1 where
           the truth is positive) or "rotation" (the rotation vector of q_out (x) q_truth^-1,
           body axes)
  mean     the declared error mean, sigma its standard deviation: a number or
           f(parameters) -> a number or one per element; `declared` names the parameters
           each comes from
  period   the sample-period parameter: only the steps that take a sample count
  fault    the fault-code input: only the rows where it is 0 (nominal) count
  when     a Boolean output: only the rows where the trace's is true count
Inputs and parameters reach the functions by base name (vectors as arrays, rows by time).
The flags are compared exactly. The modelled errors assumed here are the defaults' (no scale
factor, misalignment, quantisation or magnetorquer coupling).
"""
import math

import numpy as np

DEG_H = math.pi / 180.0 / 3600.0   # rad/s per deg/h
NT = 1e-9                          # T per nT
ARCSEC = math.pi / 180.0 / 3600.0  # rad per arcsec


def css_currents(u, p):
    """The six currents without noise: max(0, n_j . sun_B) illumination inside the field of view."""
    c = u["sun_B"] @ np.asarray(p["css_normals_B"], float).T
    lit = (c > 0.0) & (c >= math.cos(math.radians(p["css_fov_deg"])))
    return np.where(lit, c * u["illumination"][:, None], 0.0)


def gyro_sigma(p):
    """White noise per sample and angle random walk over one sample period."""
    return math.hypot(p["gyro_noise_deg_h"] * DEG_H, p["gyro_arw"] / math.sqrt(p["gyro_period"]))


def st_sigma(p):
    """Per body axis: sigma_cross across the boresight e, sigma_about along it."""
    e = np.asarray(p["st_boresight_B"], float)
    e = e / np.linalg.norm(e)
    cross, about = p["st_noise_cross_arcsec"] * ARCSEC, p["st_noise_about_arcsec"] * ARCSEC
    return list(np.sqrt(cross ** 2 * (1.0 - e ** 2) + about ** 2 * e ** 2))


TOLERANCES = {
    "gyro_w_B": {"kind": "noise", "truth": "w_BI_B", "period": "gyro_period", "fault": "gyro_fault",
                 "mean": lambda p: [b * DEG_H for b in p["gyro_bias_deg_h"]], "sigma": gyro_sigma,
                 "declared": {"mean": "gyro_bias_deg_h", "sigma": "gyro_noise_deg_h, gyro_arw, gyro_period"}},
    "mag_B_B": {"kind": "noise", "truth": "B_B", "period": "mag_period", "fault": "mag_fault",
                "mean": lambda p: [b * NT for b in p["mag_bias_nT"]], "sigma": lambda p: p["mag_noise_nT"] * NT,
                "declared": {"mean": "mag_bias_nT", "sigma": "mag_noise_nT"}},
    "css_I": {"kind": "noise", "truth": css_currents, "error": "relative", "period": "css_period",
              "fault": "css_fault", "mean": 0.0, "sigma": lambda p: p["css_noise"],
              "declared": {"sigma": "css_noise"}},
    "gnss_r_I": {"kind": "noise", "truth": "r_I", "period": "gnss_period", "fault": "gnss_fault",
                 "when": "gnss_valid", "mean": 0.0, "sigma": lambda p: p["gnss_pos_noise"],
                 "declared": {"sigma": "gnss_pos_noise"}},
    "gnss_v_I": {"kind": "noise", "truth": "v_I", "period": "gnss_period", "fault": "gnss_fault",
                 "when": "gnss_valid", "mean": 0.0, "sigma": lambda p: p["gnss_vel_noise"],
                 "declared": {"sigma": "gnss_vel_noise"}},
    "gnss_valid": {"kind": "exact"},
    "tach_w_wheel": {"kind": "noise", "truth": "w_wheel", "period": "tach_period", "fault": "tach_fault",
                     "mean": 0.0, "sigma": lambda p: p["tach_noise"], "declared": {"sigma": "tach_noise"}},
    "st_q_BI": {"kind": "noise", "truth": "q_BI", "error": "rotation", "period": "st_period",
                "fault": "st_fault", "when": "st_valid", "mean": 0.0, "sigma": st_sigma,
                "declared": {"sigma": "st_noise_cross_arcsec, st_noise_about_arcsec, st_boresight_B"}},
    "st_valid": {"kind": "exact"},
}
