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
        part of the explored state (wavewarp/world/cost.py)."""
        self.synapses.w_explored.assign(np.asarray(weights, np.float32).reshape(-1))
        self.restore_explored_weights()

    def restore_explored_weights(self) -> None:
        """Every weight back to the value exploration gave it (set_synapses), exactly."""
        wp.copy(self.synapses.w, self.synapses.w_explored)
