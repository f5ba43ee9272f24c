"""The model: its parameters and their ranges, the fixed network and the changing state of the
sheet, the step loop that drives the kernels, and the spikes it hands out. What each wing may
import is in wavewarp/layers.py."""
