#!/usr/bin/env python3
"""An FMI co-simulation master for railvib_track.fmu, built on FMPy (an independent FMI library).

It couples the FMU (the railvib track, FMI 3.0 or 2.0) to a vehicle integrated here: the
config's own vehicle, read from the FMU's ``resources/vehicle.json`` as matrices
(M u'' + C u' + K u = f0 + sum_i F_i e_{d_i}, lumped M), stepped with the same central
difference as railvib's vehicle (v += dt/M (f - K u - C v); u += dt v).

Interfaces (``--interface``, default: the FMU's parameter ``interface``):

* ``contact``: the master owns the wheels. At each communication point T_k it sets each
  wheel's z and vz (the half-step velocity), the other forces on it (f0 - K u - C v at the
  wheel) and their stiffness and damping (the diagonal of K and C); after doStep it steps the
  vehicle ``substeps`` times with the track's solver step under the impulse-averaged force.
  This is railvib's own vehicle algorithm, so the run matches ``railvib run`` with
  ``coupling.interface = "contact"`` to rounding (not bit for bit: numpy sums in another
  order).
* ``axle``: the wheels live in the track. The master sets the force its suspension and loads
  put on each wheel (with its stiffness and damping) and the wheel state it took that force
  at; after doStep it adopts the wheel state the FMU returned at the step's end. As railvib's
  own vehicle, it runs one interval ahead: the inputs of step k+1 are computed before step k's
  answer, with the wheels on the line the answer of step k-1 predicts (their stable step
  fitted into the communication step). So this too matches a railvib ``axle`` run to
  rounding.

Usage::

    python tools/fmu_master.py FMU [--interface contact|axle] [--stop T] [--run-folder DIR]
        [--ros] [--instances N] [--free-after K] [--hang-after K] [--csv OUT] [--log]

``--stop`` is the experiment's stop time (default: the FMU's default experiment); the FMU's
track runs to it. ``--run-folder`` is the track's run folder (with ``--instances N``, instance
i uses DIR/i). ``--instances N`` runs N instances side by side in one process, stepped in
turn. ``--free-after K`` frees the instances after K steps without terminate;
``--hang-after K`` prints the result line after K steps and then sleeps (for a test that kills
the master). The last line on stdout is a JSON object: the FMI version, the interface, the
steps done, the track pids, the run folders, the wall time of the stepping loop, and the
largest contact force seen.

Exit status: 0 done, 1 an FMU call failed (the FMU's log says why), 2 usage error.
"""

import argparse
import json
import os
import shutil
import sys
import time

sys.dont_write_bytecode = True

try:
    import numpy as np
    from fmpy import extract, read_model_description
    from fmpy.fmi1 import FMICallException
    from fmpy.fmi2 import FMU2Slave
    from fmpy.fmi3 import FMU3Slave
except ModuleNotFoundError as e:  # pragma: no cover
    sys.exit(f"fmu_master.py needs FMPy and numpy (tools/requirements.txt): {e}")


class Vehicle:
    """The config's vehicle from resources/vehicle.json."""

    def __init__(self, path):
        with open(path, encoding="utf-8") as f:
            d = json.load(f)
        n = d["ndofs"]
        self.n = n
        self.m = np.array(d["lumped_mass"], dtype=float)
        self.k = np.zeros((n, n))
        self.c = np.zeros((n, n))
        for r, c, x in d["stiffness"]:
            self.k[r, c] += x
        for r, c, x in d["damping"]:
            self.c[r, c] += x
        self.f0 = np.array(d["loads"], dtype=float)
        self.dofs = list(d["wheel_dofs"])
        self.stable_step = float(d["stable_step"])
        self.u = np.zeros(n)
        self.v = np.zeros(n)

    def static(self, z_wheels):
        """The static state with the wheels held at z_wheels."""
        free = [i for i in range(self.n) if i not in self.dofs]
        u = np.zeros(self.n)
        for d, z in zip(self.dofs, z_wheels):
            u[d] = z
        if free:
            kff = self.k[np.ix_(free, free)]
            rhs = self.f0[free] - self.k[np.ix_(free, self.dofs)] @ u[self.dofs]
            u[free] = np.linalg.solve(kff, rhs)
        self.u = u
        self.v = np.zeros(self.n)

    def applied(self):
        """Every force on each wheel but the contact force, with its stiffness and damping."""
        f = self.f0 - (self.k @ self.u + self.c @ self.v)
        return [(f[d], self.k[d, d], self.c[d, d]) for d in self.dofs]

    def step(self, dt, f_ext):
        self.v += dt / self.m * (f_ext - (self.k @ self.u + self.c @ self.v))
        self.u += dt * self.v


