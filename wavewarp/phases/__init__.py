"""The phases of a plan on the sheet: exploration (one environment or several), the wave and
what is read from it (basins, front, SVF, crosstalk, the cost calibration), navigation, and the
plan's result. What each wing may import is in wavewarp/layers.py."""
