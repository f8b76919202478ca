"""The MPS simulation: owns the state, the step (named stages) and the loop; what a run writes is
in ``mps._outputs``, its checkpoints in ``mps._checkpoint``.

One step (Koshizuka & Oka 1996; seed 2.(2)):
  predict         u* = u + dt sum(effects' accelerations),  r* = r + dt u*      (seed eqs. (8)-(9))
  detect surface  n*_i = sum w(|r*_ij|),  free surface where n*_i < beta n0      (seed eqs. (5), (15))
  solve pressure  sum w (p_i - p_j) = (lambda n0_lap rho / (2 d dt^2)) (n*_i - n0)/n0  (seed eq. (13))
  correct         u' = -(dt/rho) <grad p>,  u = u* + u',  r = r* + dt u'        (seed eqs. (3), (10))
with dt = min(alpha_dt d0 / v_max, dt_max) (seed eq. (14)).
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path

import numba
import numpy as np

from fishway import (
    FolderLock,
    RunDirectory,
    RunFileError,
    Scene,
    StopRequest,
    claim_folder,
    dump_toml,
    folder_tool,
    now_utc,
    provenance,
    read_json,
    scene_file_tree,
)

from . import kernels as K
from ._budget import DT_FLOOR, check_frames, check_size, check_steps, free_fall_speed, reference_dt
from ._checkpoint import checkpoint_state, restore_state
from ._checks import check_mps_scene, load_scene
from ._constants import Constants
from ._diagnostics import SCENE_DIAGNOSTICS
from ._effects import build_effects
from ._geometry import build_particles, inside_solid
from ._memory import keep_freed_memory
from ._neighbours import NeighbourList
from ._outputs import frame_data, run_summary, series_row, step_plan
from ._pressure import PPESystem, SolveResult, make_solver, solve_pressure
from ._sensors import PressureSensors
from .stages import GRADIENTS, LAPLACIANS, REGULARISERS, SOURCES, SURFACES


class SimulationError(RuntimeError):
    """The run cannot go on (a pressure solve failed, a value became non-finite, the time step
    collapsed); the message names the time, the step and the likely scene key."""


class RunInterrupted(KeyboardInterrupt):
    """SIGINT or SIGTERM stopped the run at a step boundary, after a checkpoint there: ``--resume``
    continues it bit for bit.  ``exit_code`` is the shell's status for the signal (130, 143)."""

    def __init__(self, signal_name: str, exit_code: int, t: float, steps: int):
        super().__init__(f"at t = {t:.6g} s, step {steps}, checkpointed there")
        self.signal_name, self.exit_code, self.t, self.steps = signal_name, exit_code, t, steps


BLOW_UP_KEYS = "numerics.courant (smaller), numerics.gradient ('corrected_shell') or numerics.collision"
"""What to change when a flow blows up, as the errors say."""


class _StageTimer:
    """``with sim._timed(name):`` adds the block's wall time and one call to sim.timers[name]
    (a plain class: a generator context manager costs microseconds, ~11 times a step)."""

    __slots__ = ("sim", "name", "t0")

    def __init__(self, sim: "Simulation", name: str):
        self.sim, self.name, self.t0 = sim, name, 0.0

    def __enter__(self):
        self.t0 = time.perf_counter()

    def __exit__(self, *exc):
        timers = self.sim.timers
        rec = timers.get(self.name)
        if rec is None:
            rec = timers[self.name] = [0.0, 0]
        rec[0] += time.perf_counter() - self.t0
        rec[1] += 1
        return False


