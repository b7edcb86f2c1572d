"""Section 5 (beyond the papers): failure detection, isolation and recovery on board. Each fault
scenario (scenarios/conasat-wheel-*.toml, conasat-{gyro,mag,css}-*.toml) with its detection
latency, the cause found, the flags raised and the pointing kept; the wheel failure also with
the telecommand (the way before on-board detection); and the false alarms of the nominal
campaign (scenarios/conasat-nominal.toml's [montecarlo], 6000 s a run).
"""
from __future__ import annotations

import numpy as np

from orchestration.analysis.plots import pyplot
from orchestration.validation.runs import OUT, Row, _fmt, _save, run

T_FAULT = 6000.0
WHEEL_CAUSES = {1: "no torque", 2: "stuck", 3: "below half its command", 4: "telecommanded"}
SENSOR_CAUSES = {1: "stuck", 2: "zero output", 3: "bias jump", 4: "noise increase"}
# (scenario, what fails, health KPI prefix and index)
CASES = [("conasat-wheel-failure", "wheel 3 (z) fails: no torque", "wheel", 3),
         ("conasat-wheel-stuck", "wheel 3 (z) sticks: rotor locked", "wheel", 3),
         ("conasat-wheel-degraded", "wheel 3 (z) degrades to 30 % of its command", "wheel", 3),
         *[(f"conasat-{s}-{k}", f"{name}: {what}", s, 1)
           for s, name in (("gyro", "gyro"), ("mag", "magnetometer"), ("css", "sun sensors"))
           for k, what in (("stuck", "stuck"), ("zero", "zero output"), ("bias", "bias jump"),
                           ("noise", "noise x 10"))]]


def validate(reuse=False, runs=50, workers=1):
    rows, latency = [], {}
    for scenario, what, key, index in CASES:
        r = run(scenario, scenario, reuse=reuse)
        req = {q["id"]: q for q in r.summary["requirements"]}
        health = r.summary["kpis"]["health"]
        code = health[f"{key}_code"][index - 1]
        declared = req["detected"]["value"]
        latency[scenario] = None if declared is None else declared - T_FAULT
        causes = WHEEL_CAUSES if key == "wheel" else SENSOR_CAUSES
        pointing = [q for q in req.values() if q["kpi"].startswith("pointing.")]
        others = health["flags_other"]
        rows.append(Row(
            what,
            f"(beyond the papers) declared within {req['detected']['max'] - T_FAULT:.0f} s, its cause, "
            f"no other flag; {'; '.join(_limit(q) for q in pointing)}",
            f"declared {_fmt(latency[scenario], ' s', 0)} after the fault (recorded every 1 s), cause: "
            f"{causes.get(code, code)}; "
            f"{others} other flag(s); {'; '.join(_value(q) for q in pointing)}",
            f"{req['detected']['margin']:+.0f} s" if req["detected"]["margin"] is not None else "-",
            all(q["passed"] for q in req.values()), r.command))
    rows += [_telecommand_row(reuse), _gyro_eclipse_row(reuse), _false_alarm_row(runs, workers),
             _campaigns_row(runs, workers)]
    return rows, [_latency_figure(latency)]


# the pointing requirements' wording: what is bounded, its unit
POINTING = {"pointing.max_deg": ("pointing error max", "deg"),
            "pointing.settles_at_s": ("pointing within 10 deg for good from", "s")}


def _limit(q) -> str:
    what, unit = POINTING[q["kpi"]]
    return f"{what} < {q['max']:g} {unit}"


def _value(q) -> str:
    what, unit = POINTING[q["kpi"]]
    return f"{what} {_fmt(q['value'], ' ' + unit, 2 if unit == 'deg' else 0)}"


def _telecommand_row(reuse):
    """The failure as it was handled before on-board detection: telecommanded at once."""
    r = run("conasat-wheel-failure-tc", "conasat-wheel-failure-tc", reuse=reuse)
    k = r.summary["kpis"]
    entered = k["modes"]["entered_s"].get("TWO_AXIS")
    return Row("wheel 3 fails, telecommanded at once (the override; before on-board detection)",
               "(beyond the papers) TWO_AXIS, pointing < 10 deg",
               f"TWO_AXIS at {_fmt(entered, ' s', 1)}; pointing max {k['pointing']['max_deg']:.2f} deg",
               f"{10 - k['pointing']['max_deg']:+.2f} deg", r.summary["verdict"]["all_met"], r.command)


