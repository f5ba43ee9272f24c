"""wavewarp: spiking-wavefront path planning (Ponulak & Hopfield 2013) on NVIDIA Warp."""

__version__ = "0.1.0"
