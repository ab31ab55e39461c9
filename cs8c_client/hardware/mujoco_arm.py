"""The `mujoco` arm backend: the simulated TX90 cell (`sim.plant.Plant`) behind the Arm interface.

The plant's time stays in here: `write(now, …)` steps the plant until its time has caught up
with the cell's clock (one period per tick; more after a skipped cycle, as a real arm keeps
moving while the controller is late: over the missed periods the drive goes on along the last
set-point, extrapolated at its speed, for up to `EXTRAPOLATE_S`, and the late command takes
the last step; a longer silence leaves it to the servo's watchdog, which stops), then sends
what the strain gauges feel to the box over the gauge link (emulation only). `read(now)`
returns the state at `now`: joints, drive set-point, the measured tool tip, and the virtual
operator's truth for the telemetry (a late tick first lets the arm go on to `now`, as the
encoders of a real one would show it).

`step_after_tick` (set by the wiring on the wall clock, together with the sync task's hook):
`write` only takes the command, and the steps and the gauge send run in `after_tick`,
which the sync task calls right after the tick, in the slack before the next deadline. A real
arm moves by itself while the controller waits; the emulated one then costs the controller's
tick nothing, and its time is measured on its own (the sync task's `after_tick` figures). The
order is unchanged: the plant has stepped before the next tick reads it (`read` steps what is
still pending, should anything read before the sync task ran `after_tick`).
"""

from __future__ import annotations

import math

from cs8c_client.hardware.arm import ArmState, CommandMode, FloatArray, OperatorTruth
from cs8c_client.hardware.gauge_link import GaugeLink
from cs8c_client.hardware.registry import HardwareSpec
from cs8c_client.motion.cs8c_motion import COAST_MAX_S
from sim.plant import Plant

__all__ = ["EXTRAPOLATE_S", "MujocoArm"]

#: How long a skipped cycle's steps go on along the last set-point (s): the window the CS8C
#: motion layer's command coasts over too (one value, so herej() stays with the arm). Without it
#: a drive holding the last position (velocity mode: a zero speed) stops the arm within one
#: period: at 140 mm/s that is ~35 m/s² on the tool, which the wrist sensor reads as a 39 N jolt
#: (seen on the wall clock after a 9 ms stall: a transducer-saturation stop). A real drive
#: interpolates.
EXTRAPOLATE_S = COAST_MAX_S


class MujocoArm:
    """`Arm` over a MuJoCo `Plant`; `gauge` (optional) receives the sensor-site wrench."""

    def __init__(
        self, plant: Plant, *, gauge: GaugeLink | None = None, step_after_tick: bool = False
    ) -> None:
        self.plant = plant
        self.gauge = gauge
        self.step_after_tick = step_after_tick
        self._pending = 0  # plant steps written but not taken yet (step_after_tick)
        self._gauge_due = False
        self._period = plant.control_period
        self._t0: float | None = None  # the cell clock's `now` at the plant's time 0
        self._tip_site = plant.site_id("tool_tip")
        self.extra_steps = 0  # plant steps taken to catch up after skipped cycles
        self._extrapolate = max(0, math.floor(EXTRAPOLATE_S / self._period + 1e-9))
        self._last: tuple[FloatArray, FloatArray] | None = None  # the last (q_ref, qd_ref)
        self._next: tuple[FloatArray, FloatArray] | None = None  # written, not yet taken
        self._coasted = 0  # plant steps taken along `_last` since it was written

    @property
    def period_s(self) -> float:
        return self._period

    def read(self, now: float) -> ArmState:
        if self._pending:
            self._take_steps()  # nobody ran after_tick: the state must still be the stepped one
        p = self.plant
        if self._t0 is not None:  # a late tick: the arm moved on while nobody wrote, see it
            behind = math.floor((now - self._t0 - p.time) / self._period + 0.5)
            if behind > 0:
                self._coast(behind)
        x, y, z = p.data.site_xpos[self._tip_site].tolist()
        op = p.operator
        truth = None
        if op is not None:
            t = p.time
            fx, fy, fz = op.last_force_B.tolist()
            ix, iy, iz = op.intended_tip_B(t)[0].tolist()
            truth = OperatorTruth((fx, fy, fz), op.is_gripping(t), (ix, iy, iz))
        return ArmState(
            q=p.q,
            qd=p.qd,
            q_setpoint=p.q_setpoint,
            tip_B=(x, y, z),
            operator=truth,
        )

    def set_command_mode(self, mode: CommandMode) -> None:
        self.plant.set_mode(mode.value)

    async def write(self, now: float, q_ref: FloatArray, qd_ref: FloatArray) -> None:
        p = self.plant
        if self._t0 is None:
            self._t0 = now - p.time
        if self._pending:
            self._take_steps()
        self._next = (q_ref, qd_ref)
        due = now - self._t0 + self._period  # the plant time this write brings the cell to
        self._pending = max(1, math.floor((due - p.time) / self._period + 0.5))
        if not self.step_after_tick:
            await self.after_tick()

    async def after_tick(self) -> None:
        """Take the steps written, then send what the gauges feel (the sync task's hook)."""
        if self._pending:
            self._take_steps()
        if self._gauge_due:
            self._gauge_due = False
            await self.send_gauge()

    def _take_steps(self) -> None:
        steps, self._pending = self._pending, 0
        plant = self.plant
        # A skipped cycle: the missed periods came before this command (the controller was
        # late), so the drive goes on along the last set-point over them (unless `read` has
        # already seen it do so); the new command, a period ahead of the late tick, takes the
        # last step. (Taken first, a position-mode set-point ran all the missed periods' way
        # in one step and then past the plan: a speed spike and a back swing at each late tick.)
        self._coast(steps - 1)
        nxt = self._next
        if nxt is not None:
            plant.command(*nxt)
            self._last, self._next = nxt, None
            self._coasted = 0
        plant.step()
        self._gauge_due = True

    def _coast(self, steps: int) -> None:
        """``steps`` plant periods with no new command: along the last set-point at its speed
        for up to `EXTRAPOLATE_S` since it was written, then the servo's own hold."""
        if steps <= 0:
            return
        plant, last = self.plant, self._last
        for _ in range(steps):
            self._coasted += 1
            k = self._coasted
            if last is not None and k <= self._extrapolate:
                q_ref, qd_ref = last
                plant.command(q_ref + (k * self._period) * qd_ref, qd_ref)
            plant.step()
        self.extra_steps += steps
        self._gauge_due = True

    async def send_gauge(self) -> None:
        """Send what the gauges feel now to the box (emulation only; no link, no send)."""
        if self.gauge is not None:
            await self.gauge.send(self.plant.time, self.plant.sensor_wrench_S())

    async def close(self) -> None:
        if self.gauge is not None:
            self.gauge.close()


async def open_mujoco_arm(spec: HardwareSpec) -> MujocoArm:
    """The `mujoco` arm backend: the TX90 cell, with the gauge link when the spec names a port."""
    plant = Plant(control_period=spec.period_s, seed=spec.seed, operator=spec.operator)
    gauge = None
    if spec.gauge_port and spec.netbox is not None:
        gauge = GaugeLink(spec.netbox.host, spec.gauge_port)
        await gauge.open()
    arm = MujocoArm(plant, gauge=gauge)
    await arm.send_gauge()  # the box feels the tool's weight before the first tick
    return arm
