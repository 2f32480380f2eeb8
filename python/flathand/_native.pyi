"""Type stubs of the native module flathand._native (re-exported by the package flathand)."""

import os
from typing import Any, Iterable, Mapping, Optional, Sequence, Union

import numpy as np
import numpy.typing as npt

__version__: str

HandInput = Union[str, "os.PathLike[str]", Mapping[str, Any]]
"""A path to a hand file, a TOML string (a str containing `=` or a newline), or a dict with the
hand file's structure (docs/hand-format.md)."""

class VerificationError(RuntimeError):
    """A plan failed one of its own physics checks, or its kinematics could not be re-integrated."""

class InfeasibleError(ValueError):
    """No admissible contact force exists at some time of the plan (the message names it)."""

class Plan:
    """A planned and verified motion: every variable at every sample time."""

    @property
    def trajectory(self) -> dict[str, npt.NDArray[np.float64]]:
        """Every column of trajectory.csv, `t` first: column name → array, one value per sample."""
    @property
    def torques(self) -> dict[str, npt.NDArray[np.float64]]:
        """`t` and the joint torques (`tau…` columns); empty for a kinematic structure."""
    @property
    def columns(self) -> list[str]:
        """The trajectory's column names, in order."""
    @property
    def report(self) -> dict[str, Any]:
        """The verification report, as report.json holds it."""
    @property
    def hand(self) -> dict[str, Any]:
        """The resolved hand description, as plan.json holds it."""
    @property
    def structure(self) -> str:
        """The structure's name (`special_hand`, `planar_disc`, …)."""
    def to_pandas(self) -> Any:
        """The trajectory as a pandas.DataFrame (ImportError without pandas)."""
    def write(self, dir: Union[str, "os.PathLike[str]"]) -> None:
        """Writes the plan directory (trajectory.csv, torques.csv, plan.json, report.json)."""
    def at(self, t: float) -> dict[str, float]:
        """Every variable at time t (s) in the plan's interval."""
    def to_mjcf(self) -> str:
        """A MuJoCo model (MJCF XML) of the plan's hand and object at its start."""

def plan(hand: HandInput) -> Plan:
    """Plans and verifies a hand; raises ValueError, FileNotFoundError, InfeasibleError or
    VerificationError."""

def plan_many(hands: Iterable[HandInput], threads: Optional[int] = None) -> list[Plan]:
    """Plans many hands in parallel (the GIL released), in order; the first failure raises, its
    message starting with `hands[i]: `."""

def verify(dir: Union[str, "os.PathLike[str]"], tolerance_scale: float = 1.0) -> dict[str, Any]:
    """Re-verifies a plan directory from its files alone; returns the report dict."""

def analyze(
    system: str,
    params: Optional[Mapping[str, float]] = None,
    at: Optional[Sequence[float]] = None,
) -> dict[str, Any]:
    """Nonholonomy analysis of a catalogue system at a point (growth vector, brackets, ranks)."""
