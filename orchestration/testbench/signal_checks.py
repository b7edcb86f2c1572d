"""A candidate's outputs against a socket trace, signal by signal, under the socket's tolerance
table (fmus/<socket>/tolerances.py, which states the kinds: close, angle, rotation, exact and
noise).

    comparisons = compare("sensors", trace, replay.outputs)
    failed = [c for cmp in comparisons for c in cmp.checks if c.verdict == "fail"]

A `noise` entry is statistical, two checks per signal: the candidate's error mean and its
standard deviation over the sample rows, each within Z standard errors of its declared value
(the mean's standard error sigma / sqrt(N), the standard deviation's sigma / sqrt(2 (N - 1))).
With the sensors' 50 such statistics, Z = 5 fails a correct model about once in 35 000 runs,
whatever its random numbers; a model without the declared noise or bias fails by orders of
magnitude.
"""
from __future__ import annotations

import importlib
import math
import re
from dataclasses import dataclass, field

import numpy as np

from orchestration.analysis.kpi import qconj, qmul, quat_angle, rotation_vector
from orchestration.engine.socket_trace import Trace, group_by_base
from orchestration.errors import ScenarioError

Z = 5.0            # standard errors a noise statistic may lie from its declared value
MIN_SAMPLES = 30   # fewer sample rows than this: the noise check does not apply
KINDS = ("close", "angle", "rotation", "exact", "noise")   # noise: checks "error mean", "error sigma"
_BASE = re.compile(r"^([^\[]+)")
_AXES = ("x", "y", "z")


@dataclass
class SignalCheck:
    signal: str          # an output scalar, a quaternion's base name, or "st_q_BI (about x)"
    kind: str
    verdict: str         # "pass", "fail" or "n/a"
    measured: str
    tolerance: str
    reason: str = ""     # why it failed, or why it does not apply
    samples: int = 0


@dataclass
class Comparison:
    """One output variable: its checks, and what the report plots."""
    base: str
    kind: str
    unit: str
    checks: list[SignalCheck]
    names: list[str]                    # its output scalars
    time: np.ndarray
    candidate: np.ndarray               # (rows, n)
    reference: np.ndarray
    error_time: np.ndarray
    error: np.ndarray                   # candidate - reference; noise: the candidate's error to the truth
    error_label: str
    reference_error: np.ndarray | None = None          # noise: ours, to the same truth
    band: tuple[np.ndarray, np.ndarray] | None = None  # tolerance (close) or declared mean, sigma (noise)
    columns: list[str] = field(default_factory=list)   # the error's column labels


def tolerance_table(socket: str) -> dict:
    """The socket's table, checked to name each output of its interface table once."""
    from orchestration.ssp.contract import socket as interface
    table = importlib.import_module(f"fmus.{socket}.tolerances").TOLERANCES
    outputs = [v.name for v in interface(socket).of("output")]
    if sorted(table) != sorted(outputs):
        raise ValueError(f"fmus/{socket}/tolerances.py: entries {sorted(set(table) ^ set(outputs))} "
                         "do not match the interface's outputs")
    bad = [n for n, spec in table.items() if spec.get("kind") not in KINDS]
    if bad:
        raise ValueError(f"fmus/{socket}/tolerances.py: {bad}: kind must be one of {', '.join(KINDS)}")
    return table


def compare(socket: str, trace: Trace, outputs: dict, rows: int | None = None,
            signals=None) -> list[Comparison]:
    """The comparisons of every output variable of the table (or of the base names in
    `signals`) over the first `rows` rows of the trace (all of them by default)."""
    table = tolerance_table(socket)
    rows = len(trace.time) if rows is None else rows
    out = []
    for base, spec in table.items():
        if signals is not None and base not in signals:
            continue
        names = [n for n in trace.outputs if _BASE.match(n)[1] == base]
        if not names:   # recorded from another FMU in the socket: no reference
            raise ScenarioError(f"{trace.path} has no output {base}: not a trace of our {socket}")
        ref = np.column_stack([trace.outputs[n][:rows].astype(float) for n in names])
        cand = np.column_stack([np.asarray(outputs[n], float)[:rows] if n in outputs
                                else np.full(rows, np.nan) for n in names])
        unit = trace.units[names[0]]
        t = trace.time[:rows]
        if spec["kind"] == "noise":
            out.append(_noise(base, spec, names, unit, trace, rows, cand, ref))
        elif spec["kind"] == "rotation":
            out.append(_rotation(base, spec, names, unit, t, cand, ref))
        else:
            out.append(_pointwise(base, spec, names, unit, t, cand, ref))
        missing = [n for n in names if n not in outputs]
        if missing:
            for c in out[-1].checks:
                if c.signal in missing or c.signal not in names:   # a derived check needs them all
                    c.verdict, c.reason = "fail", f"the FMU has no output {', '.join(missing)}"
    return out


