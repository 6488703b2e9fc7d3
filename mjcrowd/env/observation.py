"""History vectors of the paper: v_{i,t} = [P_{t-1}, V_t, r, P_t] per agent.

The observation keeps the last ``history_len`` vectors of every agent, oldest
first. Before an episode has that much history, the missing entries repeat the
start state at rest (P_{t-1} = P_t, V = 0).

``ViewTimeline`` builds them from samples of what the robot knows, taken
every ``sample_period`` (the control step, or the LiDAR's scan period when
perception or a finer delay needs it). Each sample holds the robot's pose and
velocity and, per human slot, an identity (-1: empty), position and velocity.
The view at time τ = now − delay gives the vector of every slot at τ, τ − Δt,
…, with P_{t-1} taken Δt before each. A slot's history never mixes
identities: where the slot held another identity (or none), the vector of
the oldest time it held this one is repeated; where this identity was born
less than Δt before, P_{t-1} is its position back-extrapolated by its
velocity. With ground truth the identities never change and this is the
paper's rolling history, bit for bit.

``RollingHistory`` is that rolling history itself, for ground truth sampled
once per control step without delay (the protocol's default): the same
vectors, bit for bit, as one array each sample shifts, so that such a step
pays for no identities, gathers or delay (``tests/test_perceived_env.py``).

Both give the robot's ``yaw_rate`` at the view too: its heading change
over the control step before it, / Δt (a finite difference, so that every
world, delay and pose estimate gives it the same way).

Empty slots (``humans_mask`` False) hold a human at rest at
``EMPTY_SLOT_POSITION``, 500 m beyond any arena and inside the observation
bound: a policy that ignores the mask sees a far, still human.
"""

from __future__ import annotations

import numpy as np

from mjcrowd.geometry import wrap_angle

# Column layout of one history vector.
PREV_X, PREV_Y, VEL_X, VEL_Y, RADIUS, POS_X, POS_Y = range(7)
VECTOR_SIZE = 7
EMPTY_SLOT_POSITION = (0.0, 500.0)  # m, world frame
EMPTY = -1  # identity of an empty slot


class ViewTimeline:
    """Ring buffer of samples and the history vectors of a delayed view.

    Agent 0 is the robot (identity 0 always), agents 1..N the human slots.
    ``samples_per_step`` samples make one control step Δt; the view lags the
    newest sample by ``delay_samples``.
    """

    def __init__(self, n_humans: int, history_len: int, samples_per_step: int, delay_samples: int, dt: float,
                 radii: np.ndarray, fixed_identities: bool = False) -> None:
        self.n_agents = n = n_humans + 1
        self.history_len, self.samples_per_step, self.delay_samples, self.dt = (
            history_len, samples_per_step, delay_samples, dt)
        # Oldest sample needed: the view minus history_len control steps.
        self._capacity = size = history_len * samples_per_step + delay_samples + 1
        self._positions = np.zeros((size, n, 2))
        self._velocities = np.zeros((size, n, 2))
        self._ids = np.full((size, n), EMPTY, dtype=np.int64)
        self._headings = np.zeros(size)
        self._radii = np.asarray(radii, dtype=float)
        self._radius_column = np.broadcast_to(self._radii[None, :, None], (history_len, n, 1))
        # Ground truth: slot i is human i throughout, no identity checks needed.
        self.fixed_identities = fixed_identities
        self._rows: dict[int, tuple] = {}  # gather indices per view, see _view_rows
        self.count = 0  # samples since reset

    def reset(self) -> None:
        self.count = 0

    def record(self, robot_position, robot_velocity, robot_heading: float, human_positions, human_velocities,
               human_ids) -> None:
        """One sample: the robot's state and every slot's (identity, position,
        velocity); rows of empty slots are not read."""
        row = self.count % self._capacity
        positions, velocities = self._positions[row], self._velocities[row]
        positions[0] = robot_position
        positions[1:] = human_positions
        velocities[0] = robot_velocity
        velocities[1:] = human_velocities
        self._ids[row, 0] = 0
        self._ids[row, 1:] = human_ids
        self._headings[row] = robot_heading
        self.count += 1

    @property
    def view_index(self) -> int:
        """Sample index of the view (0 until the delay has passed)."""
        return max(self.count - 1 - self.delay_samples, 0)

    def vectors(self) -> tuple[np.ndarray, np.ndarray, float]:
        """History vectors (1+N, H, 7) of the view, oldest first, the slots'
        mask (N,) and the robot's heading at the view."""
        if self.count == 0:
            raise RuntimeError("ViewTimeline.vectors before any sample")
        size, s, H = self._capacity, self.samples_per_step, self.history_len
        view = self.view_index
        # Column c is the time j = H-1-c control steps before the view (sample
        # a), with P_{t-1} from sample b = a - s. Times before the start read
        # sample 0 at rest; sample 0 is still in the ring whenever they are
        # asked for (capacity > H·s + delay).
        rows_a, rows_b, rest, resting = self._view_rows(view)
        positions, previous = self._positions[rows_a], self._positions[rows_b]  # (H, A, 2)
        velocities = self._velocities[rows_a]
        if resting:
            velocities[rest] = 0.0
        if self.fixed_identities:
            mask = np.ones(self.n_agents - 1, dtype=bool)
        else:
            ids = self._ids
            current = ids[view % size]  # (A,)
            if not (ids[rows_a] == current).all() or not (ids[rows_b] == current).all():
                self._keep_to_one_identity(positions, previous, velocities, rest, rows_a, rows_b, current)
            mask = current[1:] != EMPTY
        out = np.concatenate([previous, velocities, self._radius_column, positions], axis=2).transpose(1, 0, 2).copy()
        if not mask.all():
            empty = out[1:][~mask]
            empty[:, :, [PREV_X, PREV_Y]] = EMPTY_SLOT_POSITION
            empty[:, :, [POS_X, POS_Y]] = EMPTY_SLOT_POSITION
            empty[:, :, [VEL_X, VEL_Y]] = 0.0
            out[1:][~mask] = empty
        return out, mask, float(self._headings[view % size])

    def yaw_rate(self) -> float:
        """The robot's mean turn rate over the control step before the view
        (rad/s, CCW): its heading change over that step / Δt; 0 before a
        whole step has passed, as the history is at rest then."""
        view, s = self.view_index, self.samples_per_step
        if view < s:
            return 0.0
        size = self._capacity
        return wrap_angle(self._headings[view % size] - self._headings[(view - s) % size]) / self.dt

    def _view_rows(self, view: int) -> tuple:
        """Rows of the ring to gather for ``view``, cached: they repeat with the ring."""
        size, s, H = self._capacity, self.samples_per_step, self.history_len
        key = view % size if view >= H * s else -1 - view  # early views clamp to sample 0
        rows = self._rows.get(key)
        if rows is None:
            a = view - (H - 1 - np.arange(H)) * s
            rest = a < 0
            rows = (np.where(rest, 0, a) % size, np.maximum(a - s, 0) % size, rest, bool(rest.any()))
            self._rows[key] = rows
        return rows

    def _keep_to_one_identity(self, positions, previous, velocities, rest, rows_a, rows_b, current) -> None:
        """In place on the (H, A, ·) gathers: a track born less than Δt before a
        time gets P_{t-1} back-extrapolated; a time its slot held another
        identity (or none) repeats the next newer time's vector."""
        ids = self._ids
        valid = ids[rows_a] == current  # (H, A)
        valid[rest] = ids[0] == current
        prev_ok = ids[rows_b] == current
        born = valid & ~prev_ok
        previous[born] = positions[born] - velocities[born] * self.dt
        for c in range(self.history_len - 2, -1, -1):
            stale = ~valid[c]
            positions[c, stale] = positions[c + 1, stale]
            previous[c, stale] = previous[c + 1, stale]
            velocities[c, stale] = velocities[c + 1, stale]


