"""Dijkstra on the learned synapse graph: the classical planner on the network's own wiring.

Nodes are the place cells, edges the explored synapses, each from its presynaptic to its
postsynaptic cell (the way the wave travels) and as long as the distance between the two
centres. A search from the cell nearest the target along these edges finds, for the cell
nearest the start, the shortest chain of synapses a wave from the target can cross to reach
it; the path is that chain walked back, with the straight hops from the start to its cell and
from the target's cell to the target. It is the best the learned graph allows, so the gap
between it and the free-space geodesic is the cost of the graph, and the gap between it and
the agent's path the cost of the spikes.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra


def synapse_graph(positions: np.ndarray, pre: np.ndarray) -> csr_matrix:
    """[N, N] edge lengths pre -> post of every explored synapse (`pre`: [N, m], -1 empty)."""
    n, m = pre.shape
    post = np.repeat(np.arange(n), m)
    src = pre.reshape(-1)
    ok = src >= 0
    x = np.asarray(positions, dtype=np.float64)
    length = np.linalg.norm(x[post[ok]] - x[src[ok]], axis=1)
    return csr_matrix((length, (src[ok], post[ok])), shape=(n, n))


def graph_path(graph: csr_matrix, positions: np.ndarray, start_cell: int, target_cell: int, start,
               target) -> np.ndarray | None:
    """[P, 2] start, the centres along the shortest chain from `start_cell` back to
    `target_cell`, target; None where no chain of synapses joins them."""
    dist, pred = dijkstra(graph, directed=True, indices=target_cell, return_predecessors=True)
    if not np.isfinite(dist[start_cell]):
        return None
    chain = [start_cell]
    while chain[-1] != target_cell:
        chain.append(int(pred[chain[-1]]))
    return np.vstack([np.asarray(start, float), np.asarray(positions, float)[chain], np.asarray(target, float)])
