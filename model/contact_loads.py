"""Contact forces injected into the Exudyn model by one user function (MODEL.md sections 2 and 4).

All contacts of both wheelsets, and the front wheelset's gyroscopic moment, are computed once
per right-hand-side evaluation (`add_generalized_force`): an `ObjectGenericODE2` without mass
spans all 21 coordinates and its force user function returns the generalized contact forces of
the wheelset coordinates directly: one crossing into Python per evaluation, the engine passes the
stage state (q, q_t) as arguments, no state queries. `evaluate` is the contact
objects' own per-wheelset call (forces and moments about the centres), the independent check of
the packed compiled path (tests/test_model.py).

With the roller-bearing law (``[bearing] model = "rollers"``, `set_bearings`) the four axle-box
bearings are computed in the same compiled call as the contacts
(`contact.wheelset.bogie_kernel` with bearings), generalized interface only. The compiled call is
the variant of the wheelsets' creep laws, geometry and irregularities (`bogie_kernel`): a case
compiles only the kernels it uses.
"""
from __future__ import annotations

import math
import struct

import numpy as np
from exudyn.itemInterface import ObjectGenericODE2

from contact.wheelset import (NBT, NREC, WS_PATH, bogie_kernel, pack_constants,
                              wheelset_variant, workspace)


def gyroscopic_moment(q4, v4, spin_inertia, spin_rate):
    """M_g = -I_y Omega omega x e2 for A = Rx(phi) Rz(psi), omega = phi_t e_x + psi_t Rx(phi) e_z
    (MODEL.md section 2), global axes, as an array."""
    return np.array(_gyroscopic(q4, v4, spin_inertia, spin_rate))


def _gyroscopic(q4, v4, spin_inertia, spin_rate):
    """`gyroscopic_moment` as a tuple of floats (the hot path avoids building an array)."""
    phi, psi, phit, psit = q4[2], q4[3], v4[2], v4[3]
    sf, cf, sp, cp = math.sin(phi), math.cos(phi), math.sin(psi), math.cos(psi)
    w0, w1, w2 = phit, -sf * psit, cf * psit
    e0, e1, e2 = -sp, cf * cp, sf * cp
    k = -spin_inertia * spin_rate
    return (k * (w1 * e2 - w2 * e1), k * (w2 * e0 - w0 * e2), k * (w0 * e1 - w1 * e0))


def _entry_point(kernel, W):
    """The compiled version of the numba dispatcher `kernel` for (W, t, h) with W the workspace
    (a one-dimensional float array), t a float and h an integer, as a callable that skips numba's
    type dispatch on every call (the arguments' types looked up again each time); `kernel` itself
    where numba does not offer it. `Dispatcher.compile` loads the version from numba's cache (or
    compiles it) and returns its entry point, the function the dispatcher would call for these
    types."""
    try:
        import numba
        return kernel.compile((numba.typeof(W), numba.float64, numba.int64))
    except Exception:   # noqa: BLE001 - any numba without it: the dispatcher works the same
        return kernel


