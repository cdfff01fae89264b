"""The energy balance of a run: ``max |E(t) - E(0) - ∫ q̇ᵀ(u - f) dt|``, friction included.

Input: the samples of a run (time, state, inputs, E, T) and the FMU. Output: an
:class:`EnergyResult`: the balance, the work of the inputs, the work dissipated by friction,
and whether the run was conservative (then the balance is the plain drift ``max|E - E0|``).

The FMU does not output the friction f. A second, model-exchange instance of the same FMU (the
*probe*, with the run's parameters) finds the powers from what any fmugen FMU exposes, the
accelerations ``q̈(q, q̇, w)`` (``der(qd[k])``) and the kinetic energy T, exactly up to round-off:

* ``M q̈ = τ(w) - c(q, q̇) - g(q) - f(q, q̇)`` with c even in q̇ and the friction f odd
  (viscous ``b q̇`` and Coulomb ``F_c tanh(q̇/v)`` are), so ``M⁻¹f = -(q̈(q, q̇, 0) - q̈(q, -q̇, 0))/2``
  and ``M⁻¹τ = q̈(q, q̇, w) - q̈(q, q̇, 0)`` for all inputs w (generalized forces and external forces);
* T is a quadratic form in q̇, so ``q̇ᵀ M v = (T(q, q̇ + s v) - T(q, q̇ - s v)) / 2s`` for any s.

Hence ``q̇ᵀf`` and ``q̇ᵀτ`` at any state. The integral runs over each step with Simpson's rule at
the midpoint of the cubic Hermite interpolant of the state (from the samples and their
derivatives), so the quadrature error, O(h⁴), stays below the integrator's. The inputs are held
over each step, as they are in the run: the FMU holds them in co-simulation, and FMPy sets them
only at communication points in model exchange too. A non-conservative force that is even in
q̇ (a constant force written into a Lagrangian's ``forces``) would count as conservative and
show up in the balance; so do the parts of ground contact forces that are not odd in q̇ (the
damping times the sliding friction, the clipping at f_n = 0), which the result then says. Without a
model-exchange interface only ``∫ q̇ᵀu dt`` (trapezoidal) is available, and the result says so.
"""
from __future__ import annotations

import math
from ctypes import c_double, c_uint
from dataclasses import dataclass

from .fmi import Unpacked


@dataclass(frozen=True)
class Layout:
    """Where a run's energy data are: the state vector's names (FMI order), the indices of the
    velocities in it, the inputs, and for each input ``u[k]`` the state index of ``qd[k]``."""

    states: tuple[str, ...]
    velocity: tuple[int, ...]
    inputs: tuple[str, ...]
    u_velocity: tuple[int, ...]  # -1 for inputs other than u[k] (external forces)
    contacts: bool = False  # the FMU has ground contact points (outputs contact.<point>.penetration)
    stops: bool = False  # the FMU has joint stops (outputs stop_mode[k])

    @staticmethod
    def of(fmu: Unpacked) -> "Layout | None":
        """The layout of an fmugen FMU; ``None`` if it lacks ``E``, ``T`` or ``q``/``qd`` states."""
        md = fmu.model_description
        states = tuple(d.variable.derivative.name for d in md.derivatives
                       if getattr(d.variable, "derivative", None) is not None)
        if not states or not {"E", "T"} <= set(fmu.variables):
            return None
        if not all(s.startswith(("q[", "qd[")) for s in states):
            return None
        index = {s: i for i, s in enumerate(states)}
        inputs = tuple(fmu.names("input"))
        contacts = any(n.startswith("contact.") and n.endswith(".penetration") for n in fmu.variables)
        stops = any(n.startswith("stop_mode[") for n in fmu.variables)
        return Layout(states, tuple(i for i, s in enumerate(states) if s.startswith("qd[")), inputs,
                      tuple(index.get("qd" + n[1:], -1) if n.startswith("u[") else -1 for n in inputs), contacts,
                      stops)

    def record(self) -> list[str]:
        """The variables a run must record for the balance."""
        return [*self.states, *self.inputs, "E", "T"]

    def input_power(self, x: list[float], w: list[float]) -> float | None:
        """``q̇ᵀu`` if only generalized forces act (else ``None``: external forces need the probe)."""
        total = 0.0
        for k, value in zip(self.u_velocity, w):
            if value:
                if k < 0:
                    return None
                total += x[k] * value
        return total


