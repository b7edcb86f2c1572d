"""Declared dispersions (a scenario's `[montecarlo.dispersions]`) -> per-run overrides.

Each run's draws depend only on (campaign seed, run index, dispersion name): the generator of
dispersion `name` in run k is PCG64(SeedSequence([seed, k, crc32(name)])). So any run is
reproduced from (seed, k) alone, whatever order the runs execute in, and adding or removing
one dispersion leaves the draws of the others unchanged. (numpy does not promise the same
Generator streams across its versions: a campaign records the numpy version it used.)

Kinds (docs/montecarlo.md has the TOML):
- uniform_so3: a quaternion uniform on SO(3) (Haar measure): a 4-vector of independent
  N(0, 1) normalised is uniform on S^3 (Muller 1959), and S^3 covers SO(3) twice, evenly;
  the scalar part is made non-negative. Its rotation angle has density (1 - cos t)/pi on
  [0, pi]. Targeting `plant.q0` also sets `plant.att0_euler_seq = 0`, which selects q0.
- rate: magnitude from a distribution times an axis uniform on the unit sphere (or fixed).
- scale: the nominal value times independent factors; a square matrix M becomes D M D with
  D = diag(sqrt(s_k)): symmetric and positive definite stay so, and a diagonal inertia has
  its principal moments scaled by s_k exactly.
- normal / uniform: element-wise, scalars broadcast; `normal` defaults its mean to the nominal.
- seed: an integer in [0, 2^31 - 1] (an FMI Integer), e.g. for `sensors.seed`.
- event_time: moves the scenario's event N (1-based, file order) to a drawn time, and drops
  it from a run with probability 1 - `probability`. Its overrides are `events[N].time` and
  `events[N].enabled`, which montecarlo.apply_event_overrides applies to the scenario.

Scalar distributions (rate magnitude, scale factors, event times) are written
`{ uniform = [low, high] }` or `{ normal = [mean, sigma] }`; each bound may be a list (one
value per element). Values are in the target variable's unit (rpm for w0_BI_B_rpm).
"""
from __future__ import annotations

import math
import zlib
from dataclasses import dataclass, field

import numpy as np

from orchestration.analysis.kpi import quat_angle
from orchestration.errors import ScenarioError
from orchestration.names import Spelling

SEED_MAX = 2**31 - 1
_DEFAULT_TARGET = {"uniform_so3": "plant.q0", "rate": "plant.w0_BI_B_rpm", "seed": "sensors.seed"}
_OPTIONS = {
    "uniform_so3": set(),
    "rate": {"magnitude", "axis"},
    "scale": {"factor"},
    "normal": {"mean", "sigma"},
    "uniform": {"low", "high"},
    "seed": set(),
    "event_time": {"event", "time", "probability"},
}


@dataclass(frozen=True)
class Dispersion:
    name: str
    kind: str
    target: str | None          # component.variable; None for event_time
    options: dict = field(default_factory=dict)

    @property
    def needs_nominal(self) -> bool:
        return self.kind == "scale" or (self.kind == "normal" and "mean" not in self.options)