def failures(comparisons) -> list[SignalCheck]:
    return [c for cmp in comparisons for c in cmp.checks if c.verdict == "fail"]


# ---------------------------------------------------------------------------- deterministic
def _pointwise(base, spec, names, unit, t, cand, ref) -> Comparison:
    kind = spec["kind"]
    err = cand - ref
    if kind == "exact":
        tol = np.zeros_like(ref)
        text = "equal"
    else:
        if kind == "angle":
            err = (err + math.pi) % (2.0 * math.pi) - math.pi
        tol = spec.get("abs", 0.0) + spec.get("rel", 0.0) * np.abs(ref)
        text = f"|diff| <= {spec.get('abs', 0.0):.3g}" + (f" + {spec['rel']:.3g} |ref|" if spec.get("rel") else "")
        if kind == "angle":
            text += " (mod 2 pi)"
    checks = []
    for j, name in enumerate(names):
        e, tl = np.abs(err[:, j]), tol[:, j]
        bad = ~(e <= tl)
        n = len(e)
        if kind == "exact":
            measured = f"{int(bad.sum())} of {n} rows differ"
            reason = "" if not bad.any() else (
                f"first at t = {t[bad][0]:g} s: {_value(cand[bad, j][0])} where the trace has "
                f"{_value(ref[bad, j][0])}")
        else:
            worst = int(np.argmax(np.where(np.isfinite(e), e, np.inf))) if n else 0
            measured = f"max |diff| {e[worst]:.3g} {unit} at t = {t[worst]:g} s" if n else "no rows"
            reason = "" if not bad.any() else (
                f"{int(bad.sum())} of {n} rows outside, first at t = {t[bad][0]:g} s "
                f"(|diff| {e[bad][0]:.3g} {unit} > {tl[bad][0]:.3g})")
        checks.append(SignalCheck(name, kind, "fail" if bad.any() else "pass", measured,
                                  text, reason, n))
    return Comparison(base, kind, unit, checks, names, t, cand, ref, t, err, f"candidate - trace ({unit or '1'})",
                      band=(-tol, tol) if kind != "exact" else None, columns=names)


def _rotation(base, spec, names, unit, t, cand, ref) -> Comparison:
    angle = quat_angle(qmul(cand, qconj(ref)))
    tol = float(spec["angle"])
    bad = ~(angle <= tol)
    n = len(angle)
    worst = int(np.argmax(np.where(np.isfinite(angle), angle, np.inf))) if n else 0
    check = SignalCheck(base, "rotation", "fail" if bad.any() else "pass",
                        f"max angle {angle[worst]:.3g} rad at t = {t[worst]:g} s" if n else "no rows",
                        f"angle to the trace's <= {tol:.3g} rad",
                        "" if not bad.any() else f"{int(bad.sum())} of {n} rows outside, first at "
                                                 f"t = {t[bad][0]:g} s ({angle[bad][0]:.3g} rad)", n)
    return Comparison(base, "rotation", unit, [check], names, t, cand, ref, t, angle[:, None],
                      "rotation angle to the trace (rad)", band=(np.zeros(n), np.full(n, tol)),
                      columns=[base])


def _value(x) -> str:
    return f"{x:g}" if math.isfinite(x) else str(x)