class Probe:
    """A model-exchange instance evaluating derivatives and T at given states (see the module).

    It calls the FMU's functions through FMPy's ctypes prototypes with preallocated buffers and
    does its arithmetic on plain floats, so an evaluation costs little beside the FMU's own work."""

    def __init__(self, fmu: Unpacked, layout: Layout) -> None:
        self.fmu = fmu.instance("me", "fmugen-energy-probe", quiet=True)
        self.unpacked, self.layout = fmu, layout
        self.v3 = fmu.fmi_version == 3
        self.nx, self.nw = len(layout.states), len(layout.inputs)
        self.x, self.dx, self.t = (c_double * self.nx)(), (c_double * self.nx)(), (c_double * 1)()
        self.w = (c_double * self.nw)()
        self._w: list[float] = [0.0] * self.nw
        self._t_vr = (c_uint * 1)(fmu.variables["T"].valueReference)  # fmi2/fmi3ValueReference: unsigned int
        self._w_vr = (c_uint * self.nw)(*(fmu.variables[n].valueReference for n in layout.inputs))
        table = self.fmu._functions
        v = "fmi3" if self.v3 else "fmi2"
        self._set_x = table[f"{v}SetContinuousStates"]
        self._get_dx = table["fmi3GetContinuousStateDerivatives" if self.v3 else "fmi2GetDerivatives"]
        self._get_real = table["fmi3GetFloat64" if self.v3 else "fmi2GetReal"]
        self._set_real = table["fmi3SetFloat64" if self.v3 else "fmi2SetReal"]

    def _check(self, status: int, what: str) -> None:
        if status > 1:
            from ..errors import FmugenError

            log = self.fmu.fmugen_log.last_error()
            raise FmugenError(f"{self.unpacked.path}: energy probe: {what} failed" + (f": {log}" if log else ""))

    def start(self, start_time: float, start_values: dict[str, float]) -> None:
        """(Re)initialize with the run's start values (parameters matter) and enter CT mode."""
        from fmpy.simulation import apply_start_values

        f, md = self.fmu, self.unpacked.model_description
        f.fmugen_log.errors.clear()
        values = {k: v for k, v in start_values.items() if k not in self.layout.inputs}
        try:
            f.reset()
            if self.v3:
                apply_start_values(f, md, values)
                f.enterInitializationMode(startTime=start_time)
                f.exitInitializationMode()
                f.updateDiscreteStates()
            else:
                f.setupExperiment(startTime=start_time)
                apply_start_values(f, md, values)
                f.enterInitializationMode()
                f.exitInitializationMode()
                f.newDiscreteStates()
            f.enterContinuousTimeMode()
        except Exception as exc:  # FMPy raises FMICallException; the FMU logged why
            from ..errors import FmugenError

            reason = f.fmugen_log.last_error() or str(exc)
            raise FmugenError(f"{self.unpacked.path}: initialization failed: {reason}") from None
        self._push_inputs([0.0] * self.nw)

    def _push_inputs(self, w: list[float]) -> None:
        self._w = list(w)
        if self.nw:
            self.w[:] = self._w
            n = self.nw
            args = (self._w_vr, n, self.w, n) if self.v3 else (self._w_vr, n, self.w)
            self._check(self._set_real(self.fmu.component, *args), "setting the inputs")

    def derivative(self, x: list[float], w: list[float]) -> list[float]:
        """The state derivative at ``x`` with the inputs ``w``."""
        if w != self._w:
            self._push_inputs(w)
        self.x[:] = x
        c = self.fmu.component
        self._check(self._set_x(c, self.x, self.nx), "setting the state")
        self._check(self._get_dx(c, self.dx, self.nx), "the derivatives")
        return self.dx[:]

    def kinetic(self, x: list[float]) -> float:
        """T at ``x``."""
        self.x[:] = x
        c = self.fmu.component
        self._check(self._set_x(c, self.x, self.nx), "setting the state")
        self._check(self._get_real(c, *((self._t_vr, 1, self.t, 1) if self.v3 else (self._t_vr, 1, self.t))), "T")
        return self.t[0]

    def momentum_dot(self, x: list[float], v: list[float]) -> float:
        """``q̇ᵀ M v`` for v over the velocities, from two values of T (exact: T is quadratic in q̇)."""
        vel = self.layout.velocity
        vv = sum(a * a for a in v)
        qq = sum(x[i] * x[i] for i in vel)
        if vv == 0.0 or qq == 0.0:
            return 0.0
        s = math.sqrt(qq / vv)
        up, down = list(x), list(x)
        for i, a in zip(vel, v):
            up[i] += s * a
            down[i] -= s * a
        return (self.kinetic(up) - self.kinetic(down)) / (2.0 * s)

    def powers(self, x: list[float], w: list[float]) -> tuple[list[float], float, float]:
        """The state derivative, the input power ``q̇ᵀτ(w)`` and the friction power ``q̇ᵀf`` at x."""
        vel = self.layout.velocity
        dx = self.derivative(x, w)
        forced = any(w)
        zero = [0.0] * self.nw
        free = self.derivative(x, zero) if forced else dx
        mirror = list(x)
        for i in vel:
            mirror[i] = -x[i]
        back = self.derivative(mirror, zero)
        friction = self.momentum_dot(x, [-0.5 * (free[i] - back[i]) for i in vel])
        if not forced:
            return dx, 0.0, friction
        p_in = self.layout.input_power(x, w)
        if p_in is None:
            p_in = self.momentum_dot(x, [dx[i] - free[i] for i in vel])
        return dx, p_in, friction

    def free(self) -> None:
        """Release the instance."""
        try:
            self.fmu.terminate()
        except Exception:  # an instance in the error state may refuse; it is freed anyway
            pass
        self.fmu.freeInstance()


