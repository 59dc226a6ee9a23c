"""The built-in models and where their files are: ``models/`` and example-robot-data's human.urdf.

:data:`BUILTIN_MODELS` names what :func:`arm_ik.load_arm` accepts besides a file: the paper's
arm (Table 1, ``models/paper_arm.toml``) and the two arms of ``human.urdf``, each with its root
and tip frames and the DH table that reproduces it.
"""

from __future__ import annotations

import importlib.metadata
from dataclasses import dataclass
from pathlib import Path

from arm_ik.exceptions import ModelLoadError


def models_dir() -> Path:
    """Directory holding the DH tables and generated URDFs (``models/``)."""
    here = Path(__file__).resolve().parent
    for candidate in (here / "models", here.parent / "models"):
        if (candidate / "paper_arm.toml").is_file():
            return candidate
    raise ModelLoadError(f"cannot find the models/ directory next to {here}")


def human_urdf_path() -> Path:
    """Path of ``human.urdf`` inside the installed example-robot-data package.

    Uses example-robot-data's Python loader when it exists, otherwise the file list of the
    installed distribution, so no site-packages path is hard-coded.

    Raises:
        ModelLoadError: example-robot-data is not installed or ships no human.urdf.
    """
    try:
        from example_robot_data.robots_loader import getModelPath

        directory = Path(getModelPath("human_description/robots/human.urdf"))
        path = directory / "human_description" / "robots" / "human.urdf"
        if path.is_file():
            return path
    except (ImportError, OSError):
        pass  # no loader, or a loader that cannot find the file: try the file list
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError:
        raise ModelLoadError(
            "example-robot-data is not installed; `pip install example-robot-data`"
        ) from None
    for f in dist.files or []:
        if str(f).endswith("human_description/robots/human.urdf"):
            return Path(str(dist.locate_file(f)))
    raise ModelLoadError("the installed example-robot-data has no human_description/human.urdf")


@dataclass(frozen=True)
class _Builtin:
    description: str
    root: str | None
    tip: str | None
    dh_file: str  # in models/; for the human arms, a DH table with q_dh = q_urdf


BUILTIN_MODELS: dict[str, _Builtin] = {
    "paper": _Builtin("Table 1 of Al-Faiz & Al-Mashhadany (2010), models/paper_arm.toml",
                      None, None, "paper_arm.toml"),
    "human-left": _Builtin("left arm of example-robot-data's human.urdf, rooted at the clavicle",
                           "left_clavicle", "left_hand", "human_left_arm.toml"),
    "human-right": _Builtin("right arm of example-robot-data's human.urdf, rooted at the clavicle",
                            "right_clavicle", "right_hand", "human_right_arm.toml"),
}  # fmt: skip