class Instance:
    """One FMU instance and its vehicle."""

    def __init__(self, md, unzipdir, name, args, run_folder):
        self.md = md
        self.v3 = md.fmiVersion.startswith("3")
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        ident = md.coSimulation.modelIdentifier
        if self.v3:
            self.fmu = FMU3Slave(
                guid=md.instantiationToken,
                unzipDirectory=unzipdir,
                modelIdentifier=ident,
                instanceName=name,
            )
            self.fmu.instantiate(loggingOn=args.log)
        else:
            self.fmu = FMU2Slave(
                guid=md.guid, unzipDirectory=unzipdir, modelIdentifier=ident, instanceName=name
            )
            self.fmu.instantiate(loggingOn=args.log)
            self.fmu.setupExperiment(startTime=0.0, stopTime=args.stop)
        self.n_wheels = sum(1 for n in self.vr if n.endswith(".applied_force"))
        if args.interface:
            self.set_string("interface", args.interface)
        self.set_bool("ros", args.ros)
        if run_folder:
            self.set_string("run_folder", run_folder)
        for k, x in args.real:
            self.set_real(k, x)
        self.vehicle = Vehicle(os.path.join(unzipdir, "resources", "vehicle.json"))
        if self.v3:
            self.fmu.enterInitializationMode(startTime=0.0, stopTime=args.stop)
        else:
            self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()
        self.interface = self.get_string("interface")
        self.h = self.get_real("communication_step")
        self.dt = self.get_real("track_dt")
        self.m = self.get_int("substeps")
        self.exchanges = self.get_int("exchanges")
        self.pid = self.get_int("track_pid")
        self.run_folder = run_folder
        z0 = [self.get_real(f"wheel{i + 1}.static_z") for i in range(self.n_wheels)]
        loads = [self.get_real(f"wheel{i + 1}.static_load") for i in range(self.n_wheels)]
        self.vehicle.static(z0)
        # The vehicle's step: contact, the track's (h = m dt, dt = h/m as railvib's vehicle);
        # axle, its own stable step fitted into the communication step.
        self.hh = self.m * self.dt
        if self.interface == "contact":
            self.s = self.m
        else:
            self.s = max(1, int(np.ceil(self.hh / self.vehicle.stable_step)))
        self.dt_v = self.dt if (self.s == 1 and self.m == 1) else self.hh / self.s
        self.k = 0
        self.max_force = 0.0
        self.rows = []
        self.last_force = list(loads)
        self.body = [(z, 0.0) for z in z0]
        self.axle = self.interface == "axle"
        w = range(1, self.n_wheels + 1)
        self.in_vrs = [
            self.vr[f"wheel{i}.{name}"]
            for i in w
            for name in ("z", "vz", "applied_force", "applied_stiffness", "applied_damping")
        ]
        self.out_vrs = [
            self.vr[f"wheel{i}.{name}"]
            for i in w
            for name in ("force", "force_end", "body_z", "body_vz", "rail_z")
        ]
        # The messages of the next exchanges (axle: the vehicle runs one interval ahead).
        self.queue = [self.message()]
        if self.axle and self.exchanges > 0:
            self.integrate_interval()
            if self.exchanges > 1:
                self.queue.append(self.message())

    # Typed access by name.
    def set_real(self, name, x):
        (self.fmu.setFloat64 if self.v3 else self.fmu.setReal)([self.vr[name]], [x])

    def get_real(self, name):
        return (self.fmu.getFloat64 if self.v3 else self.fmu.getReal)([self.vr[name]])[0]

    def get_int(self, name):
        return (self.fmu.getInt32 if self.v3 else self.fmu.getInteger)([self.vr[name]])[0]

    def set_bool(self, name, b):
        self.fmu.setBoolean([self.vr[name]], [b])

    def set_string(self, name, s):
        self.fmu.setString([self.vr[name]], [s])

    def get_string(self, name):
        s = self.fmu.getString([self.vr[name]])[0]
        return s.decode() if isinstance(s, bytes) else s

    def message(self):
        """The inputs of an exchange from the current state: per wheel z, vz, the other forces
        on it and their stiffness and damping."""
        veh = self.vehicle
        vals = []
        for i, (f, kb, cb) in enumerate(veh.applied()):
            d = veh.dofs[i]
            vals += [float(veh.u[d]), float(veh.v[d]), float(f), float(kb), float(cb)]
        return vals

    def integrate_interval(self):
        """The vehicle over one interval under the last contact force held (contact), or with
        the wheels prescribed on the line the track's last answer predicts (axle)."""
        veh = self.vehicle
        if self.axle:
            for i, d in enumerate(veh.dofs):
                veh.u[d], veh.v[d] = self.body[i]
        f_ext = veh.f0.copy()
        for i, d in enumerate(veh.dofs):
            f_ext[d] += self.last_force[i]
        for j in range(self.s):
            if self.axle:
                tau = j * self.dt_v
                for i, d in enumerate(veh.dofs):
                    z, v = self.body[i]
                    veh.u[d] = z + v * tau
                    veh.v[d] = v
            veh.step(self.dt_v, f_ext)
        if self.axle:
            for i, d in enumerate(veh.dofs):
                z, v = self.body[i]
                veh.u[d] = z + v * self.hh
                veh.v[d] = v

    def step(self):
        """One communication step: the inputs of exchange k, doStep, the vehicle onwards."""
        vals = self.queue.pop(0)
        (self.fmu.setFloat64 if self.v3 else self.fmu.setReal)(self.in_vrs, vals)
        t = self.k * self.h
        self.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=self.h)
        out = (self.fmu.getFloat64 if self.v3 else self.fmu.getReal)(self.out_vrs)
        self.rows.append((t, list(out)))
        self.last_force = [out[5 * i] for i in range(self.n_wheels)]
        self.max_force = max(self.max_force, max(self.last_force))
        self.k += 1
        n = self.exchanges
        if not self.axle:
            self.integrate_interval()
            if self.k < n:
                self.queue.append(self.message())
        else:
            self.body = [(out[5 * i + 2], out[5 * i + 3]) for i in range(self.n_wheels)]
            if self.k < n:
                self.integrate_interval()
                if self.k + 1 < n:
                    self.queue.append(self.message())