class Simulation:
    """A scene's particles advanced step by step; ``run`` loops to the scene's end time."""

    def __init__(self, scene: Scene, out: str | Path | None = None, progress: bool = False, log=None,
                 initial: tuple[np.ndarray, np.ndarray, str] | None = None):
        """``initial``: (positions, velocities, where from) of the fluid particles to start from
        instead of the scene's water at rest (``mps._initial``); walls and dummies stay the scene's."""
        keep_freed_memory()  # each step's MiB of scratch is reused, not page-faulted in again
        check_mps_scene(scene)
        check_size(scene)  # before the lattice is cut: a refusal with the estimate, not a MemoryError
        self.scene = scene
        self.consts = Constants.of(scene)
        self.d0 = self.consts.d0
        self.particles = build_particles(scene)
        if initial is not None:
            self.particles = self.particles.with_fluid(initial[0])
        self.initial_origin = None if initial is None else initial[2]
        P = self.particles
        self.n_fluid, self.n_solve, self.n_total = P.n_fluid, P.n_solve, P.n
        self.pos = P.pos.copy()
        self.vel = np.zeros_like(self.pos)
        if initial is not None:
            self.vel[: self.n_fluid] = initial[1]
        initial_speed = math.sqrt(K.max_speed2(self.vel, self.n_fluid))
        check_steps(scene, initial_speed)
        self._dt_floor = DT_FLOOR * reference_dt(scene, free_fall_speed(scene, initial_speed))[0]
        self.p = np.zeros(self.n_total)
        self.n = np.zeros(self.n_total)
        self.status = np.zeros(self.n_solve, np.int8)
        self.passes = np.zeros(self.n_fluid, np.int64)
        """Net downstream crossings of the periodic cut per fluid particle."""
        self.t = 0.0
        self.steps = 0
        self.collisions = 0
        self._assemble_effects()
        self.step_dt = 0.0
        """The dt of the step being taken (effects with a state of their own advance by it)."""
        periodic = next((e for e in self.boundaries if e.name == "periodic"), None)
        num = scene.numerics
        self.neighbours = NeighbourList(
            cutoff=max(self.consts.re_nd, self.consts.re_lap),
            skin=num.neighbour_skin * self.d0,
            n_rows=self.n_solve,
            n_moving=self.n_fluid,
            translation=None if periodic is None else periodic.translation,
            near_cutoff=self.consts.re_nd,
        )
        if periodic is not None:
            self.neighbours.set_periodic_span(periodic.x0, periodic.length)
        self.pressure_solver = make_solver(num.pressure.solver)
        self.grad_coeff = self.consts.dim / self.consts.n0_nd
        # The stages' registered options (``mps._stages``), built once for this simulation.
        self.gradient_option = GRADIENTS[num.gradient]
        self.gradient = self.gradient_option.build(self)
        self.ppe_source = SOURCES[num.source].build(self)
        self._min_count = SURFACES[num.surface].build(self)
        self._laplacian, self._laplacian_sum = LAPLACIANS[num.laplacian].build(self)
        self.regularisers = [(name, REGULARISERS[name].build(self)) for name in num.regularisation]
        self.regularised = 0
        """Particles the regularisers moved (DS pairs, shifted particles), summed over the steps."""
        self.scene_diagnostics = SCENE_DIAGNOSTICS[scene.scene.diagnostics]
        self.sensors = PressureSensors(scene, self.consts.re_nd)
        self.timers: dict[str, list[float]] = {}
        self._stage_timers: dict[str, _StageTimer] = {}
        self.ppe = {"solves": 0, "iterations": 0, "max_iterations": 0, "max_residual": 0.0, "failures": 0}
        self._ppe_since_output = [0, 0]  # iterations, solves
        self.rows: list[dict] = []
        self.frames: list = []
        self.last_solve = SolveResult(0, 0.0, True)
        self.out = None
        self._lock: FolderLock | None = None
        if out is not None:
            check_frames(scene, self.n_total, out)
            self.out = RunDirectory(claim_folder(out, "mps"))
        if self.out is not None and initial is not None and not (self.out.path / self.out.INITIAL).exists():
            self.out.write_initial(self.pos[: self.n_fluid], self.vel[: self.n_fluid], initial[2])
        self.progress = progress
        self.log = log if log is not None else (lambda msg: print(msg, file=sys.stderr))
        self.output_index = 0
        self.wall_time = 0.0
        self.first_step_wall = None
        self._dt_last = 0.0
        self._force_rebuild = False
        self._last_checkpoint_wall = time.perf_counter()
        self._session_started: str | None = None
        self._t_session_start = 0.0
        self.neighbours.update(self.pos)
        K.number_density(self.pos, self.neighbours.near_arrays, self.n_solve, self.consts.re_nd, self.n)

    def _assemble_effects(self) -> None:
        """The declared effects (only those are built), sorted by the hooks they take part in."""
        self.effects = build_effects(self.scene, self.consts)
        self.accelerations = [e for e in self.effects if e.stage == "predict"]
        viscosity = next((e for e in self.accelerations if e.name == "viscosity"), None)
        closure = next((e for e in self.accelerations if e.absorbs_viscosity), None)
        if viscosity is not None and closure is not None:
            closure.fold_viscosity(viscosity.nu)  # one stress sweep for nu + nu_t
            self.accelerations.remove(viscosity)
        self.boundaries = [e for e in self.effects if e.stage == "boundary"]
        self._accelerations_need_neighbours = any(e.needs_neighbours for e in self.accelerations)
        self._dt_limited = [e for e in self.effects if e.limits_dt]
        self._stateful = [e for e in self.effects if e.has_state]

    # ---------------------------------------------------------------------------------------
    def plan(self) -> list[str]:
        """The assembled step, as the log prints it: only declared effects appear."""
        return step_plan(self)

    def _timed(self, name: str) -> "_StageTimer":
        timer = self._stage_timers.get(name)
        if timer is None:
            timer = self._stage_timers[name] = _StageTimer(self, name)
        return timer

    def escaped_mask(self) -> np.ndarray:
        """Fluid particles outside the tank interior and not inside a solid (gone over a wall)."""
        pos = self.pos[: self.n_fluid]
        b = self.particles.interior
        outside = (pos[:, 0] < b.x0) | (pos[:, 0] > b.x1) | (pos[:, 1] < b.y0)
        return outside & ~inside_solid(pos, self.particles.solids)

    def nominal_dt(self) -> float:
        """Seed eq. (14): dt = min(alpha_dt d0 / v_max, dt_max)."""
        num = self.scene.numerics
        vmax = math.sqrt(K.max_speed2(self.vel, self.n_fluid))
        dt = num.dt_max if vmax == 0.0 else min(num.courant * self.d0 / vmax, num.dt_max)
        for eff in self._dt_limited:  # e.g. the explicit diffusion of a k-epsilon eddy viscosity
            dt = min(dt, eff.dt_limit())
        return dt

    # ---------------------------------------------------------------------------------------
    # The four stages.

    def _update_neighbours(self) -> None:
        with self._timed("neighbours"):
            self.neighbours.update(self.pos, force=self._force_rebuild)
            self._force_rebuild = False

    def predict(self, dt: float) -> None:
        nf = self.n_fluid
        if self._accelerations_need_neighbours:
            self._update_neighbours()
        self.step_dt = dt
        with self._timed("predict"):
            acc = np.zeros((nf, 2))
            for eff in self.accelerations:
                with self._timed(f"effect.{eff.name}"):
                    eff.accelerate(self, acc)
            K.advance(self.pos, self.vel, acc, dt, nf)
            self._wrap()
        col = self.scene.numerics.collision
        if col is not None:
            self._update_neighbours()
            with self._timed("collision"):
                self.collisions += K.collide(
                    self.pos, self.vel, self.neighbours.near_arrays, nf, self.n_solve,
                    col.distance * self.d0, (col.wall_distance or col.distance) * self.d0, col.restitution, dt,
                )

    def detect_surface(self) -> None:
        self._update_neighbours()
        with self._timed("detect_surface"):
            num = self.scene.numerics
            self.ppe_source.sweep()  # n* (and what else the source needs) in one neighbour sweep
            K.ppe_status(
                self.pos, self.neighbours.arrays, self.n_fluid, self.n_solve, self.n,
                num.beta * self.consts.n0_nd, self.consts.re_nd, self._min_count, self.consts.re_lap, self.status,
            )

    def solve_pressure(self, dt: float) -> None:
        num = self.scene.numerics
        c = self.consts
        with self._timed("ppe_assembly"):
            unknown = self.status == K.UNKNOWN
            scale = self._laplacian_sum * self.scene.fluid.density / (2 * c.dim * dt * dt)
            source = self.ppe_source.source(dt)
            upper, b = K.assemble_ppe(
                self.pos, self.neighbours.arrays, self.n_solve, self.status, source, c.re_lap, scale,
                scale * num.compressibility, self._laplacian,
            )
            x = np.where(unknown, self.p[: self.n_solve], 0.0)  # warm start from the last pressure
        with self._timed("ppe_solve"):
            pr = num.pressure
            try:
                res = solve_pressure(self.pressure_solver, PPESystem(upper, b), x, pr.rtol, pr.max_iterations,
                                     pos=self.pos[: self.n_solve], d0=self.d0)
            except (RuntimeError, ValueError, ArithmeticError) as e:  # e.g. SuperLU: "Factor is exactly singular"
                raise SimulationError(f"the pressure solve failed at step {self.steps + 1}, t = {self.t:.6g} s "
                                      f"({pr.solver}: {e}); see {BLOW_UP_KEYS} or numerics.pressure.solver") from None
        st = self.ppe
        st["solves"] += 1
        st["iterations"] += res.iterations
        st["max_iterations"] = max(st["max_iterations"], res.iterations)
        st["max_residual"] = max(st["max_residual"], res.residual)
        self._ppe_since_output[0] += res.iterations
        self._ppe_since_output[1] += 1
        self.last_solve = res
        if not res.converged:
            st["failures"] += 1
            n_unknown = int(unknown.sum())
            msg = (
                f"pressure solve did not converge at step {self.steps + 1}, t = {self.t:.6g} s: "
                f"residual {res.residual:.3g} > rtol {pr.rtol:g} after {res.iterations} iterations "
                f"({pr.solver}, {n_unknown} unknowns)"
            )
            if pr.on_failure == "stop":
                raise SimulationError(msg)
            self.log("warning: " + msg)
        self.p[: self.n_solve] = x
        if num.clip_negative_pressure:
            np.maximum(self.p, 0.0, out=self.p)

    def pressure_gradient(self, repulsion: bool = True) -> np.ndarray:
        """(n_fluid, 2) <grad p> of the scene's gradient from the current pressure and positions.
        ``repulsion=False`` leaves out a gradient's own repulsion term (``corrected_shell``'s: its
        GC term alone), for the stability probe's energy budget."""
        grad = np.empty((self.n_fluid, 2))
        self.gradient(grad, repulsion)
        return grad

    def correct(self, dt: float) -> None:
        with self._timed("correct"):
            grad = self.pressure_gradient()
            K.apply_pressure_correction(self.pos, self.vel, grad, -dt / self.scene.fluid.density, dt, self.n_fluid)
            self._wrap()

    def regularise(self, dt: float) -> None:
        """The scene's particle regularisers (``numerics.regularisation``), in order."""
        for name, regularise in self.regularisers:
            self._update_neighbours()
            with self._timed(f"regularise.{name}"):
                self.regularised += regularise(dt)
                self._wrap()

    def _wrap(self) -> None:
        for b in self.boundaries:
            moved = b.wrap(self.pos, self.n_fluid, self.passes)
            if moved is not None:  # re-point the wrapped particles' pairs instead of rebuilding
                sigma = np.zeros(self.n_total, np.int8)
                sigma[: self.n_fluid] = moved
                if not self.neighbours.shift_images(sigma):
                    self._force_rebuild = True

    def _check_finite(self, stage: str) -> None:
        if not K.all_finite(self.pos, self.vel, self.n_fluid):
            raise SimulationError(f"non-finite particle position or velocity at step {self.steps + 1}, "
                                  f"t = {self.t:.6g} s ({stage}): the flow blew up; see {BLOW_UP_KEYS}")

    def step(self, dt: float) -> None:
        t0 = self.t
        self.predict(dt)
        self._check_finite("after the predictor")  # before the pressure solve takes in NaN
        self.detect_surface()
        self.solve_pressure(dt)
        self.correct(dt)
        if self.regularisers:
            self.regularise(dt)
        self._check_finite("after the correction")
        self.t += dt
        self.steps += 1
        self._dt_last = dt
        if not self.t > t0:
            raise SimulationError(f"the time no longer advances at step {self.steps}, t = {t0:.6g} s: dt = {dt:.3g} s "
                                  "is below the resolution of t; raise numerics.dt_max")

    def checked_dt(self) -> float:
        """The nominal dt, or a SimulationError where it has collapsed below the floor (``DT_FLOOR``
        of the scene's starting step): the flow has blown up."""
        dt = self.nominal_dt()
        if dt < self._dt_floor:
            vmax = math.sqrt(K.max_speed2(self.vel, self.n_fluid))
            limit = next((e for e in self._dt_limited if e.dt_limit() <= dt), None)
            why = (f"{limit.name}'s stability limit" if limit is not None else f"the fastest particle, {vmax:.3g} m/s")
            raise SimulationError(
                f"the time step collapsed to {dt:.3g} s ({why}; floor {self._dt_floor:.3g} s) at step {self.steps}, "
                f"t = {self.t:.6g} s: the flow blew up; see {BLOW_UP_KEYS}")
        return dt

    # ---------------------------------------------------------------------------------------
    # Outputs.

    def output_times(self) -> np.ndarray:
        r = self.scene.run
        k = int(math.floor(r.end_time / r.output_interval + 1e-9))
        times = [i * r.output_interval for i in range(k + 1)]
        if r.end_time - times[-1] > 1e-9 * r.end_time:
            times.append(r.end_time)
        return np.array(times)

    def record(self) -> dict:
        """The output row of this time (``series.csv``), and its frame where the scene writes frames."""
        row = series_row(self)
        self._ppe_since_output = [0, 0]
        self.rows.append(row)
        frame_time = self.output_index % self.scene.run.frame_every == 0
        if self.out is not None and (frame_time or self.output_index >= len(self.output_times()) - 1):
            self.out.write_series(self.rows)  # dense rows between frames: with the checkpoints and the last row
            if self.scene.run.frames and frame_time:
                self.frames = self.out.write_frame(self.output_index, self.t, self.pos, frame_data(self), self.frames)
        return row

    def summary(self, status: str) -> dict:
        """``summary.json``: what ran, how long, the PPE's statistics and the last row."""
        return run_summary(self, status)

    # ---------------------------------------------------------------------------------------
    # Checkpoints.

    def checkpoint(self) -> None:
        """Write everything the next step depends on, so a resumed run repeats this one bit for bit."""
        if self.out is None:
            return
        self.out.write_series(self.rows)
        self.out.write_checkpoint(*checkpoint_state(self))
        self._last_checkpoint_wall = time.perf_counter()

    @property
    def completed(self) -> bool:
        return self.output_index >= len(self.output_times())

    @classmethod
    def start(cls, scene: Scene, out: str | Path, force: bool = False, progress: bool = False, log=None,
              initial: tuple[np.ndarray, np.ndarray, str] | None = None) -> "Simulation":
        """A new run of ``scene`` in ``out`` (the command line's ``run``), under the folder's lock.

        ``out`` must be new, empty or an MPS run folder that holds no run to lose: one stopped before
        its first checkpoint starts again from t = 0.  A folder with a checkpoint or a finished run
        is refused (continue it with ``resume``) unless ``force``, which starts it again; so is one
        holding files no tool of the suite wrote, unless ``force``.  Another tool's folder always."""
        log = log if log is not None else (lambda msg: print(msg, file=sys.stderr))
        check_size(scene)  # the guards that need no particles, before the folder is touched
        check_steps(scene, 0.0 if initial is None else float(np.sqrt((np.asarray(initial[1]) ** 2).sum(1).max())))
        rd = RunDirectory(claim_folder(out, "mps", force=force))
        lock = FolderLock(rd.path, "an MPS run").acquire()
        if rd.holds_run():
            try:
                finished = read_json(rd.path / rd.SUMMARY, "the run's summary").get("status") == "completed"
            except RunFileError:
                finished = False  # none, or cut short: not a finished run
            if (rd.has_checkpoint() or finished) and not force:
                lock.release()
                raise RunFileError(f"{rd.path}: already holds a run; continue it with --resume {rd.path}, "
                                   "start it again with --force, or choose another --out")
            log(f"{rd.path}: " + ("starting its run again (--force)" if rd.has_checkpoint() or finished else
                                  "holds a run stopped before its first checkpoint: starting it again from t = 0"))
            rd.clear_outputs()
            (rd.path / rd.SCENE).unlink(missing_ok=True)
            (rd.path / rd.INITIAL).unlink(missing_ok=True)
        sim = cls(scene, out=rd.path, progress=progress, log=log, initial=initial)
        sim._lock = lock
        return sim

    @classmethod
    def resume(cls, out: str | Path, progress: bool = False, log=None) -> "Simulation":
        """The run in ``out`` as its last checkpoint left it (from t = 0 if it stopped before its
        first one); every file it reads is checked, and a bad one is named in one line."""
        rd = RunDirectory(out)
        if not rd.path.is_dir():
            raise RunFileError(f"{rd.path}: no such run folder")
        if folder_tool(rd.path) != "mps" or not (rd.path / rd.SCENE).is_file():
            raise RunFileError(f"{rd.path}: not an MPS run folder (no scene.toml written by python -m mps run)")
        lock = FolderLock(rd.path, "an MPS run").acquire()
        try:
            scene = load_scene(rd.path / rd.SCENE)
            initial = rd.read_initial()
            if not rd.has_checkpoint():
                (log or (lambda m: print(m, file=sys.stderr)))(
                    f"{rd.path}: no checkpoint (the run stopped before its first one): starting it again from t = 0")
                rd.clear_outputs()
                sim = cls(scene, out=out, progress=progress, log=log, initial=initial)
                sim._lock = lock
                return sim
            arrays, meta = rd.read_checkpoint()
            sim = cls(scene, out=out, progress=progress, log=log, initial=initial)
            sim._lock = lock
            restore_state(sim, rd.path / rd.CHECKPOINT, arrays, meta)
        except BaseException:
            lock.release()
            raise
        return sim

    def close(self) -> None:
        """Let go of the run folder's lock (``start`` and ``resume`` take it; ``run`` lets go at its end)."""
        if self._lock is not None:
            self._lock.release()
            self._lock = None

    # ---------------------------------------------------------------------------------------
    # The loop.

    def run(self, until: float | None = None) -> dict:
        """Advance to the scene's end time (or to the output time ``until``, then checkpoint and
        return).  Output rows land exactly on the output times: the steps of each output interval
        are made equal, none longer than the nominal dt.

        The first checkpoint is taken at t = 0, then at the first output time past
        ``run.checkpoint_wall_seconds`` of wall time since the last.  SIGINT or SIGTERM finishes the
        step in hand, checkpoints at that step boundary and raises :class:`RunInterrupted`; a second
        signal stops at once (KeyboardInterrupt) and leaves the last checkpoint as it was."""
        if self.out is not None and self._lock is None:
            self._lock = FolderLock(self.out.path, "an MPS run").acquire()
        try:
            return self._run(until)
        finally:
            self.close()

    def _run(self, until: float | None) -> dict:
        times = self.output_times()
        end = self.scene.run.end_time if until is None else min(until, self.scene.run.end_time)
        if self.output_index == 0 and not self.rows:
            self._begin()
        clock = _Clock(self)
        status = "running"
        if self._session_started is None:  # one session a Simulation, however many run(until) calls
            self._session_started, self._t_session_start = now_utc(), self.t
        started = self._session_started
        self._write_provenance(started, None)
        stop = StopRequest()
        try:
            with stop:
                while self.output_index < len(times) and times[self.output_index] <= end + 1e-12:
                    if stop.signal is not None:  # between steps: the state is a step boundary's
                        break
                    if self._step_towards(float(times[self.output_index]), clock):
                        self._output_reached()
            if stop.signal is not None and not self.completed:
                status = "interrupted"
            else:
                status = "completed" if self.completed else "running"
        except SimulationError as e:
            status = f"failed: {e}"
            raise
        except KeyboardInterrupt:
            status = "stopped"  # mid-step: the last checkpoint stays the resume point
            raise
        finally:
            clock.close()
            summary = self.summary(status)
            if self.out is not None:
                if status in ("running", "interrupted", "completed"):
                    self.checkpoint()
                self.out.write_summary(summary)
                self._write_provenance(started, now_utc(), status)
        if status == "interrupted":
            raise RunInterrupted(stop.name, stop.exit_code, self.t, self.steps)
        return summary

    def _write_provenance(self, started: str, ended: str | None, status: str = "running") -> None:
        """This session's record in provenance.json (at its start, and again at its end)."""
        if self.out is not None:
            self.out.write_provenance(provenance(
                "mps", started, ended, scene=scene_file_tree(self.scene), threads={"numba": numba.get_num_threads()},
                extra={"status": status, "t_start": self._t_session_start, "t_end": self.t, "steps": self.steps}))

    def _begin(self) -> None:
        """t = 0: the scene and the plan written, the first row, the first checkpoint."""
        if self.out is not None:
            self.out.write_scene(dump_toml(scene_file_tree(self.scene)))
            for line in self.plan():
                self.log("plan | " + line)
        self.record()
        self.output_index = 1
        self.checkpoint()  # from here on the folder can always be resumed

    def _step_towards(self, t_next: float, clock: "_Clock") -> bool:
        """One step of the output interval ending at ``t_next``, the interval's steps made equal and
        none longer than the nominal dt; True once ``t_next`` is reached."""
        rem = t_next - self.t
        if rem > 1e-12 * max(t_next, 1.0):
            k = math.ceil(rem / self.checked_dt() - 1e-9)
            dt = rem / max(k, 1)
            self.step(dt)
            if k <= 1:
                self.t = t_next
            clock.tick(dt)
            if k > 1:
                return False
        self.t = t_next
        return True

    def _output_reached(self) -> None:
        self.record()
        self.output_index += 1
        # A solver's reused set-up starts afresh at every output time, where checkpoints are
        # taken (kept so that runs recorded before set-ups were checkpointed repeat bit for bit).
        self.pressure_solver.reset()
        if time.perf_counter() - self._last_checkpoint_wall > self.scene.run.checkpoint_wall_seconds:
            self.checkpoint()


