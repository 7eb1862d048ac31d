"""The 3D model: the whole cut sheet as a discrete shell (see ``model``)."""

from kirigami_cli.mechanics.shell.model import GRIPS, ShellModel, ShellState
from kirigami_cli.mechanics.shell.prediction import PeakStrain, ShellPrediction, shell_prediction

__all__ = ["GRIPS", "PeakStrain", "ShellModel", "ShellPrediction", "ShellState", "shell_prediction"]
