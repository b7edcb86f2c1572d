"""Basilisk (PyPI `bsk` 2.12.1) configuration equivalent to conasat-nominal, for the speed
comparison of benchmarks/README.md: `python benchmarks/basilisk_nominal.py [--stop 18000]
[--record signals.csv]`.

Spacecraft hub (CONASAT inertia) integrated with RK4 at 0.1 s, point-mass Earth gravity (its
spherical-harmonics J2 needs a coefficient file the offline wheel lacks), 3 reaction wheels on
the body axes, simple navigation, Hill-frame pointing with MRP feedback, an eclipse model with
Earth and a fixed sun, IMU, centred-dipole field (its WMM needs a download), magnetometer and six
coarse sun sensors, all at 0.1 s. --record adds Basilisk's recorders of comparable signals at
1 s (attitude and rate, wheel speeds and torques, the field and sun-sensor measurements, the
attitude error, the eclipse) and writes them to a CSV, as our run records 64 signals a second.
The last line printed is JSON: ExecuteSimulation's wall and CPU time (set-up excluded).
"""
from __future__ import annotations

import argparse
import json
import time

import numpy as np
from Basilisk.architecture import messaging
from Basilisk.fswAlgorithms import (
    attTrackingError,
    hillPoint,
    mrpFeedback,
    rwMotorTorque,
)
from Basilisk.simulation import (
    coarseSunSensor,
    eclipse,
    imuSensor,
    magneticFieldCenteredDipole,
    magnetometer,
    reactionWheelStateEffector,
    simpleNav,
    spacecraft,
)
from Basilisk.utilities import (
    SimulationBaseClass,
    macros,
    orbitalMotion,
    simHelpers,
    simIncludeGravBody,
    simIncludeRW,
    simSetPlanetEnvironment,
)

from fmus.common.conasat import CONASAT


def build(stop: float, step: float = 0.1, record: bool = False):
    sim = SimulationBaseClass.SimBaseClass()
    proc = sim.CreateNewProcess("proc")
    dt = macros.sec2nano(step)
    proc.addTask(sim.CreateNewTask("task", dt))
    add = lambda m: sim.AddModelToTask("task", m)  # noqa: E731

    sc = spacecraft.Spacecraft()
    sc.ModelTag = "conasat"
    inertia = [x for row in CONASAT["J_B"] for x in row]
    sc.hub.mHub = 8.2
    sc.hub.IHubPntBc_B = simHelpers.np2EigenMatrix3d(inertia)
    add(sc)

    grav = simIncludeGravBody.gravBodyFactory()
    earth = grav.createEarth()
    earth.isCentralBody = True
    grav.addBodiesTo(sc)

    rw_factory = simIncludeRW.rwFactory()
    for axis in ([1, 0, 0], [0, 1, 0], [0, 0, 1]):
        rw_factory.create("custom", axis, u_max=CONASAT["wheel_torque_max"][0], Omega_max=6000.0,
                          maxMomentum=CONASAT["wheel_h_max"][0])
    rws = reactionWheelStateEffector.ReactionWheelStateEffector()
    rw_factory.addToSpacecraft(sc.ModelTag, rws, sc)
    add(rws)

    nav = simpleNav.SimpleNav()
    nav.scStateInMsg.subscribeTo(sc.scStateOutMsg)
    add(nav)

    # sun fixed far along +x, Earth at the origin: enough for the eclipse and sun sensors
    sun_msg = messaging.SpicePlanetStateMsg().write(
        messaging.SpicePlanetStateMsgPayload(PositionVector=[1.496e11, 0.0, 0.0]))
    earth_msg = messaging.SpicePlanetStateMsg().write(
        messaging.SpicePlanetStateMsgPayload(PositionVector=[0.0, 0.0, 0.0], J20002Pfix=np.eye(3).tolist(),
                                            PlanetName="earth"))
    ecl = eclipse.Eclipse()
    ecl.sunInMsg.subscribeTo(sun_msg)
    ecl.addPlanetToModel(earth_msg)
    ecl.addSpacecraftToModel(sc.scStateOutMsg)
    add(ecl)

    imu = imuSensor.ImuSensor()
    imu.scStateInMsg.subscribeTo(sc.scStateOutMsg)
    add(imu)

    field = magneticFieldCenteredDipole.MagneticFieldCenteredDipole()
    simSetPlanetEnvironment.centeredDipoleMagField(field, "earth")
    field.addSpacecraftToModel(sc.scStateOutMsg)
    field.planetPosInMsg.subscribeTo(earth_msg)
    add(field)
    tam = magnetometer.Magnetometer()
    tam.stateInMsg.subscribeTo(sc.scStateOutMsg)
    tam.magInMsg.subscribeTo(field.envOutMsgs[0])
    add(tam)

    for normal in ([1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]):
        css = coarseSunSensor.CoarseSunSensor()
        css.fov = 90.0 * macros.D2R
        css.nHat_B = normal
        css.scaleFactor = 1.0
        css.stateInMsg.subscribeTo(sc.scStateOutMsg)
        css.sunInMsg.subscribeTo(sun_msg)
        css.sunEclipseInMsg.subscribeTo(ecl.eclipseOutMsgs[0])
        add(css)

    hill = hillPoint.hillPoint()
    hill.transNavInMsg.subscribeTo(nav.transOutMsg)
    hill.celBodyInMsg.subscribeTo(messaging.EphemerisMsg().write(messaging.EphemerisMsgPayload()))
    add(hill)
    err = attTrackingError.attTrackingError()
    err.attNavInMsg.subscribeTo(nav.attOutMsg)
    err.attRefInMsg.subscribeTo(hill.attRefOutMsg)
    add(err)

    veh = messaging.VehicleConfigMsgPayload(ISCPntB_B=inertia)
    veh_msg = messaging.VehicleConfigMsg().write(veh)
    rw_params = rw_factory.getConfigMessage()
    ctrl = mrpFeedback.mrpFeedback()
    ctrl.K, ctrl.P, ctrl.Ki = 0.0035, 0.08, -1.0
    ctrl.guidInMsg.subscribeTo(err.attGuidOutMsg)
    ctrl.vehConfigInMsg.subscribeTo(veh_msg)
    ctrl.rwParamsInMsg.subscribeTo(rw_params)
    ctrl.rwSpeedsInMsg.subscribeTo(rws.rwSpeedOutMsg)
    add(ctrl)
    alloc = rwMotorTorque.rwMotorTorque()
    alloc.controlAxes_B = [1, 0, 0, 0, 1, 0, 0, 0, 1]
    alloc.vehControlInMsg.subscribeTo(ctrl.cmdTorqueOutMsg)
    alloc.rwParamsInMsg.subscribeTo(rw_params)
    add(alloc)
    rws.rwMotorCmdInMsg.subscribeTo(alloc.rwMotorTorqueOutMsg)

    oe = orbitalMotion.ClassicElements()
    oe.a, oe.e, oe.i = CONASAT["orbit_a"], CONASAT["orbit_e"], CONASAT["orbit_i_deg"] * macros.D2R
    oe.Omega = oe.omega = oe.f = 0.0
    r, v = orbitalMotion.elem2rv(earth.mu, oe)
    sc.hub.r_CN_NInit, sc.hub.v_CN_NInit = r, v
    sc.hub.sigma_BNInit = [[0.3], [0.2], [0.1]]
    sc.hub.omega_BN_BInit = [[0.6 * macros.RPM], [0.3 * macros.RPM], [0.9 * macros.RPM]]

    recorders = {}
    if record:
        every = macros.sec2nano(1.0)
        for name, msg in (("sc", sc.scStateOutMsg), ("rw", rws.rwSpeedOutMsg), ("tam", tam.tamDataOutMsg),
                          ("err", err.attGuidOutMsg), ("tau", alloc.rwMotorTorqueOutMsg),
                          ("ecl", ecl.eclipseOutMsgs[0]), ("imu", imu.sensorOutMsg)):
            recorders[name] = msg.recorder(every)
            add(recorders[name])
    sim.InitializeSimulation()
    sim.ConfigureStopTime(macros.sec2nano(stop))
    return sim, recorders