class ContactLoads:
    """Evaluates both wheelsets' contacts for the current stage state, with a (t, q, q_t) cache.

    wheelsets: list of (WheelsetContact, coordinate slice, spin inertia, spin rate).
    """

    def __init__(self, mbs, wheelsets, free=None):
        self.mbs = mbs
        self.wheelsets = wheelsets
        # engine indices of the 21 state coordinates (model.bogie.BogieModel.free)
        self.free = np.arange(21) if free is None else np.asarray(free)
        self.Q21 = np.zeros(21)
        self._packed_for = None
        self.t, self.q, self.qt = None, None, None
        self.evaluations = 0
        self._FM = np.zeros((len(wheelsets), 7))   # force, moment, flange force per wheelset
        # divergence watch and progress of a run (model.solver sets them; the user function of
        # the generalized interface checks them at every evaluation, no per-step callback)
        self.limit = math.inf          # max |q| allowed (m or rad)
        self.diverged = None           # (t, q, reason) of the first evaluation beyond limit
        self.next_report, self.report = math.inf, None
        self.bearings = None           # roller bearings (set_bearings); None: linear connectors

    def set_bearings(self, bearings):
        """Roller bearings of the axle boxes, computed in the contacts' compiled call: a list of
        (wheelset index, state indices (z, y, phi, psi) of the wheelset, state indices (z, y) of the
        box, y_j (m), bearing constants (BearingGeometry.pack(), Palmgren constant per corner),
        defect table (contact.bearing.pack_defects), cage ratio (cage rate / shaft rate)). The
        shaft rate of each box is its wheelset's spin rate (re-read at every `pack`)."""
        self.bearings = list(bearings)
        self.FB = np.zeros((len(self.bearings), 3))
        self._packed_for = None

    @property
    def f(self):
        """Force and moment on each wheelset of the last evaluation, array (n_wheelsets, 2, 3)."""
        return self._FM[:, :6].reshape((-1, 2, 3)).copy()

    @property
    def flange(self):
        """Flange force on each wheelset of the last evaluation (N, along e_y)."""
        return self._FM[:, 6].tolist()

    @property
    def records(self):
        """Per-contact records (contact.wheelset.REC) of the last evaluation, one array per wheelset
        (the contact objects' own arrays: copy them to keep them)."""
        return [ws[0].rec for ws in self.wheelsets]

    def evaluate(self, q, qt, t=0.0):
        """All contacts and the gyroscopic moment for state (q, q_t) at time t, through each
        wheelset contact object's own call (`f`, `records`, `flange` as after `generalized`)."""
        for i, (wc, sl, iy, om) in enumerate(self.wheelsets):
            q4, v4 = q[sl], qt[sl]
            f, m, rec, ff = wc.forces(q4, v4, t)
            mo = m.tolist()
            if om != 0.0:
                g = _gyroscopic(q4, v4, iy, om)
                mo = [mo[0] + g[0], mo[1] + g[1], mo[2] + g[2]]
            self._FM[i, :3], self._FM[i, 3:6], self._FM[i, 6] = f, mo, ff
        self.evaluations += 1

    def pack(self):
        """(Re)build the workspace of the compiled path (`contact.wheelset.workspace`: the state,
        forces, packed constants and outputs in one array) from the current wheelset contact
        objects; their f, m, rec arrays become views of the compiled call's output."""
        assert len(self.wheelsets) == 2, "the compiled path handles two wheelsets"
        P, nout, G, GE = [], [], [], []
        for wc, sl, iy, om in self.wheelsets:
            P.append(pack_constants(wc))
            nout.append(7 + wc.layout.n * NREC)
            G += [*range(sl.start, sl.stop), iy, om]
            GE += [*self.free[sl], iy, om]
        brg = None
        if self.bearings is not None:
            nb = len(self.bearings)
            BT21, BTE = np.zeros((nb, NBT)), np.zeros((nb, NBT))
            BC = np.array([b[4] for b in self.bearings], dtype=float)
            from contact.bearing import DEFECT_COLUMNS as NDC
            tables = [np.asarray(b[5], float).reshape((-1, NDC)) for b in self.bearings]
            BD = np.ascontiguousarray(np.concatenate(tables) if tables else np.zeros((0, NDC)))
            start = 0
            for k, (i, ws_idx, box_idx, yj, _, _, cage_ratio) in enumerate(self.bearings):
                om = float(self.wheelsets[i][3])
                idx = [*ws_idx, *box_idx]
                tail = [yj, om, om * cage_ratio, start, start + len(tables[k])]
                BT21[k] = [*idx, *tail]
                BTE[k] = [*self.free[idx], *tail]
                start += len(tables[k])
            brg = (BT21, BTE, BC, BD)
        n_engine = getattr(self, "n_engine", 0)   # 0 before add_generalized_force
        self.W, v = workspace(n_engine, P[0], nout[0], P[1], nout[1], np.array(G, float),
                              np.array(GE, float), brg)
        self._views = v
        for (wc, *_), out in zip(self.wheelsets, (v["out0"], v["out1"])):
            n = wc.layout.n
            wc.f, wc.m, wc.rec = out[0:3], out[3:6], out[6:6 + n * NREC].reshape((n, NREC))
        self._packed = [P[0], v["out0"], P[1], v["out1"]]
        self._G, self._GE = v["G21"], v["GE"]   # indices into the 21 state / engine coordinates
        self.Q21, self._FM = v["Q21"], v["FM"]
        if brg is not None:
            self.FB = v["FB"]
            self._B21, self._BE = (v["BT21"], v["BC"], v["BD"]), (v["BTE"], v["BC"], v["BD"])
        self._packed_for = [(ws[0], ws[0]._post) for ws in self.wheelsets]
        (m0, g0, x0), (m1, g1, x1) = (wheelset_variant(ws[0]) for ws in self.wheelsets)
        kernel = bogie_kernel((m0, g0), (m1, g1), max(x0, x1), self.bearings is not None)
        # the compiled call and its arguments after t, for the 21 state coordinates and for the
        # engine's coordinates
        self._call21 = (kernel, (self.W, WS_PATH))
        self._callE = (kernel, (self.W, 0))
        if n_engine:
            self.Qa = v["QE"]
            # the user function's call: the compiled version for exactly these argument types,
            # the workspace, its bytes (the engine's q and q_t are written there) and Q
            self._hotE = (_entry_point(kernel, self.W), self.W, memoryview(self.W).cast("B"),
                          v["QE"], v["qE"])
        else:
            self._hotE = None

    def _stale(self):
        """True when a wheelset contact object was replaced (set_spin_rate) or re-excited since
        `pack` (the packed constants no longer describe it)."""
        if self._packed_for is None:
            return True
        (c0, p0), (c1, p1) = self._packed_for
        w0, w1 = self.wheelsets[0][0], self.wheelsets[1][0]
        return not (w0 is c0 and c0._post is p0 and w1 is c1 and c1._post is p1)

    def generalized(self, q, qt, t=0.0):
        """Generalized contact forces on the 21 state coordinates for the state (q, q_t) (float
        arrays) at time t, as an array: per wheelset (z, y, phi, psi) Q = (F_z, F_y, M_x,
        M . Rx(phi) e_z) with M including the gyroscopic moment; zero elsewhere. Also updates `f`,
        `records` and `flange` like `evaluate`."""
        self._compute(q, qt, t, self.Q21, engine=False)
        return self.Q21

    def _compute(self, q, qt, t, Q, engine):
        """The one compiled call: contacts (and roller bearings) into Q, for q, qt either the 21
        state coordinates (engine=False, Q = Q21) or the engine's coordinates (engine=True,
        Q = Qa)."""
        if self._stale():
            self.pack()
        v = self._views
        if engine:
            v["qE"][:], v["qtE"][:] = q, qt
            kernel, (W, h) = self._callE
        else:
            v["q21"][:], v["qt21"][:] = q, qt
            kernel, (W, h) = self._call21
        self.qmax = kernel(W, float(t), h)
        if engine and Q is not v["QE"]:
            Q[:] = v["QE"]
        self.evaluations += 1

    def add_generalized_force(self, nodes, n_engine, mass_matrix, force_vector=None):
        """Add the `ObjectGenericODE2` over ``nodes`` (all ``n_engine`` engine coordinates, in
        state order of the bodies) whose force user function returns the generalized contact
        forces on the engine coordinates; mass_matrix: its (sparse) mass matrix, the mass that
        holds the coordinates the 21-DOF model does not have (model.bogie.held_mass);
        force_vector: a constant generalized force on the engine coordinates added by the engine
        (model.bogie: the bodies' weights), or None. Returns its object number (a `SensorBody` on
        it records all coordinates at once)."""
        self.n_engine = n_engine
        self.pack()
        me, isfinite = self, math.isfinite
        # Exudyn hands the stage state as two Python lists of floats: they are written into the
        # workspace's q and q_t, which lie side by side (one struct.pack_into on its bytes, about
        # 0.3 us per 30 numbers where np.array(list) takes 2 us), and the forces go back as a list
        # (the engine converts a list in one pass, an array element by element:
        # benchmarks/README.md)
        W = self.W
        assert W[2] == W[0] + n_engine        # q_t right after q (contact.wheelset.workspace)
        pack_into = struct.Struct(f"{2 * n_engine}d").pack_into
        at = 8 * int(W[0])                   # byte offset of the engine's q in the workspace
        last = [self.Qa.tolist()]

        def uf(mbs, t, item, q, qt):
            # the hot path (one call per evaluation): no allocation beyond the returned list, no
            # generator, the compiled call and its workspace unpacked from one tuple.
            # The explicit solvers evaluate the first stage of a step at the state of the last
            # stage of the previous one: same (t, q, q_t), same forces (t = None invalidates)
            if t == me.t and q == me.q and qt == me.qt:
                return last[0]
            if me._stale():
                me.pack()        # a wheelset contact was replaced (set_spin_rate) or re-excited
            me.t, me.q, me.qt = t, q, qt
            kernel, W, wbytes, Qa, qa = me._hotE
            pack_into(wbytes, at, *q, *qt)
            qmax = kernel(W, t, 0)
            me.evaluations += 1
            if not qmax <= me.limit:           # also nan
                me.qmax = qmax
                me.diverged = (t, qa[me.free], "non-finite coordinates" if not isfinite(qmax)
                               else f"a coordinate exceeds {me.limit} (m or rad)")
                raise FloatingPointError(f"solution diverged at t = {t:.6g} s")  # stops the engine
            if t >= me.next_report:
                me.report(t)
            last[0] = out = Qa.tolist()
            return out
        kw = {} if force_vector is None else {"forceVector": [float(f) for f in force_vector]}
        return self.mbs.AddObject(ObjectGenericODE2(nodeNumbers=list(nodes), massMatrix=mass_matrix,
                                                    forceUserFunction=uf, **kw))