class _Clock:
    """The run's wall time (kept in ``sim.wall_time`` across resumes) and its progress bar."""

    def __init__(self, sim: Simulation):
        self.sim = sim
        self.wall0 = self.last_post = time.perf_counter()
        self.wall_base = sim.wall_time
        self.steps0 = sim.steps
        self.bar = None
        if sim.progress:
            from tqdm import tqdm

            self.bar = tqdm(total=sim.scene.run.end_time, initial=sim.t, unit="s", unit_scale=False,
                            bar_format="{l_bar}{bar}| {n:.3f}/{total:.3f} s [{elapsed}<{remaining}{postfix}]",
                            file=sys.stderr, desc=sim.scene.name)

    def tick(self, dt: float) -> None:
        sim = self.sim
        sim.wall_time = self.wall_base + time.perf_counter() - self.wall0
        if sim.first_step_wall is None:
            sim.first_step_wall = sim.wall_time
        if self.bar is not None:
            self.bar.update(dt)
            now = time.perf_counter()
            if now - self.last_post > 0.5:
                self.bar.set_postfix_str(f"{(sim.steps - self.steps0) / (now - self.wall0):.0f} steps/s",
                                         refresh=False)
                self.last_post = now

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
        self.sim.wall_time = self.wall_base + time.perf_counter() - self.wall0


