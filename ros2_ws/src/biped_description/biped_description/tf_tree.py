"""
The URDF's transform tree from the robot's state, as robot_state_publisher computes it.

Each URDF joint places its child link in its parent's frame: its origin (xyz, rpy), then,
for a revolute joint, a rotation by the joint's position about its axis. Fixed joints
give static transforms. The floating base adds ``odom -> base_link`` (the base's pose).

Three more frames sit where the wrenches act, with odom's axes (the wrenches' components
are in odom axes): ``l_sole_contact`` and ``r_sole_contact`` at the soles and
``hand_contact`` at the hand, children of ``l_sole``, ``r_sole`` and ``hand``.
"""
from __future__ import annotations

from dataclasses import dataclass
import xml.etree.ElementTree as ElementTree

from biped_description.sensors import quaternion
import numpy as np
import pinocchio as pin

ODOM = "odom"
BASE = "base_link"
#: The frame a wrench acts at -> the link it is attached to.
CONTACT_FRAMES = {"l_sole_contact": "l_sole", "r_sole_contact": "r_sole",
                  "hand_contact": "hand"}


@dataclass(frozen=True)
class Transform:
    """``child``'s pose in ``parent``: translation [m], rotation (x, y, z, w)."""

    parent: str
    child: str
    translation: np.ndarray
    rotation: np.ndarray


@dataclass(frozen=True)
class _Joint:
    name: str
    parent: str
    child: str
    origin: pin.SE3
    axis: np.ndarray | None          # None: a fixed joint


def _floats(text: str | None, default: str) -> np.ndarray:
    return np.array([float(v) for v in (text or default).split()])


def _joints(urdf: str) -> list:
    joints = []
    for joint in ElementTree.fromstring(urdf).iter("joint"):
        origin = joint.find("origin")
        xyz = _floats(origin.get("xyz") if origin is not None else None, "0 0 0")
        rpy = _floats(origin.get("rpy") if origin is not None else None, "0 0 0")
        kind = joint.get("type")
        if kind not in ("fixed", "revolute", "continuous"):
            raise ValueError(f"joint {joint.get('name')}: type {kind} is not supported")
        axis = None
        if kind != "fixed":
            element = joint.find("axis")
            axis = _floats(element.get("xyz") if element is not None else None, "1 0 0")
            axis = axis / np.linalg.norm(axis)
        joints.append(_Joint(joint.get("name"), joint.find("parent").get("link"),
                             joint.find("child").get("link"),
                             pin.SE3(pin.rpy.rpyToMatrix(*rpy), xyz), axis))
    return joints


class TransformTree:
    """The transforms of every link of ``urdf`` (text), in the tree's order."""

    def __init__(self, urdf: str):
        joints = _joints(urdf)
        self.moving = [j for j in joints if j.axis is not None]
        self.links = [BASE] + [j.child for j in joints]
        #: Transforms that never change (the fixed joints).
        self.static = [Transform(j.parent, j.child, j.origin.translation.copy(),
                                 quaternion(j.origin.rotation))
                       for j in joints if j.axis is None]
        self._fixed = {j.child: (j.parent, j.origin) for j in joints if j.axis is None}

    @property
    def joint_names(self) -> tuple:
        return tuple(j.name for j in self.moving)

    def transforms(self, base_position, base_orientation, joint_positions: dict) -> list:
        """
        Return ``odom -> base_link``, every moving joint's transform and the contact frames.

        For the base's position [m] and orientation (x, y, z, w) in odom and the joints' positions
        [rad] by name.
        """
        x, y, z, w = (float(v) for v in base_orientation)
        base = pin.SE3(pin.Quaternion(w, x, y, z).normalized().toRotationMatrix(),
                       np.asarray(base_position, dtype=float))
        local = {j.child: (j.parent, j.origin * pin.SE3(
            pin.exp3(j.axis * joint_positions[j.name]), np.zeros(3))) for j in self.moving}
        result = [Transform(ODOM, BASE, base.translation.copy(), quaternion(base.rotation))]
        result += [Transform(parent, child, placement.translation.copy(),
                             quaternion(placement.rotation))
                   for child, (parent, placement) in local.items()]
        placed = {BASE: base}

        def in_odom(link: str) -> pin.SE3:
            if link not in placed:
                parent, placement = local.get(link) or self._fixed[link]
                placed[link] = in_odom(parent) * placement
            return placed[link]
        for contact, link in CONTACT_FRAMES.items():
            # At the link's origin with odom's axes: the inverse of the link's rotation.
            result.append(Transform(link, contact, np.zeros(3),
                                    quaternion(in_odom(link).rotation.T)))
        return result