# the rate without the gyro as it was before the angular momentum (fdir_gyroless_rate 0), with its noise
ORBIT_FRAME_RATE = {"adcs_fsw.fdir_gyroless_rate": 0, "adcs_fsw.fdir_gyroless_Q_b": 1e-6}


def _gyro_eclipse_row(reuse):
    """Without the gyro through the eclipse after the fault: the rate from the angular momentum
    (the default), and the body turning with the orbit frame for comparison."""
    def describe(r):
        k = r.summary["kpis"]
        modes = " -> ".join(s["name"] for s in k["modes"]["segments"])
        return k["pointing"]["max_deg"], f"max {k['pointing']['max_deg']:.1f} deg, modes {modes}"
    r = run("conasat-gyro-zero", "conasat-gyro-zero-eclipse", stop_time=12000.0, reuse=reuse)
    old = run("conasat-gyro-zero", "conasat-gyro-zero-eclipse-orbit-rate", stop_time=12000.0,
              overrides=ORBIT_FRAME_RATE, reuse=reuse)
    worst, text = describe(r)
    return Row("gyro left out (zero output at 6000 s), through the eclipse 8065-10200 s",
               "(beyond the papers) pointing < 10 deg",
               f"the rate from the angular momentum (default): {text}; the body turning with the orbit frame "
               f"(fdir_gyroless_rate 0): {describe(old)[1]}",
               f"{10 - worst:+.1f} deg", worst < 10.0, f"{r.command} / {old.command}")


def _false_alarm_row(runs, workers):
    from orchestration.campaign.montecarlo import run_campaign
    res = run_campaign("conasat-nominal", runs, out_dir=OUT / "nominal-campaign", workers=workers, progress=True)
    flags = [rec["kpis"]["health"]["flags"] for rec in res.records.values() if rec["status"] == "ok"]
    total = int(np.sum(flags))
    return Row(f"false alarms: nominal campaign, {len(flags)} runs of {res.campaign.stop_time:g} s "
               "(dispersed attitude, rate, inertia, sensor errors; no fault)",
               "(beyond the papers) no health flag raised", f"{total} flag(s) raised",
               f"{-total:+d}", total == 0 and len(flags) == runs,
               f"adcs-cosim montecarlo conasat-nominal --runs {runs} --workers {workers}")


def _campaigns_row(runs, workers):
    """Each fault scenario's own campaign ([montecarlo]: the nominal dispersions and the fault at a
    dispersed time, events[1].time): the runs meeting its success criteria (cause found, no other
    flag, pointing), the latency from each run's fault time, the worst pointing."""
    from orchestration.campaign.montecarlo import run_campaign
    parts, met = [], True
    for scenario, _, key, index in CASES:
        res = run_campaign(scenario, runs, out_dir=OUT / f"{scenario}-campaign", workers=workers, progress=True)
        recs = [r for r in res.records.values() if r["status"] == "ok"]
        lat = np.array([np.nan if (d := r["kpis"]["health"][f"{key}_declared_s"][index - 1]) is None
                        else d - r["overrides"]["events[1].time"] for r in recs])
        ok = res.statistics["success"]["count"]
        met = met and ok == runs and len(recs) == runs
        worst = max(r["kpis"]["pointing"]["max_deg"] for r in recs)
        parts.append(f"{scenario.removeprefix('conasat-')} {ok}/{len(recs)} (latency median "
                     f"{np.nanmedian(lat):.0f}, max {np.nanmax(lat):.0f} s; pointing max {worst:.1f} deg)")
    return Row(f"fault campaigns: each fault scenario, {runs} runs, the fault at a dispersed time "
               "(its [montecarlo])", "(beyond the papers) every run: declared with its cause, no other flag, "
               "its pointing limit", "; ".join(parts), "-", met,
               f"adcs-cosim montecarlo conasat-<fault> --runs {runs} --workers {workers}")


def _latency_figure(latency: dict):
    plt = pyplot()
    names = [n.removeprefix("conasat-") for n in latency]
    values = [np.nan if v is None else v for v in latency.values()]
    fig, ax = plt.subplots(figsize=(9, 3.5))
    ax.bar(range(len(values)), values, color="C0")
    ax.set_xticks(range(len(values)), names, rotation=45, ha="right", fontsize=8)
    ax.set_ylabel("detection latency (s)")
    ax.set_yscale("log")
    return "Detection latency of each fault kind (fault at 6000 s)", _save(fig, "faults_latency.png")
