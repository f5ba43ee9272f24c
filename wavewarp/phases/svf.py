"""The synaptic vector field (Eq. 9): for each cell i, the weighted centre of the cells it
projects to, relative to its own centre.

`mode="weights"` is Eq. 9 as written, with the weights w_ji after the wave. `mode="change"`
uses the change the wave made, w_ji(after) - w_ji(before), normalised by sum |change|: the
explored baseline is the same in every direction except at walls and sheet edges, where its
one-sided neighbourhood pulls Eq. 9's vectors inward; the change carries only the wave's
direction.
"""

from __future__ import annotations

import numpy as np

MODES = ("change", "weights")


def synaptic_vector_field(
    positions: np.ndarray, pre: np.ndarray, weights_after: np.ndarray, weights_before: np.ndarray | None = None,
    mode: str = "change",
) -> np.ndarray:
    """[N, 2] SVF vectors. pre[j, k] is the k-th input of cell j, weights are [N, m]."""
    if mode not in MODES:
        raise ValueError(f"unknown SVF mode {mode!r}; expected one of {MODES}")
    n, m = pre.shape
    post = np.repeat(np.arange(n), m)
    src = pre.reshape(-1)
    valid = src >= 0
    post, src = post[valid], src[valid]
    if mode == "weights":
        w = weights_after.reshape(-1)[valid].astype(np.float64)
        norm_w = w
    else:
        w = (weights_after - weights_before).reshape(-1)[valid].astype(np.float64)
        norm_w = np.abs(w)
    x = positions.astype(np.float64)
    num = np.zeros((n, 2))
    den = np.zeros(n)
    np.add.at(num, src, w[:, None] * (x[post] - x[src]))
    np.add.at(den, src, norm_w)
    out = np.zeros((n, 2))
    nz = den > 0
    out[nz] = num[nz] / den[nz, None]
    return out


def device_svf(network, weights_before, mode: str = "change") -> np.ndarray:
    """[N, 2] SVF computed on the network's device from its current weights (Eq. 9), the same
    field as `synaptic_vector_field`; `weights_before` is a device copy of the weights before the
    wave (used with mode "change")."""
    import warp as wp

    from .. import kernels as K

    if mode not in MODES:
        raise ValueError(f"unknown SVF mode {mode!r}; expected one of {MODES}")
    n, m = network.cell_count, network.inputs_per_cell
    syn = network.synapses
    with wp.ScopedDevice(network.device):
        num = wp.zeros(2 * n, dtype=wp.int64)
        den = wp.zeros(n, dtype=wp.int64)
        out = wp.zeros(n, dtype=wp.vec2)
        wp.launch(K.accumulate_svf, dim=n * m,
                  inputs=[syn.pre, syn.w, weights_before, m, 1 if mode == "change" else 0, network.cell_position,
                          1.0 / network.spacing, num, den])
        wp.launch(K.finish_svf, dim=n, inputs=[num, den, network.spacing, out])
    return out.numpy().astype(np.float64)
