"""The independent references a plan is judged by: geodesics in free space (polygon and grid),
the accuracy and evaluation measures, query sets, the learned synapse graph, and the generated
arenas with a target and starts placed by geodesic distance. What each wing may import is in
wavewarp/layers.py."""
