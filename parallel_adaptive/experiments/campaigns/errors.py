"""Errors of robustness campaigns, in the library's ParallelAdaptiveError family."""

from __future__ import annotations

import os
from typing import Any

from ...exceptions import InvalidInputError, ParallelAdaptiveError


class CampaignSpecError(InvalidInputError):
    """A perturbation, noise, fault, torque-limit or controller spec is malformed.

    Attributes:
        option: Which spec (``"perturb"``, ``"noise"``, ``"fault"``, ...).
        text: The text (or value) that was given.
    """

    def __init__(self, option: str, text: object, message: str, syntax: str = "") -> None:
        self.option = option
        self.text = text
        hint = f"; syntax: {syntax}" if syntax else ""
        super().__init__(f"{option} {text!r}: {message}{hint}")


class CampaignFolderError(ParallelAdaptiveError):
    """The output folder holds another campaign (or an unreadable one).

    Attributes:
        path: The folder.
        differences: ``{key: (this campaign's value, the folder's value)}``.
    """

    def __init__(self, path: str | os.PathLike[str], message: str,
                 differences: dict[str, tuple[Any, Any]] | None = None) -> None:
        self.path = str(path)
        self.differences = differences or {}
        super().__init__(message)


class ExecutorError(ParallelAdaptiveError):
    """The executor could not be created or reached, or it failed while runs were pending.

    Attributes:
        address: The scheduler address, for a Dask cluster.
    """

    def __init__(self, message: str, address: str | None = None) -> None:
        self.address = address
        super().__init__(message)


class RobotChangedError(ParallelAdaptiveError):
    """The robot a run loads is not the one its campaign was started with (files, values, package).

    Attributes:
        differences: ``{what: (now, then)}``, e.g. ``{"set nominal: mass AB": (0.25, 0.2)}``.
    """

    def __init__(self, message: str, differences: dict[str, tuple[Any, Any]] | None = None) -> None:
        self.differences = differences or {}
        super().__init__(message)