def main():
    try:
        return run()
    finally:
        for d in _extracted:
            shutil.rmtree(d, ignore_errors=True)


_extracted = []


def run():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("fmu")
    p.add_argument("--interface", choices=["contact", "axle"])
    p.add_argument("--stop", type=float)
    p.add_argument("--run-folder")
    p.add_argument("--ros", action="store_true", help="publish the track's telemetry to ROS 2")
    p.add_argument("--set", dest="real", action="append", default=[], metavar="NAME=X",
                   help="set a real parameter of the FMU (speed, start_position, communication_step)")
    p.add_argument("--instances", type=int, default=1)
    p.add_argument("--free-after", type=int)
    p.add_argument("--hang-after", type=int)
    p.add_argument("--csv")
    p.add_argument("--log", action="store_true", help="the FMU's information messages too")
    args = p.parse_args()
    try:
        args.real = [(k, float(x)) for k, _, x in (s.partition("=") for s in args.real)]
    except ValueError:
        p.error("--set takes NAME=NUMBER")
    if args.instances < 1:
        p.error("--instances must be >= 1")
    md = read_model_description(args.fmu)
    if args.stop is None:
        args.stop = float(md.defaultExperiment.stopTime)
    unzipdir = extract(args.fmu)
    _extracted.append(unzipdir)
    result = {"fmi": md.fmiVersion, "steps": 0, "unzipdir": str(unzipdir)}
    insts = []
    try:
        for i in range(args.instances):
            folder = args.run_folder
            if folder and args.instances > 1:
                folder = os.path.join(folder, str(i))
            insts.append(Instance(md, unzipdir, f"railvib_track_{i}", args, folder))
        n = insts[0].exchanges
        result.update(
            interface=insts[0].interface,
            exchanges=n,
            track_pids=[x.pid for x in insts],
            run_folders=[x.run_folder for x in insts],
        )
        limit = n
        for stop in (args.free_after, args.hang_after):
            if stop is not None:
                limit = min(limit, stop)
        t0 = time.perf_counter()
        for _ in range(limit):
            for x in insts:
                x.step()
        result["wall"] = time.perf_counter() - t0
        result["steps"] = limit
        result["max_force"] = max(x.max_force for x in insts)
        if len(insts) > 1:
            result["instances_agree"] = all(x.rows == insts[0].rows for x in insts[1:])
        if args.hang_after is not None:
            print(json.dumps(result), flush=True)
            while True:
                time.sleep(60)
        if args.free_after is None:
            for x in insts:
                x.fmu.terminate()
        if args.csv:
            with open(args.csv, "w", encoding="utf-8") as f:
                names = [f"wheel{i + 1}.{q}" for i in range(insts[0].n_wheels)
                         for q in ("force", "force_end", "body_z", "body_vz", "rail_z")]
                f.write(",".join(["time"] + names) + "\n")
                for t, out in insts[0].rows:
                    f.write(",".join(repr(float(v)) for v in [t, *out]) + "\n")
    except FMICallException as e:
        result["error"] = str(e)
        print(json.dumps(result), flush=True)
        for x in insts:
            x.fmu.freeInstance()
        return 1
    for x in insts:
        x.fmu.freeInstance()
    print(json.dumps(result), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
