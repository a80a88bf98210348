"""The AlienGo quadruped with the probing arm built into one generated URDF.

The arm is part of the robot's own multibody (not a second body held by a constraint): the
pybullet_data ``aliengo/aliengo.urdf`` is read, its mesh paths made absolute, and the arm's links
and joints appended to the trunk. A single multibody keeps the 100 N probing reaction rigid
(a fixed user constraint would stretch under it) and costs nothing extra to step.

Arm kinematics (base frame, m / rad): a mast on the trunk top carries the shoulder at
``ARM_MOUNT`` (on the trunk's vertical axis, so the reach band is measured from the base
centre); ``arm_yaw`` turns about z, ``arm_pitch`` about the yawed y axis (positive = tip down),
and ``arm_reach`` is a prismatic stage along the link that is set while aiming and then held, so
that the tip touches the ground at the target's distance. The probing motion itself is the
paper's 2 DoF: yaw to the target, pitch down, hold (paper 5.3). The tip is a frictionless sphere
so that the ground's reaction on it is its normal force alone.

Leg kinematics: AlienGo thigh and calf are 0.25 m; the hip abduction axis is x, thigh and calf
turn about y; the thigh sits 0.083 m out from the abduction axis.
"""

from __future__ import annotations

import math
import os
import re
import tempfile
from dataclasses import dataclass

import numpy as np

LEGS: tuple[str, ...] = ("FR", "FL", "RR", "RL")
#: Hip joint positions in the trunk frame (m).
HIP_XY = np.array([[0.2399, -0.051], [0.2399, 0.051], [-0.2399, -0.051], [-0.2399, 0.051]])
#: Signed lateral offset of the thigh from the abduction axis (m), per leg.
THIGH_OFFSET = np.array([-0.083, 0.083, -0.083, 0.083])
THIGH_LEN = 0.25  # m
CALF_LEN = 0.25  # m
FOOT_RADIUS = 0.0265  # m, collision sphere of the toe
TRUNK_HALF = (0.3235, 0.075, 0.056)  # m, half extents of the trunk collision box
#: Shoulder of the arm in the trunk frame (m): on the trunk's vertical axis, above the top.
ARM_MOUNT = (0.0, 0.0, 0.16)
ARM_TIP_RADIUS = 0.02  # m
ARM_BASE_LEN = 0.45  # m, shoulder-to-tip length with the prismatic stage retracted


@dataclass(frozen=True)
class ArmGeometry:
    """Arm sizes (m): link length at zero extension and the prismatic stage's travel."""

    base_len: float = ARM_BASE_LEN
    max_extension: float = 0.75


def aliengo_dir() -> str:
    import pybullet_data

    return os.path.join(pybullet_data.getDataPath(), "aliengo")


#: The paper's AlienGo with arm and computer weighs about 25 kg (paper 6); the URDF's AlienGo
#: is 20.6 kg and the arm 1.3 kg, so a payload box (computer, battery) on the trunk makes it up.
PAYLOAD_KG = 3.1


