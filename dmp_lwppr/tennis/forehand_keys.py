"""The forehand's script: its racket key poses, key angles and contact velocity.

The data :func:`dmp_lwppr.tennis.teacher.forehand_demonstration` is made from (its module
docstring says how): the four racket key poses (:data:`FOREHAND_KEYS`: ready 0 s,
backswing 0.44 s, contact 0.62 s, finish 0.92 s), the key angles (deg) of the joints
that :data:`POSTURE_JOINTS` names, the racket velocity asked for at contact
(:data:`CONTACT_SPEED` 24 m/s rising :data:`CONTACT_ELEVATION_DEG` 10 deg) and the
preferred joint velocities there.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

from dmp_lwppr.sim import humanoid as sim

#: Joints the inverse kinematics moves: trunk then right arm.
IK_JOINTS: tuple[str, ...] = sim.TORSO_JOINTS + sim.ARM_JOINTS


@dataclass(frozen=True)
class KeyPose:
    """A racket key pose of the forehand.

    Attributes
    ----------
    name : str
    time : float
        Nominal time (s) from the start of the movement.
    racket : tuple of 3 floats
        Racket-centre position (m, world frame).
    normal : tuple of 3 floats or None
        Desired string-bed normal (unit vector), or None for free orientation.
    posture : dict of str to float
        Human-looking posture (deg) the IK is pulled towards in its null space, for the
        IK joints; and the scripted angles (deg) of the other joints.
    """

    name: str
    time: float
    racket: tuple[float, float, float]
    normal: tuple[float, float, float] | None
    posture: Mapping[str, float]


#: Joints whose key angles :data:`POSTURE_DEG` gives (IK joints: the null-space posture;
#: the others: their scripted angle). Joints not listed stay at 0.
POSTURE_JOINTS: tuple[str, ...] = (
    "torso_flex", "torso_rot", "r_shoulder_flex", "r_shoulder_abd", "r_shoulder_rot",
    "r_elbow", "r_forearm_rot", "r_wrist_flex", "r_wrist_dev",
    "l_shoulder_flex", "l_shoulder_abd", "l_elbow", "l_shoulder_rot",
    "r_hip_flex", "l_hip_flex", "r_knee", "l_knee", "r_ankle_flex", "l_ankle_flex",
    "neck_flex", "neck_rot",
)  # fmt: skip

#: Key angles (deg) per key pose, in :data:`POSTURE_JOINTS` order.
POSTURE_DEG: dict[str, tuple[float, ...]] = {
    # trunk | right arm (IK null-space posture) | left arm | hips, knees, ankles | neck
    "ready": (10, 0, 35, 15, 20, 70, 0, 0, 0, 30, 10, 70, 30, 20, 20, 25, 25, 5, 5, 10, 0),
    "backswing": (10, -35, 10, 60, -40, 40, 20, -20, 0, 80, 5, 20, 20, 30, 25, 40, 35, 5, 5,
                  15, 35),
    "contact": (10, 10, 30, 35, 0, 30, 10, -20, 0, 45, 15, 60, 40, 15, 15, 15, 20, 5, 5, 25, -15),
    "finish": (10, 40, 110, 20, 60, 100, 30, 0, 0, 30, 10, 70, 30, 20, 20, 25, 25, 5, 5, 10, 0),
}  # fmt: skip


def _posture(name: str) -> dict[str, float]:
    return dict(zip(POSTURE_JOINTS, POSTURE_DEG[name], strict=True))


#: The forehand's key poses (open stance, the net is at +x): time (s), racket centre (m),
#: string-bed normal at contact (facing the net). The backswing and finish racket
#: positions only seed the inverse kinematics: the angles of the IK joints there follow
#: from the contact velocity (module docstring, step 3).
FOREHAND_KEYS: tuple[KeyPose, ...] = (
    KeyPose("ready", 0.0, (0.50, -0.30, 1.05), None, _posture("ready")),
    KeyPose("backswing", 0.44, (-0.30, -0.85, 1.30), None, _posture("backswing")),
    KeyPose("contact", 0.62, (0.20, -0.90, 1.00), (1.0, 0.0, 0.0), _posture("contact")),
    KeyPose("finish", 0.92, (0.00, 0.35, 1.50), None, _posture("finish")),
)

#: Racket-centre speed (m/s) and elevation (deg, low to high) asked for at contact.
CONTACT_SPEED = 24.0
CONTACT_ELEVATION_DEG = 10.0
#: Preferred joint velocities at contact (rad/s) and the cost of leaving them, in
#: :data:`IK_JOINTS` order (trunk flexion, bend, rotation; shoulder flexion, abduction,
#: rotation; elbow; pronation; wrist flexion, deviation).
CONTACT_VELOCITY_PREF = (0.0, 0.0, 8.0, 6.0, -3.0, 6.0, -2.0, 3.0, 5.0, 0.0)
CONTACT_VELOCITY_WEIGHT = (8.0, 8.0, 1.0, 1.0, 1.0, 1.0, 2.0, 2.0, 3.0, 3.0)
#: Follow-through displacement is ``qd_c T2 / FOLLOW_THROUGH_RATIO`` (a quintic from
#: ``(qd_c, 0)`` to rest is monotone for ratios up to 2.5).
FOLLOW_THROUGH_RATIO = 2.5
#: Clearance of the backswing and finish angles from the joint limits (deg).
SWING_RANGE_MARGIN_DEG = 6.0
