"""The finite-rotation drive in an Exudyn system: `add_ffrf_drive`, `build_ffrf` and `FFRFDrive`.

    drive = build_exudyn(model, bodies="ffrf")      # or build_ffrf(model): assembled, in steady rolling
    drive.items.objects["bearing_B2"], drive.bodies["rotor"].frame_node
    q, qd = drive.paper_state(t, states)           # the paper's 187 coordinates (deviation from rolling)
"""
from __future__ import annotations

import contextlib
import io
import warnings
from dataclasses import dataclass, field

import numpy as np

from ...drive.model import DriveModel
from ..options import BuildOptions
from ..assembled import ExudynDrive
from .builder import FFRFDriveBuilder, fault_torque, rolling_spins, steady_torque
from .options import SPECTRAL_RADIUS, FFRFOptions
from .paper_map import paper_coordinates
from .relative_equilibrium import relative_equilibrium, rolling_kinematics
from .steady import apply_state, at_rest, current_state, initial_state

# the static configuration by dynamic relaxation: chunks of RELAX_S at the step RELAX_H, all damping x RELAX_DAMPING,
# until the mesh force moves less than RELAX_TOL (relative) over the second half of a chunk
RELAX_S, RELAX_H, RELAX_DAMPING, RELAX_TOL, RELAX_CHUNKS = 0.2, 0.01, 20.0, 1e-10, 40


def torque_law(model: DriveModel, fault: bool = True, scale: float = 1.0, t_fault: float = 0.0):
    """M(t) as a law (t, ops): the steady torque before t_fault, the fault (scaled) from t_fault on."""
    steady, f = steady_torque(model), fault_torque(model, scale)
    if not fault:
        return steady
    return lambda t, ops: ops.where(t < ops.const(t_fault), steady(t, ops), f(t - ops.const(t_fault), ops))


def add_ffrf_drive(mbs, model: DriveModel, options: BuildOptions, torque=None,
                   load_jacobians: bool = True) -> FFRFDriveBuilder:
    """Add the finite-rotation drive to ``mbs`` (items in ``builder.items``); call Assemble() afterwards and
    start it with `start_rolling`."""
    b = FFRFDriveBuilder(mbs, model, FFRFOptions.from_value(options.ffrf_modes, load_jacobians),
                         torque=torque or torque_law(model, fault=options.torque),

                         backlash=options.mesh == "backlash", creep=options.creep)
    b.build()
    return b