def write_csv(path, rec):
    """The recorded signals as one CSV, a column per scalar, a row per second."""
    t = rec["sc"].times() * macros.NANO2SEC
    cols = {"sigma_BN": rec["sc"].sigma_BN, "omega_BN_B": rec["sc"].omega_BN_B, "r_BN_N": rec["sc"].r_BN_N,
            "v_BN_N": rec["sc"].v_BN_N, "rw_speeds": rec["rw"].wheelSpeeds[:, :3], "tam": rec["tam"].tam_S,
            "sigma_BR": rec["err"].sigma_BR, "omega_BR_B": rec["err"].omega_BR_B,
            "tau_rw": rec["tau"].motorTorque[:, :3], "shadow": rec["ecl"].shadowFactor[:, None],
            "imu_omega": rec["imu"].AngVelPlatform}
    table = np.column_stack([t, *[np.asarray(v, float).reshape(len(t), -1) for v in cols.values()]])
    header = ["time", *[f"{k}[{j + 1}]" for k, v in cols.items() for j in range(np.asarray(v).reshape(len(t), -1).shape[1])]]
    np.savetxt(path, table, delimiter=",", header=",".join(header), comments="", fmt="%.17g")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--stop", type=float, default=18000.0)
    ap.add_argument("--record", help="write the recorded signals to this CSV")
    args = ap.parse_args()
    sim, recorders = build(args.stop, record=bool(args.record))
    w0, c0 = time.perf_counter(), time.process_time()
    sim.ExecuteSimulation()
    wall, cpu = time.perf_counter() - w0, time.process_time() - c0
    if args.record:
        write_csv(args.record, recorders)
    print(f"basilisk: {args.stop:.0f} s simulated in {wall:.3f} s wall ({args.stop / wall:.0f}x real time)")
    print(json.dumps({"wall_s": wall, "cpu_s": cpu}))


if __name__ == "__main__":
    main()