# ---------------------------------------------------------------------------- statistical
def _noise(base, spec, names, unit, trace: Trace, rows, cand, ref) -> Comparison:
    p = group_by_base(trace.parameters)
    u = group_by_base({n: c[:rows].astype(float) for n, c in trace.inputs.items()})
    truth = spec["truth"]
    truth = u[truth] if isinstance(truth, str) else truth(u, p)
    truth = truth[:, None] if truth.ndim == 1 else truth
    rows_used = _sample_rows(trace, rows, p[spec["period"]])
    if "fault" in spec:
        rows_used &= u[spec["fault"]] == 0
    when = spec.get("when")
    if when is not None:
        rows_used &= trace.outputs[when][:rows].astype(bool)
    how = spec.get("error", "difference")
    err, ref_err = _error(how, cand, truth), _error(how, ref, truth)
    columns = [f"{base} (about {a})" for a in _AXES] if how == "rotation" else names
    unit = "rad" if how == "rotation" else "" if how == "relative" else unit
    mean, sigma = _per_column(spec["mean"], p, len(columns)), _per_column(spec["sigma"], p, len(columns))
    checks = []
    for j, name in enumerate(columns):
        sel = rows_used & np.isfinite(ref_err[:, j])   # the relative error needs a lit cell
        checks += _statistics(name, err[sel, j], mean[j], sigma[j], unit, spec,
                              f"{when} is never true in the trace" if when and not rows_used.any()
                              else None, how)
    t = trace.time[:rows]
    return Comparison(base, "noise", unit, checks, names, t, cand, ref, t[rows_used], err[rows_used],
                      f"{'relative error' if how == 'relative' else 'error'} to the truth"
                      + (f" ({unit})" if unit else ""),
                      reference_error=ref_err[rows_used], band=(np.array(mean), np.array(sigma)),
                      columns=columns)


def _sample_rows(trace: Trace, rows: int, period: float) -> np.ndarray:
    """The steps [t, t + h) that hold a sample instant t0 + k T (the sensor's clock: an
    instant within 1e-6 T of t + h belongs to the next step)."""
    t, h, t0 = trace.time[:rows], trace.step_size[:rows], trace.time[0]
    first = np.ceil((t - t0) / period - 1e-6)
    return (h > 0) & (first < (t + h - t0) / period - 1e-6)


def _error(how: str, x: np.ndarray, truth: np.ndarray) -> np.ndarray:
    if how == "rotation":
        return rotation_vector(qmul(x, qconj(truth)))
    if how == "relative":
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(truth > 0.0, x / truth - 1.0, np.nan)
    return x - truth


def _per_column(value, p, n) -> list[float]:
    v = value(p) if callable(value) else value
    return [float(x) for x in v] if isinstance(v, (list, tuple, np.ndarray)) else [float(v)] * n


def _statistics(name, e, mu, sigma, unit, spec, not_applicable, how) -> list[SignalCheck]:
    """Two checks: the error's mean against the declared mean (a bias), its standard
    deviation against the declared sigma (the noise)."""
    n = len(e)
    u = f" {unit}" if unit else ""
    source = {k: f" (from {v})" for k, v in spec.get("declared", {}).items()}
    if n < MIN_SAMPLES and not not_applicable:
        not_applicable = f"{n} sample rows" + (" with a positive truth" if how == "relative" else "") \
            + f", fewer than {MIN_SAMPLES}"
    if not_applicable:
        return [SignalCheck(name, kind, "n/a", f"{n} samples", f"{value:.3g}{u}", not_applicable, n)
                for kind, value in (("error mean", mu), ("error sigma", sigma))]
    if not np.all(np.isfinite(e)):
        bad = f"{int((~np.isfinite(e)).sum())} non-finite values"
        return [SignalCheck(name, kind, "fail", bad, "", "the output is not finite where the truth is", n)
                for kind in ("error mean", "error sigma")]
    m, s = float(np.mean(e)), float(np.std(e, ddof=1))
    mean_tol, sigma_tol = Z * sigma / math.sqrt(n), Z * sigma / math.sqrt(2.0 * (n - 1))
    mean_ok, sigma_ok = abs(m - mu) <= mean_tol, abs(s - sigma) <= sigma_tol
    return [
        SignalCheck(name, "error mean", "pass" if mean_ok else "fail", f"{m:.3g}{u} ({n} samples)",
                    f"{mu:.3g} ± {mean_tol:.2g}{u}",
                    "" if mean_ok else f"error mean {m:.3g}{u}, declared {mu:.3g}{u}"
                    + (": the output has no bias" if m == 0.0 else "") + source.get("mean", ""), n),
        SignalCheck(name, "error sigma", "pass" if sigma_ok else "fail", f"{s:.3g}{u} ({n} samples)",
                    f"{sigma:.3g} ± {sigma_tol:.2g}{u}",
                    "" if sigma_ok else f"error sigma {s:.3g}{u}, declared {sigma:.3g}{u}"
                    + (": the output carries no noise" if s == 0.0 else "") + source.get("sigma", ""), n),
    ]