def _arm_urdf(geom: ArmGeometry) -> str:
    mx, my, mz = ARM_MOUNT
    L0 = geom.base_len
    r = ARM_TIP_RADIUS
    return f"""
  <joint name="payload_joint" type="fixed">
    <origin rpy="0 0 0" xyz="-0.12 0 {TRUNK_HALF[2] + 0.03}"/>
    <parent link="trunk"/>
    <child link="payload"/>
  </joint>
  <link name="payload">
    <visual><geometry><box size="0.2 0.12 0.06"/></geometry><material name="grey"/></visual>
    <inertial><mass value="{PAYLOAD_KG}"/><inertia ixx="5e-3" ixy="0" ixz="0" iyy="1e-2" iyz="0" izz="1e-2"/></inertial>
  </link>
  <joint name="arm_mast_joint" type="fixed">
    <origin rpy="0 0 0" xyz="{mx} {my} {mz}"/>
    <parent link="trunk"/>
    <child link="arm_mast"/>
  </joint>
  <link name="arm_mast">
    <visual><origin xyz="0 0 {-(mz - TRUNK_HALF[2]) / 2}"/>
      <geometry><cylinder length="{mz - TRUNK_HALF[2]}" radius="0.03"/></geometry>
      <material name="grey"/></visual>
    <inertial><mass value="0.3"/><inertia ixx="1e-3" ixy="0" ixz="0" iyy="1e-3" iyz="0" izz="1e-3"/></inertial>
  </link>
  <joint name="arm_yaw" type="revolute">
    <origin rpy="0 0 0" xyz="0 0 0"/>
    <parent link="arm_mast"/><child link="arm_yaw_link"/>
    <axis xyz="0 0 1"/>
    <limit effort="40" lower="-3.2" upper="3.2" velocity="6"/>
  </joint>
  <link name="arm_yaw_link">
    <visual><geometry><sphere radius="0.04"/></geometry><material name="red"/></visual>
    <inertial><mass value="0.3"/><inertia ixx="1e-3" ixy="0" ixz="0" iyy="1e-3" iyz="0" izz="1e-3"/></inertial>
  </link>
  <joint name="arm_pitch" type="revolute">
    <origin rpy="0 0 0" xyz="0 0 0"/>
    <parent link="arm_yaw_link"/><child link="arm_pitch_link"/>
    <axis xyz="0 1 0"/>
    <limit effort="200" lower="-1.6" upper="1.6" velocity="6"/>
  </joint>
  <link name="arm_pitch_link">
    <visual><origin rpy="0 1.5707963 0" xyz="{L0 / 2} 0 0"/>
      <geometry><cylinder length="{L0}" radius="0.018"/></geometry><material name="grey"/></visual>
    <inertial><origin xyz="{L0 / 2} 0 0"/><mass value="0.3"/>
      <inertia ixx="1e-4" ixy="0" ixz="0" iyy="5e-3" iyz="0" izz="5e-3"/></inertial>
  </link>
  <joint name="arm_reach" type="prismatic">
    <origin rpy="0 0 0" xyz="0 0 0"/>
    <parent link="arm_pitch_link"/><child link="arm_tip"/>
    <axis xyz="1 0 0"/>
    <limit effort="2000" lower="0" upper="{geom.max_extension}" velocity="2"/>
  </joint>
  <link name="arm_tip">
    <visual><origin rpy="0 1.5707963 0" xyz="{L0 - 0.15} 0 0"/>
      <geometry><cylinder length="0.3" radius="0.012"/></geometry><material name="white"/></visual>
    <visual><origin xyz="{L0} 0 0"/><geometry><sphere radius="{r}"/></geometry>
      <material name="red"/></visual>
    <collision><origin xyz="{L0} 0 0"/><geometry><sphere radius="{r}"/></geometry></collision>
    <inertial><origin xyz="{L0} 0 0"/><mass value="0.2"/>
      <inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial>
  </link>
"""


def write_urdf(geom: ArmGeometry, directory: str | None = None) -> str:
    """Write the AlienGo + arm URDF into ``directory`` (a new temp dir by default); its path."""
    src = os.path.join(aliengo_dir(), "aliengo.urdf")
    with open(src, encoding="utf-8") as fh:
        text = fh.read()
    mesh_dir = os.path.join(aliengo_dir(), "meshes")
    text = re.sub(r'filename="meshes/', f'filename="{mesh_dir}/', text)
    text = text.replace("</robot>", _arm_urdf(geom) + "\n</robot>")
    directory = directory or tempfile.mkdtemp(prefix="terraprobe-aliengo-")
    path = os.path.join(directory, "aliengo_probe.urdf")
    with open(path, "w", encoding="utf-8") as fh:
        fh.write(text)
    return path


def leg_ik(x: float, y: float, z: float, offset: float) -> tuple[float, float, float]:
    """Joint angles [abduction, thigh, calf] (rad) placing one foot centre at (x, y, z), in the
    trunk frame relative to its hip joint (m); ``offset`` is the leg's signed thigh offset (m).

    Plain floats: the gait calls this four times every control step. ``arctan2`` and ``arccos``
    are numpy's, whose results differ from :mod:`math`'s in the last bit, so the trajectories
    stay those of the vectorised solver this replaced."""
    r2 = max(y * y + z * z - offset * offset, 1e-6)
    L = math.sqrt(r2)
    q1 = _atan2(z, y) - _atan2(-L, offset)
    q1 = (q1 + np.pi) % (2 * np.pi) - np.pi
    l1, l2 = THIGH_LEN, CALF_LEN
    d2 = min(max(x * x + r2, 0.05 ** 2), (l1 + l2 - 1e-3) ** 2)
    c3 = min(max((d2 - l1 * l1 - l2 * l2) / (2 * l1 * l2), -1.0), 1.0)
    q3 = -_acos(c3)
    q2 = _atan2(-x, L) - _atan2(l2 * math.sin(q3), l1 + l2 * math.cos(q3))
    return float(q1), float(q2), float(q3)


_atan2, _acos = np.arctan2, np.arccos
