"""Basilisk (PyPI `bsk` 2.12.1) configuration equivalent to conasat-nominal, for the speed
comparison of benchmarks/README.md: `python benchmarks/basilisk_nominal.py [--stop 18000]`.

Spacecraft hub (CONASAT inertia) integrated with RK4 at 0.1 s, point-mass Earth gravity,
3 reaction wheels on the body axes, simple navigation, Hill-frame pointing with MRP
feedback, an eclipse model with Earth and a fixed sun, IMU, centred-dipole field,
magnetometer and six coarse sun sensors, all at 0.1 s. It prints the wall time of
ExecuteSimulation only (set-up excluded), as the FMU benchmark does for its loop.
"""
from __future__ import annotations

import argparse
import time

import numpy as np
from Basilisk.architecture import messaging
from Basilisk.fswAlgorithms import attTrackingError, hillPoint, mrpFeedback, rwMotorTorque
from Basilisk.simulation import (coarseSunSensor, eclipse, imuSensor, magneticFieldCenteredDipole,
                                 magnetometer, reactionWheelStateEffector, simpleNav, spacecraft)
from Basilisk.utilities import (SimulationBaseClass, macros, orbitalMotion, simIncludeGravBody,
                                simHelpers, simIncludeRW, simSetPlanetEnvironment)


def build(stop: float, step: float = 0.1):
    sim = SimulationBaseClass.SimBaseClass()
    proc = sim.CreateNewProcess("proc")
    dt = macros.sec2nano(step)
    proc.addTask(sim.CreateNewTask("task", dt))
    add = lambda m: sim.AddModelToTask("task", m)  # noqa: E731

    sc = spacecraft.Spacecraft()
    sc.ModelTag = "conasat"
    inertia = [0.0547, 0, 0, 0, 0.0519, 0, 0, 0, 0.0574]
    sc.hub.mHub = 8.2
    sc.hub.IHubPntBc_B = simHelpers.np2EigenMatrix3d(inertia)
    add(sc)

    grav = simIncludeGravBody.gravBodyFactory()
    earth = grav.createEarth()
    earth.isCentralBody = True
    grav.addBodiesTo(sc)

    rw_factory = simIncludeRW.rwFactory()
    for axis in ([1, 0, 0], [0, 1, 0], [0, 0, 1]):
        rw_factory.create("custom", axis, u_max=0.625e-3, Omega_max=6000.0, maxMomentum=0.0118)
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
    oe.a, oe.e, oe.i = 6378137.0 + 630e3, 0.0, 25.0 * macros.D2R
    oe.Omega = oe.omega = oe.f = 0.0
    r, v = orbitalMotion.elem2rv(earth.mu, oe)
    sc.hub.r_CN_NInit, sc.hub.v_CN_NInit = r, v
    sc.hub.sigma_BNInit = [[0.3], [0.2], [0.1]]
    sc.hub.omega_BN_BInit = [[0.6 * macros.RPM], [0.3 * macros.RPM], [0.9 * macros.RPM]]

    sim.InitializeSimulation()
    sim.ConfigureStopTime(macros.sec2nano(stop))
    return sim, sc


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--stop", type=float, default=18000.0)
    args = ap.parse_args()
    sim, sc = build(args.stop)
    t0 = time.perf_counter()
    sim.ExecuteSimulation()
    wall = time.perf_counter() - t0
    print(f"basilisk: {args.stop:.0f} s simulated in {wall:.3f} s wall ({args.stop / wall:.0f}x real time)")


if __name__ == "__main__":
    main()
