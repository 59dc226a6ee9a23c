r"""An S-R-S arm rebuilt with other segment lengths: upper arm, forearm and hand.

The lengths are the S-R-S geometry's (:func:`arm_ik.analytic.srs_geometry`): the upper arm
``|E_0 − S|`` from the shoulder centre ``S`` to the point ``E_0`` of the elbow axis nearest to
it, the forearm ``|W_0 − E_0|`` to the wrist centre ``W_0``, and the hand ``|c|``, the distance
from the wrist centre to the tip frame's origin (``c`` is the wrist centre in the tip frame).

:func:`with_segments` rewrites the arm's URDF *along the segments* and keeps everything else:

* the upper arm is carried by the origin of the elbow joint (joint 4), the forearm by the
  origin of joint 5 or 6 (exactly one of them may hold a translation); that translation
  ``t`` is moved along itself to ``t + δ t̂``, which moves the elbow axis (the wrist centre) by
  ``δ u``, ``u`` the direction of ``t`` in the root frame at ``q = 0``, so with
  ``v = E_0 − S`` (``W_0 − E_0``) the new length is ``L`` for

  .. math::

      δ = −v·u + \sqrt{(v·u)^2 − |v|^2 + L^2};

* a hand length moves the tip frame (rotation kept) to the point at distance ``hand`` from the
  wrist centre along the wrist → tip direction (along the forearm when the tip is at the wrist
  centre): a link ``<tip>_tool`` on a fixed joint ``<tip>_tool_joint`` is appended;
* joint axes, limits and names, and every other origin, are left as they are. A DH table the
  arm carries is rewritten the same way (the ``d`` or ``a`` that makes the moved origin, and
  the tool transform); an arm built from a DH table is regenerated from the new table.

The rebuilt arm is checked: its measured lengths equal the requested ones (to
:data:`LENGTH_TOLERANCE`), it is still S-R-S, and its DH table's FK is its Pinocchio FK.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
import xml.etree.ElementTree as ET
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from arm_ik.analytic import srs_geometry
from arm_ik.dh import Convention, DHRow, DHTable, transform_from_xyz_rpy
from arm_ik.exceptions import ArmIKError, InvalidInputError, NotSRSError
from arm_ik.model import Arm, arm_from_dh, arm_from_urdf_text
from arm_ik.urdf import urdf_from_dh

LENGTH_TOLERANCE = 1e-12
"""Largest accepted difference [m] between a requested and a measured segment length."""
DH_TOLERANCE = 1e-12
"""Largest accepted difference between the rebuilt DH table's FK and Pinocchio's (m, and rad)."""
_ZERO = 1e-12  # [m] a joint-origin translation shorter than this carries no segment


class SegmentError(ArmIKError):
    """An arm cannot be rebuilt with other segment lengths (its chain does not allow it)."""


@dataclass(frozen=True)
class SegmentLengths:
    """The segment lengths of an S-R-S arm [m] (see the module's docstring).

    Attributes:
        upper_arm: shoulder centre → elbow axis, ``|E_0 − S|``.
        forearm: elbow axis → wrist centre, ``|W_0 − E_0|``.
        hand: wrist centre → tip frame origin, ``|c|``.
    """

    upper_arm: float
    forearm: float
    hand: float


def segment_lengths(arm: Arm) -> SegmentLengths:
    """The segment lengths of ``arm`` as its FK (Pinocchio, ``q = 0``) measures them.

    Raises:
        NotSRSError: the arm is not S-R-S.
    """
    geom = srs_geometry(arm.in_root())
    return SegmentLengths(upper_arm=float(geom.upper_arm_length),
                          forearm=float(geom.forearm_length),
                          hand=float(np.linalg.norm(geom.wrist_centre_in_tip)))  # fmt: skip


def _length(name: str, value: object, *, optional: bool = False) -> float | None:
    if value is None and optional:
        return None
    ok = (not isinstance(value, bool) and isinstance(value, numbers.Real)
          and math.isfinite(float(value)) and float(value) > 0)  # fmt: skip
    if not ok:
        raise InvalidInputError(name, "a finite length > 0 [m]", repr(value))
    return float(value)  # type: ignore[arg-type]


def with_segments(
    arm: Arm,
    upper_arm: float,
    forearm: float,
    hand: float | None = None,
    *,
    name: str | None = None,
) -> Arm:
    """``arm`` rebuilt so that its upper arm, forearm (and hand) have the given lengths [m].

    Args:
        arm: an S-R-S arm (built-in, URDF or DH table).
        upper_arm: shoulder centre → elbow axis [m], > 0.
        forearm: elbow axis → wrist centre [m], > 0.
        hand: wrist centre → tip [m], > 0; ``None`` keeps the arm's tip.
        name: the new arm's name (default: ``arm.name`` and the lengths in mm).

    Returns:
        The rebuilt arm, with the same joints, axes, limits, root and base.

    Raises:
        InvalidInputError: a length is not a finite number > 0.
        NotSRSError: ``arm`` is not S-R-S.
        SegmentError: no single joint origin carries a segment, or the rebuilt arm fails its
            checks.
    """
    lengths = (_length("upper_arm", upper_arm), _length("forearm", forearm),
               _length("hand", hand, optional=True))  # fmt: skip
    up, fore, hand_m = float(lengths[0] or 0), float(lengths[1] or 0), lengths[2]
    if name is None:
        name = f"{arm.name} ({1e3 * up:.1f}/{1e3 * fore:.1f}" + (
            f"/{1e3 * hand_m:.1f}" if hand_m is not None else "") + " mm)"  # fmt: skip
    rooted = arm.in_root()
    geom = srs_geometry(rooted)
    s, e0, w0 = (np.asarray(v, dtype=np.float64) for v in
                 (geom.shoulder_centre, geom.elbow_point_home, geom.wrist_centre_home))  # fmt: skip
    doc = ET.fromstring(arm.urdf)
    joints = {j.get("name"): j for j in doc.findall("joint")}
    placements = _home_placements(rooted)
    upper_k = _carrier(arm, joints, (4,), "upper arm")
    fore_k = _carrier(arm, joints, (5, 6), "forearm")
    u_up = _direction(arm, joints, placements, upper_k)
    u_fore = _direction(arm, joints, placements, fore_k)
    moves = {upper_k: _delta(e0 - s, u_up, up), fore_k: _delta(w0 - e0, u_fore, fore)}
    c = np.asarray(geom.wrist_centre_in_tip, dtype=np.float64)
    tool = None
    if hand_m is not None:
        norm = float(np.linalg.norm(c))
        if norm > _ZERO:
            direction = -c / norm
        else:  # the tip is at the wrist centre: along the forearm, in the tip frame
            rotation = rooted.fk(np.zeros(7))[:3, :3]
            forearm_dir = (w0 - e0) / np.linalg.norm(w0 - e0)
            direction = rotation.T @ forearm_dir
        tool = c + hand_m * direction  # the new tip's origin in the old tip frame
    dh = _rewrite_dh(arm.dh, moves, tool) if arm.dh is not None else None
    if arm.dh is not None and dh is not None and arm.urdf == urdf_from_dh(arm.dh):
        rebuilt = arm_from_dh(dataclasses.replace(dh, name=arm.dh.name), name=name)
        rebuilt = dataclasses.replace(rebuilt, source=f"{arm.source} with segments")
    else:
        for k, delta in moves.items():
            _shift_origin(joints[arm.joint_names[k - 1]], delta)
        tip = arm.tip_frame
        if tool is not None:
            tip = _append_tool(doc, arm.tip_frame, tool)
        text = ET.tostring(doc, encoding="unicode")
        rebuilt = arm_from_urdf_text(text, name=name, source=f"{arm.source} with segments",
                                     root=None if arm.root_frame == "universe"
                                     else arm.root_frame, tip=tip, dh=dh)  # fmt: skip
    rebuilt = dataclasses.replace(rebuilt, base=arm.base, world_frame=arm.world_frame)
    _check(rebuilt, arm, up, fore, hand_m)
    return rebuilt


# --------------------------------------------------------------------------- the URDF


def _carrier(arm: Arm, joints: dict[str | None, ET.Element], ks: tuple[int, ...],
             what: str) -> int:  # fmt: skip
    """The one joint (1-based index of ``ks``) whose origin holds the segment's translation."""
    found = []
    for k in ks:
        element = joints.get(arm.joint_names[k - 1])
        if element is None:
            raise SegmentError(f"{arm.name}: joint '{arm.joint_names[k - 1]}' is not in its URDF")
        if np.linalg.norm(_xyz(element)) > _ZERO:
            found.append(k)
    names = [arm.joint_names[k - 1] for k in ks]
    if len(found) != 1:
        raise SegmentError(
            f"cannot rebuild {arm.name} with another {what} length: exactly one of the origins "
            f"of {', '.join(names)} must hold the {what}, {len(found)} do"
        )
    return found[0]


def _xyz(joint: ET.Element) -> NDArray[np.float64]:
    origin = joint.find("origin")
    text = "0 0 0" if origin is None else origin.get("xyz", "0 0 0")
    return np.array([float(v) for v in text.split()], dtype=np.float64)


def _rpy(joint: ET.Element) -> NDArray[np.float64]:
    origin = joint.find("origin")
    text = "0 0 0" if origin is None else origin.get("rpy", "0 0 0")
    return np.array([float(v) for v in text.split()], dtype=np.float64)


def _home_placements(arm: Arm) -> list[pin.SE3]:
    data = arm.model.createData()
    pin.forwardKinematics(arm.model, data, np.zeros(7))
    return [data.oMi[j].copy() for j in range(arm.model.njoints)]


def _direction(arm: Arm, joints: dict[str | None, ET.Element], placements: list[pin.SE3],
               k: int) -> NDArray[np.float64]:  # fmt: skip
    """``u``: the direction, in the root frame at ``q = 0``, of joint ``k``'s origin translation."""
    element = joints[arm.joint_names[k - 1]]
    t = _xyz(element)
    origin_rotation = transform_from_xyz_rpy([0.0, 0.0, 0.0], _rpy(element).tolist())[:3, :3]
    parent_rotation = placements[k].rotation @ origin_rotation.T  # oMi[k] = parent · origin
    return np.asarray(parent_rotation @ (t / np.linalg.norm(t)))


def _delta(v: NDArray[np.float64], u: NDArray[np.float64], length: float) -> float:
    """``δ ≥ −|t|`` with ``|v + δ u| = length`` (the larger root)."""
    vu = float(v @ u)
    disc = vu * vu - float(v @ v) + length * length
    if disc < 0:  # the segment cannot be that short by moving along it
        raise SegmentError(f"a segment of {length:.6g} m cannot be made by moving along it")
    return -vu + math.sqrt(disc)


def _shift_origin(joint: ET.Element, delta: float) -> None:
    t = _xyz(joint)
    new = t + delta * t / np.linalg.norm(t)
    origin = joint.find("origin")
    if origin is None:  # pragma: no cover - a carrier has a non-zero origin
        origin = ET.SubElement(joint, "origin")
    origin.set("xyz", " ".join(repr(float(x)) for x in new))


def _append_tool(doc: ET.Element, tip: str, offset: NDArray[np.float64]) -> str:
    name = f"{tip}_tool"
    ET.SubElement(doc, "link", {"name": name})
    joint = ET.SubElement(doc, "joint", {"name": f"{name}_joint", "type": "fixed"})
    ET.SubElement(joint, "origin", {"xyz": " ".join(repr(float(x)) for x in offset),
                                    "rpy": "0 0 0"})  # fmt: skip
    ET.SubElement(joint, "parent", {"link": tip})
    ET.SubElement(joint, "child", {"link": name})
    return name


# --------------------------------------------------------------------------- the DH table


def _rewrite_dh(table: DHTable, moves: dict[int, float],
                tool: NDArray[np.float64] | None) -> DHTable:  # fmt: skip
    """The table with the lengths making each moved joint origin changed by its ``δ``.

    The origin of joint ``k`` (``k ≥ 2``) is translated by ``d_{k−1} z + a x`` with
    ``a = a_{k−1}`` (standard convention) or ``a_k`` (modified); exactly one of the two may be
    non-zero, and its magnitude grows by ``δ``.
    """
    rows = [dataclasses.asdict(r) for r in table.rows]
    for k, delta in moves.items():
        d_row = k - 2  # 0-based row of d_{k-1}
        a_row = k - 2 if table.convention is Convention.STANDARD else k - 1
        held = [(r, f) for r, f in ((d_row, "d"), (a_row, "a")) if abs(rows[r][f]) > _ZERO]
        if len(held) != 1:
            raise SegmentError(
                f"cannot rewrite DH table {table.name}: the origin of joint {k} is made of "
                f"{len(held)} non-zero lengths (d, a), not one"
            )
        r, f = held[0]
        rows[r][f] = math.copysign(abs(rows[r][f]) + delta, rows[r][f])
    flange = table.transform_tool_to_flange
    if tool is not None:
        shift = np.eye(4)
        shift[:3, 3] = tool
        flange = flange @ shift
    return dataclasses.replace(table, rows=tuple(DHRow(**r) for r in rows),
                               transform_tool_to_flange=flange,
                               source=None if table.source is None else
                               f"{table.source} with segments")  # fmt: skip


# --------------------------------------------------------------------------- checks


def _check(rebuilt: Arm, arm: Arm, up: float, fore: float, hand: float | None) -> None:
    try:
        got = segment_lengths(rebuilt)
    except NotSRSError as err:
        raise SegmentError(f"{arm.name} rebuilt with other segments is not S-R-S ({err})") from None
    want = {"upper_arm": up, "forearm": fore}
    if hand is not None:
        want["hand"] = hand
    for field_name, value in want.items():
        measured = getattr(got, field_name)
        if abs(measured - value) > LENGTH_TOLERANCE:
            raise SegmentError(f"{arm.name} rebuilt: {field_name} measures {measured!r} m, "
                               f"not {value!r} m")  # fmt: skip
    if not (np.array_equal(rebuilt.lower, arm.lower) and np.array_equal(rebuilt.upper, arm.upper)):
        raise SegmentError(f"{arm.name} rebuilt: its joint limits changed")  # pragma: no cover
    if rebuilt.dh is not None:
        q = rebuilt.random_q(20, np.random.default_rng(0))
        ref = rebuilt.in_root().fk(q)
        dh = rebuilt.dh.fk(q)
        if np.abs(ref - dh).max() > DH_TOLERANCE:
            raise SegmentError(f"{arm.name} rebuilt: its DH table no longer follows its URDF "
                               f"({np.abs(ref - dh).max():.3g})")  # fmt: skip
