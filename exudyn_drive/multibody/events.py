"""Mesh regime changes located after every solver step of an Exudyn run (a post-step user function)."""
from __future__ import annotations

from ..drive.gear import BACK_FLANK, CONTACT, GAP, MeshEvent, mesh_regime
from ..drive.ops import SCALAR
from .system import ExudynDrive


class EventTracker:
    """Mesh regime after every step (post-step user function): event times to a fraction of h.

    ``then``: a post-step user function of the caller's (set in ``before_solve``), called after the
    tracker's own work with its return value passed on (False stops the run after the step).
    """

    def __init__(self, drive: ExudynDrive, q0=None, then=None):
        self.then = then
        m = drive.model
        self.c = drive.mesh_vector  # delta = c^T R q_exu (zero on auxiliaries)
        self.mesh = m.mesh
        self.events: list[MeshEvent] = []
        self.t_prev, self.d_prev = 0.0, float(m.mesh.c_G @ (m.static_state if q0 is None else q0))
        self.r_prev = int(mesh_regime(self.d_prev, m.mesh.u_G, SCALAR))

    def __call__(self, mbs, t):
        d = float(self.c @ mbs.systemData.GetODE2Coordinates())
        r = int(mesh_regime(d, self.mesh.u_G, SCALAR))
        if r != self.r_prev:
            u = self.mesh.u_G
            thr = 0.0 if {r, self.r_prev} <= {CONTACT, GAP} or CONTACT in (r, self.r_prev) else -u
            if {r, self.r_prev} == {CONTACT, BACK_FLANK}:  # both boundaries in one step
                for th, a, b in ((0.0, self.r_prev, GAP), (-u, GAP, r)) if self.r_prev == CONTACT else \
                        ((-u, self.r_prev, GAP), (0.0, GAP, r)):
                    self.events.append(MeshEvent(self._interp(t, d, th), a, b))
            else:
                self.events.append(MeshEvent(self._interp(t, d, thr), self.r_prev, r))
        self.t_prev, self.d_prev, self.r_prev = t, d, r
        return True if self.then is None else self.then(mbs, t)

    def _interp(self, t, d, thr):
        if d == self.d_prev:
            return t
        return self.t_prev + (thr - self.d_prev) / (d - self.d_prev) * (t - self.t_prev)