# ---------------------------------------------------------------------------- samplers
def uniform_so3(rng: np.random.Generator, n: int) -> np.ndarray:
    """(n, 4) unit quaternions (scalar last, eta >= 0), uniform on SO(3)."""
    q = rng.standard_normal((n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    return np.where(q[:, 3:4] < 0.0, -q, q)


def unit_vectors(rng: np.random.Generator, n: int) -> np.ndarray:
    """(n, 3) directions uniform on the unit sphere."""
    v = rng.standard_normal((n, 3))
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def run_generator(campaign_seed: int, run_index: int, name: str) -> np.random.Generator:
    return np.random.Generator(np.random.PCG64(
        np.random.SeedSequence([campaign_seed, run_index, zlib.crc32(name.encode())])))


# ---------------------------------------------------------------------------- parsing
def parse_dispersions(table: dict, where: str, n_events: int = 0) -> list[Dispersion]:
    if not isinstance(table, dict):
        raise ScenarioError(f"{where}: [montecarlo.dispersions] must be a table of tables")
    names = Spelling(where)
    out = []
    for name, spec in table.items():
        w = f"{where}: montecarlo.dispersions.{name}"
        if not isinstance(spec, dict) or "kind" not in spec:
            raise ScenarioError(f"{w}: expected a table with a `kind` ({', '.join(_OPTIONS)})")
        kind = spec["kind"]
        if kind not in _OPTIONS:
            raise ScenarioError(f"{w}: unknown kind {kind!r} (known: {', '.join(_OPTIONS)})")
        options = {k: v for k, v in spec.items() if k not in ("kind", "target")}
        unknown = set(options) - _OPTIONS[kind]
        if unknown:
            raise ScenarioError(f"{w}: unknown keys {sorted(unknown)} for kind {kind!r}")
        target = names.qualified(spec.get("target", _DEFAULT_TARGET.get(kind)))
        if kind == "event_time":
            if "target" in spec:
                raise ScenarioError(f"{w}: an event_time names its `event`, not a target")
        elif not isinstance(target, str) or "." not in target:
            raise ScenarioError(f"{w}: `target` must be component.variable, got {target!r}")
        d = Dispersion(name, kind, target, options)
        _check(d, w, n_events)
        out.append(d)
    return out


def _check(d: Dispersion, w: str, n_events: int):
    o = d.options
    if d.kind == "rate":
        _distribution(_need(o, "magnitude", w), w + ".magnitude")
        axis = o.get("axis", "uniform")
        if axis != "uniform" and not (_numbers(axis) and len(axis) == 3 and any(axis)):
            raise ScenarioError(f"{w}: axis must be \"uniform\" or a non-zero 3-vector, got {axis!r}")
    elif d.kind == "scale":
        _distribution(_need(o, "factor", w), w + ".factor")
    elif d.kind == "normal":
        sigma = np.asarray(_need(o, "sigma", w), float)
        if not np.all(sigma >= 0.0):
            raise ScenarioError(f"{w}: sigma must be >= 0, got {o['sigma']!r}")
    elif d.kind == "uniform":
        low, high = np.asarray(_need(o, "low", w), float), np.asarray(_need(o, "high", w), float)
        if not np.all(high >= low):
            raise ScenarioError(f"{w}: needs high >= low, got {o['low']!r}, {o['high']!r}")
    elif d.kind == "event_time":
        event = _need(o, "event", w)
        if isinstance(event, bool) or not isinstance(event, int) or not 1 <= event <= n_events:
            raise ScenarioError(f"{w}: event must be 1 to {n_events} (the scenario's [[events]] "
                                f"in file order), got {event!r}")
        _distribution(_need(o, "time", w), w + ".time")
        p = o.get("probability", 1.0)
        if isinstance(p, bool) or not isinstance(p, (int, float)) or not 0.0 <= p <= 1.0:
            raise ScenarioError(f"{w}: probability must be in [0, 1], got {p!r}")


def _need(o: dict, key: str, w: str):
    if key not in o:
        raise ScenarioError(f"{w}: missing {key!r}")
    return o[key]


def _numbers(x) -> bool:
    flat = list(np.ravel(np.asarray(x, dtype=object)))
    return bool(flat) and all(isinstance(v, (int, float)) and not isinstance(v, bool)
                              and math.isfinite(v) for v in flat)


def _distribution(spec, w: str):
    """(sampler(rng, n) -> (n,) array) from { uniform = [lo, hi] } or { normal = [mu, sigma] }."""
    if not isinstance(spec, dict) or len(spec) != 1 or next(iter(spec)) not in ("uniform", "normal"):
        raise ScenarioError(f"{w}: expected {{ uniform = [low, high] }} or "
                            f"{{ normal = [mean, sigma] }}, got {spec!r}")
    (kind, args), = spec.items()
    if not isinstance(args, list) or len(args) != 2 or not _numbers(args[0]) or not _numbers(args[1]):
        raise ScenarioError(f"{w}: {kind} takes two numbers (or lists), got {args!r}")
    a, b = np.asarray(args[0], float), np.asarray(args[1], float)
    if kind == "uniform" and not np.all(b >= a):
        raise ScenarioError(f"{w}: uniform needs high >= low, got {args!r}")
    if kind == "normal" and not np.all(b >= 0.0):
        raise ScenarioError(f"{w}: normal needs sigma >= 0, got {args!r}")

    def sample(rng, n):
        if a.size not in (1, n) or b.size not in (1, n):
            raise ScenarioError(f"{w}: {args!r} has not 1 or {n} values per bound")
        lo, hi = np.broadcast_to(a.ravel(), (n,)), np.broadcast_to(b.ravel(), (n,))
        return rng.uniform(lo, hi) if kind == "uniform" else rng.normal(lo, hi)
    return sample


# ---------------------------------------------------------------------------- drawing
def draw(dispersions: list[Dispersion], campaign_seed: int, run_index: int, nominal=None
         ) -> tuple[dict, dict]:
    """(overrides, draws) of one run. overrides: `component.variable` (or `events[N].*`) ->
    value, as the orchestrator's overrides take them (vectors as lists, matrices as lists of
    rows). draws: scalar summaries for the campaign table (`rate.magnitude`, ...).
    `nominal(target)` gives a target's value before dispersion (needed by scale, and by
    normal without a mean)."""
    if campaign_seed < 0 or run_index < 0:
        raise ScenarioError(f"campaign seed and run index must be >= 0, got {campaign_seed}, {run_index}")
    overrides, draws = {}, {}
    for d in dispersions:
        rng = run_generator(campaign_seed, run_index, d.name)
        base = nominal(d.target) if d.needs_nominal else None
        ov, dr = _DRAW[d.kind](d, rng, base)
        for key in ov:
            if key in overrides:
                raise ScenarioError(f"dispersions set {key} twice (the last: {d.name})")
        overrides.update(ov)
        draws.update({f"{d.name}{k}": v for k, v in dr.items()})
    return overrides, draws


def _floats(a) -> list:
    return np.asarray(a, float).tolist()


def _indexed(values) -> dict:
    values = np.ravel(values)
    if len(values) == 1:
        return {"": float(values[0])}
    return {f"[{k}]": float(v) for k, v in enumerate(values, 1)}


def _draw_so3(d, rng, _):
    q = uniform_so3(rng, 1)[0]
    ov = {d.target: _floats(q)}
    if d.target == "plant.q0":
        ov["plant.att0_euler_seq"] = 0
    return ov, {".angle_deg": math.degrees(float(quat_angle(q)))}


def _draw_rate(d, rng, _):
    magnitude = float(_distribution(d.options["magnitude"], d.name)(rng, 1)[0])
    axis = d.options.get("axis", "uniform")
    u = unit_vectors(rng, 1)[0] if axis == "uniform" else np.asarray(axis, float) / np.linalg.norm(axis)
    return {d.target: _floats(magnitude * u)}, {".magnitude": magnitude}


def _draw_scale(d, rng, base):
    base = np.asarray(base, float)
    s = _distribution(d.options["factor"], d.name)(rng, base.shape[0] if base.ndim else 1)
    if np.any(s <= 0.0):
        raise ScenarioError(f"dispersion {d.name}: drew a non-positive scale factor {s.tolist()}")
    if base.ndim == 2:
        if base.shape[0] != base.shape[1]:
            raise ScenarioError(f"dispersion {d.name}: {d.target} is not a square matrix")
        r = np.sqrt(s)
        value = np.outer(r, r) * base  # r_i r_j = r_j r_i exactly: a symmetric M stays symmetric
    else:
        value = base * (s if base.ndim else s[0])
    return {d.target: _floats(value)}, {f".factor{k}": v for k, v in _indexed(s).items()}


def _draw_normal(d, rng, base):
    mean = np.asarray(d.options.get("mean", base), float)
    sigma = np.broadcast_to(np.asarray(d.options["sigma"], float), mean.shape)
    value = rng.normal(mean, sigma)
    return {d.target: _floats(value)}, _indexed(value)


def _draw_uniform(d, rng, _):
    low, high = np.broadcast_arrays(np.asarray(d.options["low"], float),
                                    np.asarray(d.options["high"], float))
    value = rng.uniform(low, high)
    return {d.target: _floats(value)}, _indexed(value)


def _draw_seed(d, rng, _):
    seed = int(rng.integers(0, SEED_MAX, endpoint=True))
    return {d.target: seed}, {"": seed}


def _draw_event(d, rng, _):
    n = d.options["event"]
    t = float(_distribution(d.options["time"], d.name)(rng, 1)[0])
    enabled = bool(rng.uniform() < d.options.get("probability", 1.0))
    ov = {f"events[{n}].time": t}
    if d.options.get("probability", 1.0) < 1.0:
        ov[f"events[{n}].enabled"] = enabled
    return ov, {".time_s": t if enabled else None}


_DRAW = {"uniform_so3": _draw_so3, "rate": _draw_rate, "scale": _draw_scale,
         "normal": _draw_normal, "uniform": _draw_uniform, "seed": _draw_seed,
         "event_time": _draw_event}