@dataclass(frozen=True)
class EnergyResult:
    """What a run's energy did (J). ``complete``: friction and every input were accounted for."""

    conservative: bool
    drift: float
    balance: float
    work_inputs: float
    dissipated: float
    max_kinetic: float
    complete: bool = True
    contacts: bool = False
    stops: bool = False

    def _relative(self, value: float) -> str:
        return f" ({value / self.max_kinetic:.3e} of max T)" if self.max_kinetic > 0 else " (T = 0 throughout)"

    def lines(self) -> list[str]:
        """The report's lines."""
        if not self.complete:
            head = "energy drift max|E - E0|" if self.conservative else "energy balance max|E - E0 - ∫q̇ᵀu dt|"
            value = self.drift if self.conservative else self.balance
            return [f"{head} = {value:.3e} J{self._relative(value)}",
                    "  friction and external forces not included (the FMU has no model-exchange interface)"]
        if self.conservative:
            lines = [f"energy drift max|E - E0| = {self.drift:.3e} J{self._relative(self.drift)}"
                     " (no inputs, no friction)"]
        else:
            balance = f"{self.balance:.3e} J{self._relative(self.balance)}"
            lines = [f"energy balance max|E - E0 - ∫q̇ᵀ(u - f) dt| = {balance}",
                     f"  work of the inputs {self.work_inputs:.6g} J, dissipated by friction {self.dissipated:.6g} J"]
        if self.contacts:  # (f is the part of the forces odd in q̇: module docstring)
            lines.append("  with contact points f counts their damping and sliding friction only where odd in q̇: "
                         "the balance is approximate, not a measure of the integrator's error")
        if self.stops:
            lines.append("  with joint stops the energy an impact or a penalty stop takes is not in f: "
                         "the balance includes it")
        return lines


class EnergyBalance:
    """Accumulates the balance sample by sample (constant memory). ``held_at_end``: a sample
    carries the input held over the step that ends there (co-simulation: FMPy reads the inputs
    after the step) rather than over the step that starts there (model exchange)."""

    def __init__(self, layout: Layout, probe: Probe | None, held_at_end: bool) -> None:
        self.layout, self.probe, self.held_at_end = layout, probe, held_at_end
        self.prev: tuple | None = None  # (t, x, w, w evaluated with, derivative, p_in, p_f)
        self.e0 = 0.0
        self.work_in = self.dissipated = 0.0
        self.drift = self.balance = self.max_t = 0.0
        self.inputs_zero = self.friction_zero = True

    def _eval(self, x: list[float], w: list[float]) -> tuple[list[float], float, float]:
        if self.probe is not None:
            return self.probe.powers(x, w)
        u = self.layout.u_velocity
        return x, sum(x[k] * v for k, v in zip(u, w) if k >= 0), 0.0

    def add(self, t: float, x: list[float], w: list[float], energy: float, kinetic: float) -> None:
        """One sample: time, state, inputs, E and T."""
        self.inputs_zero = self.inputs_zero and not any(w)
        self.max_t = max(self.max_t, kinetic)
        if self.prev is None:
            self.e0 = energy
            self.prev = (t, x, w, w, *self._eval(x, w))
            return
        t0, x0, w0, used, d0, p_in0, p_f0 = self.prev
        h = t - t0
        if h <= 0:
            return
        held = w if self.held_at_end else w0
        if held != used:
            d0, p_in0, p_f0 = self._eval(x0, held)
        d1, p_in1, p_f1 = self._eval(x, held)
        if self.probe is not None:
            mid = [0.5 * (a + b) + h / 8.0 * (da - db) for a, b, da, db in zip(x0, x, d0, d1)]
            _, p_in_m, p_f_m = self._eval(mid, held)
            self.work_in += h / 6.0 * (p_in0 + 4.0 * p_in_m + p_in1)
            self.dissipated += h / 6.0 * (p_f0 + 4.0 * p_f_m + p_f1)
            self.friction_zero = self.friction_zero and p_f0 == 0.0 and p_f_m == 0.0 and p_f1 == 0.0
        else:
            self.work_in += h / 2.0 * (p_in0 + p_in1)
        self.drift = max(self.drift, abs(energy - self.e0))
        self.balance = max(self.balance, abs(energy - self.e0 - self.work_in + self.dissipated))
        self.prev = (t, x, w, held, d1, p_in1, p_f1)

    def result(self) -> EnergyResult:
        """The balance so far."""
        conservative = self.inputs_zero and self.friction_zero
        return EnergyResult(conservative, float(self.drift), float(self.balance), float(self.work_in),
                            float(self.dissipated), float(self.max_t), complete=self.probe is not None,
                            contacts=self.layout.contacts, stops=self.layout.stops)
