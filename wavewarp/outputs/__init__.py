"""What a run writes and shows: the run directory (summary.json, svf.npz, spikes.npz), the Rerun
recording, the figures, progress lines and provenance. What each wing may import is in
wavewarp/layers.py."""
