"""URDF generation from a DH table, through yourdfpy's object model.

Each row ``A_i = pre_i · Rz(θ_i) · post_i`` (see :meth:`DHTable.split_transforms`) becomes a
revolute joint about its local z axis whose fixed origin is ``post_{i-1} · pre_i · Rz(offset_i)``
(``post_0`` is the base transform); a fixed joint ``post_n · tool`` carries the ``tool`` link.
Links get simple visuals: a sphere at each joint and a cylinder along each segment.

The document is built as :class:`yourdfpy.Robot` objects and written by yourdfpy (lxml), so it is
well formed and every name is escaped by construction; yourdfpy also turns each origin matrix
into ``xyz``/``rpy``. yourdfpy is imported on the first call (it loads trimesh, ~0.5 s).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from arm_ik.dh import DHTable, rot_z
from arm_ik.exceptions import DHTableError, InvalidInputError

TOOL_LINK = "tool"
BASE_LINK = "base_link"
TOOL_JOINT = "tool_joint"
"""Name of the fixed joint that carries the :data:`TOOL_LINK`."""
_TINY = 1e-14
"""Entries of an origin below this are written as 0 (keeps the file readable)."""
_JOINT_RADIUS = 0.025  # [m]
_BASE_RADIUS = 0.035  # [m]
_TOOL_RADIUS = 0.015  # [m]
_SEGMENT_RADIUS = 0.015  # [m]
_COLOURS = {"joint": (0.85, 0.35, 0.2, 1.0), "segment": (0.75, 0.75, 0.8, 1.0)}


def link_name(i: int) -> str:
    """Name of the link after joint ``i`` (1-based); ``link_0`` is the base link."""
    return BASE_LINK if i == 0 else f"link_{i}"


def joint_origins(table: DHTable) -> list[NDArray[np.float64]]:
    """Fixed origins of the URDF joints: the n revolute joints, then the tool joint.

    Returns:
        ``n + 1`` transforms, each of shape (4, 4), from the parent link to the joint frame.
    """
    pre, post = table.split_transforms()
    previous = table.transform_base_to_world
    origins = []
    for i, row in enumerate(table.rows):
        origins.append(previous @ pre[i] @ rot_z(row.theta_offset))
        previous = post[i]
    origins.append(previous @ table.transform_tool_to_flange)
    return origins


def _clean(transform: NDArray[np.float64]) -> NDArray[np.float64]:
    out = np.array(transform, dtype=np.float64)
    out[np.abs(out) < _TINY] = 0.0
    return out


def _segment_origin(vector: NDArray[np.float64]) -> NDArray[np.float64]:
    """Frame of a cylinder from the link origin to ``vector`` (its z axis along the segment)."""
    z = vector / np.linalg.norm(vector)
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    frame = np.eye(4)
    frame[:3, :3] = np.column_stack([x, np.cross(z, x), z])
    frame[:3, 3] = vector / 2
    return frame


def _link(urdf: Any, name: str, next_vector: NDArray[np.float64] | None, radius: float) -> Any:
    """A link: a sphere at its origin, a cylinder to the next joint, a small inertia."""
    visuals = [urdf.Visual(origin=np.eye(4), geometry=urdf.Geometry(sphere=urdf.Sphere(radius)),
                           material=urdf.Material(name="joint"))]  # fmt: skip
    if next_vector is not None and np.linalg.norm(next_vector) >= 1e-9:
        cylinder = urdf.Cylinder(_SEGMENT_RADIUS, float(np.linalg.norm(next_vector)))
        visuals.append(urdf.Visual(origin=_clean(_segment_origin(next_vector)),
                                   geometry=urdf.Geometry(cylinder=cylinder),
                                   material=urdf.Material(name="segment")))  # fmt: skip
    # A small inertia keeps dynamics-aware URDF consumers happy; kinematics ignores it.
    inertial = urdf.Inertial(origin=np.eye(4), mass=0.1, inertia=1e-4 * np.eye(3))
    return urdf.Link(name=name, inertial=inertial, visuals=visuals)


def _check_name(name: str, row: int | None, table: DHTable) -> None:
    """A name must be XML text lxml can write (no NUL, control characters, lone surrogates)."""
    from lxml import etree

    problem = None
    if not name.strip():
        problem = "is empty"
    else:
        try:
            etree.Element("joint", name=name)
        except ValueError as err:
            problem = f"cannot be written in XML ({err})"
    if problem is not None:
        raise DHTableError(f"name {name!r} {problem}", source=table.source, row=row,
                           field="name")  # fmt: skip


def _check_joint_names(table: DHTable) -> None:
    """Joint names must be XML text and differ from the generated links and tool joint.

    Pinocchio makes a frame of every joint and link: a joint named ``tool`` would shadow the
    tip frame.
    """
    taken = {link_name(i) for i in range(table.n + 1)} | {TOOL_LINK, TOOL_JOINT}
    for i, row in enumerate(table.rows, start=1):
        _check_name(row.name, i, table)
        if row.name in taken:
            raise DHTableError(
                f"name {row.name!r} is reserved for a generated link or joint "
                f"({', '.join(sorted(taken))})",
                source=table.source, row=i, field="name",
            )  # fmt: skip


def urdf_from_dh(table: DHTable) -> str:
    """URDF text of a DH table's arm; the tip link is :data:`TOOL_LINK`.

    Args:
        table: the DH table.

    Returns:
        The URDF document. It depends only on the table, so regenerating it is reproducible.

    Raises:
        DHTableError: a name cannot be written in XML, or a joint takes the name of a generated
            link or of the tool joint (naming the row).
    """
    import yourdfpy
    from lxml import etree

    if not isinstance(table, DHTable):
        raise InvalidInputError("table", "a DHTable", type(table).__name__)
    _check_name(table.name, None, table)
    _check_joint_names(table)
    origins = joint_origins(table)
    links = [_link(yourdfpy, BASE_LINK, origins[0][:3, 3], _BASE_RADIUS)]
    joints = []
    for i, row in enumerate(table.rows, start=1):
        links.append(_link(yourdfpy, link_name(i), origins[i][:3, 3], _JOINT_RADIUS))
        limit = yourdfpy.Limit(effort=100.0, velocity=10.0, lower=row.lower, upper=row.upper)
        joints.append(yourdfpy.Joint(name=row.name, type="revolute", parent=link_name(i - 1),
                                     child=link_name(i), origin=_clean(origins[i - 1]),
                                     axis=np.array([0.0, 0.0, 1.0]), limit=limit))  # fmt: skip
    links.append(_link(yourdfpy, TOOL_LINK, None, _TOOL_RADIUS))
    joints.append(yourdfpy.Joint(name=TOOL_JOINT, type="fixed", parent=link_name(table.n),
                                 child=TOOL_LINK, origin=_clean(origins[-1])))  # fmt: skip
    materials = [yourdfpy.Material(name=n, color=yourdfpy.Color(np.array(rgba)))
                 for n, rgba in _COLOURS.items()]  # fmt: skip
    robot = yourdfpy.Robot(name=table.name, links=links, joints=joints, materials=materials)
    root = yourdfpy.URDF(robot=robot, build_scene_graph=False, load_meshes=False).write_xml()
    etree.indent(root, space="  ")
    source = f" from {Path(table.source).name}" if table.source else ""
    text = (f" Generated by arm-ik{source} ({table.convention.value} DH convention). Do not "
            "edit: run `arm-ik urdf` instead. ")  # fmt: skip
    note = etree.Comment(text.replace("--", "- -"))  # "--" may not appear in a comment
    parts = ['<?xml version="1.0" encoding="utf-8"?>', etree.tostring(note, encoding="unicode"),
             etree.tostring(root, encoding="unicode")]  # fmt: skip
    return "\n".join(parts) + "\n"
