"""Public path of the model's parameters, for users: `from wavewarp.params import
ModelParameters`. It re-exports wavewarp/model/params.py, where every group and field is defined
and documented; the package itself imports them from there."""

from .model.params import (EXPLORATION_GROUPS, GROUPS, CostParameters, ExploreParameters, InhibitionParameters,
                           ModelParameters, NavigateParameters, NeuronParameters, OscillationParameters,
                           PlaceCellParameters, StdpParameters, SynapseParameters, WaveParameters)

__all__ = ["EXPLORATION_GROUPS", "GROUPS", "CostParameters", "ExploreParameters", "InhibitionParameters",
           "ModelParameters", "NavigateParameters", "NeuronParameters", "OscillationParameters", "PlaceCellParameters",
           "StdpParameters", "SynapseParameters", "WaveParameters"]