@dataclass(eq=False)
class FFRFDrive(ExudynDrive):
    """An assembled finite-rotation drive: the `ExudynDrive` fields plus its FFRF bodies and rolling state.

    bodies: name -> `bodies.FFRFBody`; hub: the loads' `LoadHub`; omega_R, omega_W: steady spins [rad/s];
    t_fault: solver time of the run's t = 0 (0: the run starts in steady rolling, the rolling angle is
    Omega (t + t_fault)); q_start: the paper state the rolling was built from; start: how the start was found
    (the static solve and the relative equilibrium, `relative_equilibrium`).
    """

    builder: object | None = None
    bodies: dict = field(default_factory=dict)
    hub: object | None = None
    omega_R: float = 0.0
    omega_W: float = 0.0
    t_fault: float = 0.0
    q_start: np.ndarray | None = None
    start: dict = field(default_factory=dict)

    @property
    def n_ode2(self) -> int:
        return int(self.mbs.systemData.ODE2Size())

    @property
    def aux_index(self):
        return None

    @property
    def state_nodes(self) -> list[int]:
        """Every Exudyn node whose coordinates define the drive's state."""
        return list(range(self.mbs.systemData.NumberOfNodes()))

    def to_paper(self, q_exu):
        raise NotImplementedError("finite rotations: use paper_state(t, states), the map is not linear")

    def paper_state(self, t: np.ndarray, states: dict) -> tuple[np.ndarray, np.ndarray]:
        """(q, qd) (187, nt) from node states {node: (coords (nt, n), coords_t (nt, n))} at times t."""
        return paper_coordinates(self, np.asarray(t, dtype=float), states)

    def add_graphics(self, scale: float = 1.0, relative_to: str = "initial", colours: dict | None = None,
                     tiles: int = 24):
        """Draw the drive turning (`graphics.add_ffrf_graphics`); `multibody.graphics.add_graphics` calls it."""
        from .graphics import add_ffrf_graphics

        return add_ffrf_graphics(self, scale, relative_to, colours, tiles)

    def current_paper_state(self, t: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        st = current_state(self.mbs, self.state_nodes)
        q, qd = self.paper_state(np.array([t]), {n: (c[None, :], v[None, :]) for n, (c, v) in st.items()})
        return q[:, 0], qd[:, 0]


def static_configuration(model: DriveModel, options: BuildOptions, q_start: np.ndarray) -> tuple[dict, dict]:
    """The finite-rotation drive's static equilibrium under the steady loads, nothing spinning (Exudyn's static
    solver on the ``static`` build, started from q_start carried into finite rotations): node -> coordinates,
    and what the solve reported (gauge torque: the loads' imbalance on the rolling mode)."""
    import exudyn as exu

    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    b = FFRFDriveBuilder(mbs, model, FFRFOptions.from_value(options.ffrf_modes), static=True,
                         torque=steady_torque(model), backlash=options.mesh == "backlash", creep=options.creep,
                         damping_factor=RELAX_DAMPING)
    b.build()
    mbs.Assemble()
    at_rest(b, q_start)  # the gauge holds the chain where it starts
    mbs.SetPreStepUserFunction(b.hub.pre_step)
    mbs.SetPostStepUserFunction(b.hub.post_step)
    mbs.Assemble()
    b.hub.pre_step(mbs, 0.0)
    # dynamic relaxation: large steps with full numerical dissipation (spectral radius 0) kill every
    # vibration within a few steps; nothing spins, so the kept Jacobian stays valid
    from .solver_settings import settings

    chunks, change = 0, np.inf
    while chunks < RELAX_CHUNKS and change > RELAX_TOL:  # until the mesh force has stopped moving
        sim = settings(RELAX_S, RELAX_H, RELAX_S, chunks * RELAX_S, spectral_radius=0.0)
        sim.timeIntegration.newton.relativeTolerance = 1e-10
        b.hub.record.clear()
        with contextlib.redirect_stdout(io.StringIO()):
            ok = mbs.SolveDynamic(sim, solverType=exu.DynamicSolverType.GeneralizedAlpha, updateInitialValues=True)
        F = b.hub.recorded()[:, 3]
        change = float(np.ptp(F[len(F) // 2:]) / abs(F[-1]))
        chunks += 1
    b.hub.update(0.0)
    gauge = float(np.asarray(mbs.GetObjectOutput(b.items.objects["static_gauge"],
                                                 exu.OutputVariableType.TorqueLocal))[0])
    state = current_state(mbs, range(mbs.systemData.NumberOfNodes()))
    speed = max(float(np.abs(v).max()) for _, v in state.values())
    return {n: c for n, (c, _) in state.items()}, {
        "converged": bool(ok) and change <= RELAX_TOL, "relaxation_s": chunks * RELAX_S, "relaxation_h_s": RELAX_H,
        "mesh_force_change_last_half_chunk_rel": change, "largest_rate_left": speed,
        "mesh_force_N": b.hub.state.force, "gauge_torque_Nm": gauge, "steady_torque_Nm": model.torque.M_steady}


def build_ffrf(model: DriveModel, options: BuildOptions | None = None, q0: np.ndarray | None = None,
               fault: bool = True, torque_scale: float = 1.0, h: float = 1e-5,
               spectral_radius: float = SPECTRAL_RADIUS, static: bool = True,
               load_jacobians: bool = True) -> FFRFDrive:
    """A new system with the finite-rotation drive in steady rolling around q0 (default: the static state);
    assembled. The start is the relative equilibrium of the drive integrated at the step h with the spectral
    radius (`relative_equilibrium`), from the static configuration (``static=False``: from q0 carried into
    finite rotations). The run's t = 0 (the fault, eq. 34) is solver time ``drive.t_fault`` = 0."""
    import exudyn as exu

    from .solver_settings import settings

    opt = options or BuildOptions(bodies="ffrf")
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    b = add_ffrf_drive(mbs, model, opt, torque_law(model, fault and opt.torque, torque_scale, 0.0), load_jacobians)
    mbs.Assemble()
    q_start = model.static_state if q0 is None else np.asarray(q0, dtype=float)
    if static:
        coords, static_info = static_configuration(model, opt, q_start)
        # coordinates only: the relative equilibrium sets the rolling velocities
        apply_state(mbs, {n: (c, np.zeros(np.size(c))) for n, c in coords.items()})
    else:
        static_info = {}
        apply_state(mbs, initial_state(b, q_start))
    mbs.SetPreStepUserFunction(b.hub.pre_step)
    mbs.SetPostStepUserFunction(b.hub.post_step)
    mbs.Assemble()
    b.hub.pre_step(mbs, 0.0)
    kin = rolling_kinematics(b, h, spectral_radius)
    q_guess = np.array(mbs.systemData.GetODE2Coordinates(configuration=exu.ConfigurationType.Initial), dtype=float)
    q, v, start_info = relative_equilibrium(b, kin, settings(10 * h, h, 10 * h, spectral_radius=spectral_radius),
                                            q_guess)
    if not start_info["converged"]:
        warnings.warn(f"FFRF start: the relative equilibrium was not reached (acceleration residual "
                      f"{start_info['acceleration_residual']:.3g} of rolling accelerations up to "
                      f"{start_info['rolling_accelerations_max']:.3g}); the run starts off steady rolling", stacklevel=2)
    apply_state(mbs, {k: (q[i], v[i]) for k, i in kin.ltg.items()})
    mbs.Assemble()
    b.hub.pre_step(mbs, 0.0)
    om_R, om_W = rolling_spins(model)
    drive = FFRFDrive(model=model, SC=SC, mbs=mbs, items=b.items, options=opt, P=np.zeros((0, 0)),
                      R=np.zeros((0, 0)), builder=b, bodies=b.bodies, hub=b.hub, omega_R=om_R, omega_W=om_W,
                      t_fault=0.0, q_start=q_start, start={"static": static_info, **start_info})
    b.items.ffrf_drive = drive  # graphics.add_graphics(mbs, model, items) finds the drive here
    return drive