class RollingHistory:
    """``ViewTimeline``'s vectors for ground truth, one sample per control step
    and no delay: a (1+N, H, 7) array that each sample shifts by one column.

    The same interface (``reset``, ``record``, ``vectors``, ``count``); every
    slot always holds its human, so ``record``'s identities are not read.
    """

    def __init__(self, n_humans: int, history_len: int, radii: np.ndarray, dt: float) -> None:
        self.n_agents = n_humans + 1
        self.history_len, self.dt = history_len, dt
        self._data = np.zeros((self.n_agents, history_len, VECTOR_SIZE))
        self._data[:, :, RADIUS] = np.asarray(radii, dtype=float)[:, None]
        self._mask = np.ones(n_humans, dtype=bool)
        self._heading = self._previous_heading = 0.0
        self.count = 0  # samples since reset

    def reset(self) -> None:
        self.count = 0

    def record(self, robot_position, robot_velocity, robot_heading: float, human_positions, human_velocities,
               human_ids=None) -> None:
        """One sample (``ViewTimeline.record``'s arguments; ``human_ids`` unused)."""
        data = self._data
        newest = data[:, -1]
        if self.count:
            data[:, :-1] = data[:, 1:]
            newest[:, PREV_X:PREV_Y + 1] = newest[:, POS_X:POS_Y + 1]
        newest[0, VEL_X:VEL_Y + 1] = robot_velocity
        newest[1:, VEL_X:VEL_Y + 1] = human_velocities
        newest[0, POS_X:POS_Y + 1] = robot_position
        newest[1:, POS_X:POS_Y + 1] = human_positions
        if not self.count:  # every time before the start is this sample at rest
            newest[:, PREV_X:PREV_Y + 1] = newest[:, POS_X:POS_Y + 1]
            data[:, :-1] = newest[:, None]
            data[:, :-1, VEL_X:VEL_Y + 1] = 0.0
        self._previous_heading = self._heading if self.count else float(robot_heading)
        self._heading = float(robot_heading)
        self.count += 1

    def vectors(self) -> tuple[np.ndarray, np.ndarray, float]:
        """As ``ViewTimeline.vectors``: fresh arrays, every slot filled."""
        if self.count == 0:
            raise RuntimeError("RollingHistory.vectors before any sample")
        return self._data.copy(), self._mask.copy(), self._heading

    def yaw_rate(self) -> float:
        """As ``ViewTimeline.yaw_rate``: the heading change over the last step / Δt."""
        return wrap_angle(self._heading - self._previous_heading) / self.dt
