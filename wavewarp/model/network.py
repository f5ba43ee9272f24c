"""The fixed network on a device: place-field centres, the synapse tables (in and out), the
spacing and the seed. It changes only when exploration installs synapses or STDP rewrites
weights; everything that changes every step lives in `state.SheetState`.

A network that stores several environments holds the cells' centres (and spacing, and walls of
sight) in each; `use_environment` chooses which the next phase's kernels see as `cell_position`:
the sensory bump and Eq. 10's pull are drawn in the active environment, the synapses of all
environments stay in the one table."""

from __future__ import annotations

import numpy as np
import warp as wp

from .. import kernels as K
from ..errors import NumericalError, PlanningError  # noqa: F401  (re-exported for callers)
from .params import ModelParameters


class Network:
    """Place cells and synapses of one sheet on one device."""

    def __init__(self, positions: np.ndarray, params: ModelParameters, device: str, seed: int, spacing: float,
                 inputs_per_cell: int | None = None):
        self.params = params
        self.device = wp.get_device(device)
        self.seed = int(seed) & 0x7FFFFFFF
        self.spacing = float(spacing)
        """h, the grid spacing of the place-field centres in the active environment, arena units."""
        self.cell_count = len(positions)
        self.inputs_per_cell = params.synapse.inputs_per_cell if inputs_per_cell is None else int(inputs_per_cell)
        """Incoming synapse slots per cell: m, or m per environment (`sizes.synapse_slots`)."""
        with wp.ScopedDevice(self.device):
            self.cell_position = wp.array(np.asarray(positions, np.float32), dtype=wp.vec2)
            """[N] vec2 place-field centres in the active environment, arena units."""
        self.synapses: K.Synapses | None = None
        self.max_out_degree = 0
        self.sight: K.FreeSpace | None = None
        """Raster of walls that receptive fields do not reach through (None: they reach everywhere)."""
        self.environment = 0
        """Index of the active environment."""
        self.environment_position: list[wp.array] = [self.cell_position]
        """[E] the cells' centres in each environment ([N] vec2 each)."""
        self.environment_spacing: list[float] = [self.spacing]
        self.environment_sight: list[K.FreeSpace | None] = [None]
        with wp.ScopedDevice(self.device):
            self.cell_silenced = wp.zeros(self.cell_count, dtype=wp.int32)
            """[N] int32, 1 where a cell never fires: its field lies inside an obstacle added after
            exploration (`silence_cells`)."""
        self.silenced_count = 0
        self._pre_all: np.ndarray | None = None
        """[N*m] the synapse table as installed, before `disable_synapses` took any out."""
        self._explored_all: np.ndarray | None = None
        """[N*m] the explored weights as set, the disabled synapses' included."""
        self.disabled: np.ndarray | None = None
        """[N, m] bool, the synapses taken out by `disable_synapses` (None: none)."""

    @property
    def environment_count(self) -> int:
        return len(self.environment_position)

    def add_environment(self, positions: np.ndarray, spacing: float) -> int:
        """The same cells' centres in one more environment; returns its index."""
        if len(positions) != self.cell_count:
            raise ValueError(f"{len(positions)} centres for {self.cell_count} cells")
        with wp.ScopedDevice(self.device):
            self.environment_position.append(wp.array(np.asarray(positions, np.float32), dtype=wp.vec2))
        self.environment_spacing.append(float(spacing))
        self.environment_sight.append(None)
        return len(self.environment_position) - 1

    def use_environment(self, k: int) -> None:
        """Draw the next phases in environment k: its centres, spacing and walls of sight."""
        self.environment = int(k)
        self.cell_position = self.environment_position[k]
        self.spacing = self.environment_spacing[k]
        self.sight = self.environment_sight[k]

    def set_sight(self, raster) -> None:
        """Gate the sensory drive by line of sight on `raster` (a Raster of free cells), in the
        active environment."""
        with wp.ScopedDevice(self.device):
            s = K.FreeSpace()
            s.free = wp.array(raster.mask.astype(np.uint8), dtype=wp.uint8)
            s.origin = wp.vec2(*np.asarray(raster.origin, np.float32))
            s.inv_cell = 1.0 / raster.cell
        self.sight = s
        self.environment_sight[self.environment] = s

    def set_synapses(self, pre: np.ndarray, weights: np.ndarray) -> None:
        """Install incoming synapses: pre[j, k] is the k-th input of cell j (-1: none)."""
        n, m = pre.shape
        if n != self.cell_count or m != self.inputs_per_cell:
            raise ValueError(f"synapse table is {n} x {m}, the sheet needs {self.cell_count} x {self.inputs_per_cell}")
        flat_pre = pre.reshape(-1).astype(np.int32)
        valid = np.flatnonzero(flat_pre >= 0)
        order = valid[np.argsort(flat_pre[valid], kind="stable")]
        degree = np.bincount(flat_pre[valid], minlength=n)
        out_start = np.concatenate([[0], np.cumsum(degree)]).astype(np.int32)
        self.max_out_degree = int(degree.max()) if len(degree) else 0
        with wp.ScopedDevice(self.device):
            s = K.Synapses()
            s.pre = wp.array(flat_pre, dtype=wp.int32)
            s.w = wp.array(np.asarray(weights, np.float32).reshape(-1), dtype=float)
            s.w_explored = wp.clone(s.w)
            s.inputs_per_cell = m
            s.out_start = wp.array(out_start, dtype=wp.int32)
            s.out_synapse = wp.array(order.astype(np.int32) if len(order) else np.zeros(1, np.int32), dtype=wp.int32)
            s.max_out_degree = max(1, self.max_out_degree)
        self.synapses = s
        self._pre_all = flat_pre
        self._explored_all = np.asarray(weights, np.float32).reshape(-1).copy()
        self.disabled = None

    @property
    def synapse_count(self) -> int:
        return 0 if self.synapses is None else int(np.count_nonzero(self.synapses.pre.numpy() >= 0))

    def weights(self) -> np.ndarray:
        """[N, m] float32 weights, copied to the host."""
        return self.synapses.w.numpy().reshape(self.cell_count, self.inputs_per_cell).copy()

    def set_weights(self, weights: np.ndarray) -> None:
        self.synapses.w.assign(np.asarray(weights, np.float32).reshape(-1))

    def set_explored_weights(self, weights: np.ndarray) -> None:
        """Replace the weights every wave starts from (and the current ones): cost regions are
        part of the explored state (wavewarp/world/cost.py). Disabled synapses stay at 0."""
        self._explored_all = np.asarray(weights, np.float32).reshape(-1).copy()
        w = self._explored_all if self.disabled is None else np.where(self.disabled.reshape(-1), 0.0,
                                                                       self._explored_all).astype(np.float32)
        self.synapses.w_explored.assign(w)
        self.restore_explored_weights()

    def silence_cells(self, mask: np.ndarray | None) -> None:
        """Cells that never fire from now on (True), e.g. inside an obstacle added after
        exploration; None or all False: every cell fires again."""
        m = np.zeros(self.cell_count, bool) if mask is None else np.asarray(mask, bool).reshape(self.cell_count)
        self.cell_silenced.assign(m.astype(np.int32))
        self.silenced_count = int(m.sum())

    def disable_synapses(self, mask: np.ndarray | None) -> None:
        """Take the synapses marked True ([N, m]) out of the sheet, e.g. those whose straight segment
        crosses an obstacle added after exploration: their slots read -1 (no input), the outgoing
        tables no longer list them, and their weights (current and explored) are 0, so they carry
        no current and no STDP reaches them. None or all False puts every synapse back as
        installed (at their explored weight). The arrays are rewritten in place (a captured loop keeps
        its pointers); call it between phases, on a sheet whose synaptic state the next phase
        resets."""
        n, m = self.cell_count, self.inputs_per_cell
        off = np.zeros(n * m, bool) if mask is None else np.asarray(mask, bool).reshape(-1)
        back = np.zeros_like(off) if self.disabled is None else (~off & self.disabled.reshape(-1))
        pre = np.where(off, -1, self._pre_all).astype(np.int32)
        valid = np.flatnonzero(pre >= 0)
        order = valid[np.argsort(pre[valid], kind="stable")]
        degree = np.bincount(pre[valid], minlength=n)
        out_synapse = np.zeros(self.synapses.out_synapse.shape[0], np.int32)
        out_synapse[:len(order)] = order
        s = self.synapses
        s.pre.assign(pre)
        s.out_start.assign(np.concatenate([[0], np.cumsum(degree)]).astype(np.int32))
        s.out_synapse.assign(out_synapse)
        self.disabled = off.reshape(n, m) if off.any() else None
        s.w_explored.assign(np.where(off, 0.0, self._explored_all).astype(np.float32))
        w = s.w.numpy()
        w[back] = self._explored_all[back]  # a synapse put back starts at its explored weight
        s.w.assign(np.where(off, 0.0, w).astype(np.float32))

    def restore_explored_weights(self) -> None:
        """Every weight back to the value exploration gave it (set_synapses), exactly."""
        wp.copy(self.synapses.w, self.synapses.w_explored)
