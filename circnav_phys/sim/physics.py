"""The pymunk side of the world: one disk body per agent, driven and read in batches.

Every agent is a pymunk circle of radius R_s on a dynamic body of mass 1 kg and infinite
moment, with a unique ``ShapeFilter(group=...)`` so that its own ray queries skip its
disk. Velocities (``record``) or servo forces (``solid``) are written for all bodies in
one ``pymunk.batch`` call and positions read back in one, through buffers kept for the
whole run (pymunk 7.4's ``batch.Buffer`` never frees its C arrays; the velocity buffer
is a numpy array registered once and rewritten in place). docs/physics.md says what each
contact mode means.

The agent-agent collision handler is registered once; its callbacks only record the pair
(exceptions raised inside a pymunk callback are swallowed), and the contact log reads
them after :meth:`Physics.step` returns. Obstacles (issue 15) are static shapes on the
space's static body, with a handler of their own for agent-obstacle touches. The space
runs single-threaded: pymunk's threaded solver is not deterministic.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
import numpy.typing as npt
import pymunk
import pymunk.batch as batch

from ..scenario.obstacles import OBSTACLE_COLLISION_TYPE, ObstacleGeometry, obstacle_shapes
from ._kernels import chipmunk

__all__ = ["AGENT_COLLISION_TYPE", "Physics"]

FloatArray = npt.NDArray[np.float64]

#: Collision type shared by every agent shape; the agent-agent handler is registered once.
AGENT_COLLISION_TYPE = 1
MASS = 1.0


class Physics:
    """The pymunk space of one run, with bodies addressed by the world's columns."""

    def __init__(self, safety_radius: float, contact: str, max_force: float) -> None:
        self.space = pymunk.Space()  # threads = 1: deterministic
        self.radius = safety_radius
        self.solid = contact == "solid"
        self.max_force = max_force
        self.begins: list[tuple[int, int]] = []  # pymunk's begin callbacks of this step
        self.obstacle_begins: list[tuple[int, int]] = []  # (column, obstacle index)
        self._obstacle_of: dict[pymunk.Shape, int] = {}
        self.separates = 0
        self._bodies: dict[int, pymunk.Body] = {}  # column -> body
        self._owner: dict[pymunk.Shape, int] = {}  # shape -> column
        self._read = batch.Buffer()
        self._write = batch.Buffer()
        self._servo_read = batch.Buffer()  # solid mode: current velocities
        self._servo_write = batch.Buffer()  # solid mode: forces
        self._vel = np.zeros(0)
        self._force = np.zeros(0)
        self._flat = np.zeros(0)  # pymunk's rows of positions (a view of _read's array)
        self.row_col = np.zeros(0, dtype=np.int64)  # pymunk's body order -> column
        self._c_data: tuple[Any, Any] | None = None  # c_handles' pmBatchedData
        #: set to 1 by a begin callback (agent or obstacle), for a compiled caller that
        #: cannot see ``begins`` (sim/batch.py shares its own array's element here)
        self.touched = np.zeros(1, dtype=np.int64)
        self.space.on_collision(AGENT_COLLISION_TYPE, AGENT_COLLISION_TYPE,
                                begin=self._on_begin, separate=self._on_separate)

    # ------------------------------------------------------------------ bodies

    def add_obstacles(self, geoms: Sequence[ObstacleGeometry]) -> None:
        """The obstacles as static shapes (circnav_phys.scenario.obstacles.obstacle_shapes): a
        ``record`` agent (a sensor shape) passes through them, pymunk still reporting
        the touch; a ``solid`` one is stopped by them."""
        if not geoms:
            return
        shapes = obstacle_shapes(geoms, self.space.static_body)
        self.space.add(*shapes)
        self._obstacle_of = {shape: k for k, shape in enumerate(shapes)}
        self.space.on_collision(AGENT_COLLISION_TYPE, OBSTACLE_COLLISION_TYPE,
                                begin=self._on_obstacle)

    def add(self, column: int, position: tuple[float, float], velocity: tuple[float, float]
            ) -> None:
        """A body for ``column`` (call :meth:`refresh` once the set is complete)."""
        body = pymunk.Body(MASS, math.inf)
        body.position = position
        shape = pymunk.Circle(body, self.radius)
        shape.collision_type = AGENT_COLLISION_TYPE
        shape.filter = pymunk.ShapeFilter(group=column + 1)  # its own rays skip its disk
        shape.elasticity = 0.0
        shape.friction = 0.0
        if self.solid:
            body.velocity = velocity
        else:
            shape.sensor = True
        self.space.add(body, shape)
        self._bodies[column] = body
        self._owner[shape] = column

    def remove(self, column: int) -> None:
        body = self._bodies.pop(column)
        shapes = list(body.shapes)
        self.space.remove(body, *shapes)
        for shape in shapes:
            self._owner.pop(shape, None)

    def refresh(self) -> None:
        """Map pymunk's native body order to columns (it changes on add and remove) and
        size the batch buffers for the current bodies."""
        by_body = {b.id: c for c, b in self._bodies.items()}
        self._read.clear()
        batch.get_space_bodies(self.space, batch.BodyFields.BODY_ID, self._read)
        ids = np.frombuffer(self._read.int_buf(), dtype=np.uintp).tolist()
        # -1: not an agent (the static body of the obstacles, which pymunk's batch lists
        # too); its velocity and force are written as zero and its position never read
        self.row_col = np.array([by_body.get(int(i), -1) for i in ids], dtype=np.int64)
        self._vel = np.zeros(2 * len(ids))
        self._write.set_float_buf(self._vel)  # registered once; rewritten in place
        self._force = np.zeros(2 * len(ids))
        self._servo_write.set_float_buf(self._force)
        self._read.clear()
        batch.get_space_bodies(self.space, batch.BodyFields.POSITION, self._read)
        self._flat = np.frombuffer(self._read.float_buf(), dtype=np.float64)

    # ------------------------------------------------------------------ one step

    @property
    def velocities(self) -> FloatArray:
        """The commanded velocity of every body (x, y per pymunk row), written in place
        by the world's actuation; :meth:`drive` hands it to pymunk."""
        return self._vel

    @property
    def positions(self) -> FloatArray:
        """Every body's position (x, y per pymunk row) after the last :meth:`step`."""
        return self._flat

    def drive(self, dt: float) -> None:
        """Hand the commanded velocities to pymunk: set them (``record``), or servo each
        body towards its velocity with a force clipped to ``max_force`` (``solid``)."""
        if not self.solid:
            batch.set_space_bodies(self.space, batch.BodyFields.VELOCITY, self._write)
            return
        vel = self._vel.reshape(-1, 2)
        self._servo_read.clear()
        batch.get_space_bodies(self.space, batch.BodyFields.VELOCITY, self._servo_read)
        current = np.frombuffer(self._servo_read.float_buf(), dtype=np.float64).reshape(-1, 2)
        force = MASS * (vel - current) / dt
        mag = np.hypot(force[:, 0], force[:, 1])
        scale = np.where(mag > self.max_force, self.max_force / np.maximum(mag, 1e-300), 1.0)
        self._force[:] = (force * scale[:, None]).ravel()
        batch.set_space_bodies(self.space, batch.BodyFields.FORCE, self._servo_write)

    def step(self, dt: float) -> None:
        """Advance pymunk by ``dt``, then read every position into :attr:`positions`."""
        self.space.step(dt)
        self._read.clear()
        batch.get_space_bodies(self.space, batch.BodyFields.POSITION, self._read)

    def c_handles(self) -> npt.NDArray[np.uint64]:
        """What a compiled call needs to do :meth:`drive` and :meth:`step` in ``record``
        mode (sim/_kernels/chipmunk.py's row of handles, on this run's own buffers: the
        same C calls; sim/batch.py steps a batch's spaces so). Valid for the whole run:
        the buffers and the space keep their addresses."""
        if self.solid:
            raise ValueError("a solid world's servo is computed in Python: no handles")
        if self._c_data is None:
            self._c_data = (  # kept alive with the world
                chipmunk.batched_data(batch.BodyFields.VELOCITY.value, self._write),
                chipmunk.batched_data(batch.BodyFields.POSITION.value, self._read))
        setter, getter = self._c_data
        return chipmunk.handles(self.space, setter, self._write, getter, self._read)

    # ------------------------------------------------------------------ callbacks

    def _on_begin(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: Any) -> None:
        sa, sb = arbiter.shapes
        self.begins.append((self._owner[sa], self._owner[sb]))
        self.touched[0] = 1

    def _on_separate(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: Any) -> None:
        self.separates += 1

    def _on_obstacle(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: Any) -> None:
        sa, sb = arbiter.shapes
        self.touched[0] = 1
        if sa in self._owner:
            self.obstacle_begins.append((self._owner[sa], self._obstacle_of[sb]))
        else:
            self.obstacle_begins.append((self._owner[sb], self._obstacle_of[sa]))
