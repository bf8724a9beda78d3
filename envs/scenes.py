"""The base of the tasks' MuJoCo scenes on the Franka Panda: model loading and the robot's state.

Each task's scene (``envs/<task>/scene.py``) subclasses :class:`Scene` and names its MJCF file
(``envs/<task>/<task>.xml``), which includes the shared robot and table of ``envs/assets/``.

Model loading: the Panda's MJCF and meshes come from the installed gymnasium-robotics package
(``gymnasium_robotics/envs/assets/kitchen_franka/franka_assets``). Its ``assets.xml`` names the
mesh directory relative to the main model file, so :func:`load_model` copies the task's MJCF and
the shared ones (``envs/assets/*.xml``) into a temporary directory beside a symlink to the
package's ``franka_assets`` and compiles it there; nothing of the package is copied into this
repository.

Changes made to the packaged robot with ``mujoco.MjSpec`` (why in brackets):

- gravity compensation on every robot body [a position-controlled arm then holds a recorded joint
  trajectory without sag, so replaying a demonstrated trajectory reproduces its poses];
- rotor armature 0.1 kg m^2 on the seven arm joints [close to the real Panda's reflected rotor
  inertia; it keeps the light distal joints stable at the 4 ms step];
- only the forearm (links 5-7), the hand and the fingers collide [the scripted and learned
  motions keep the upper arm far above the table; dropping the meshes of links 0-4 removes the
  permanent base-table contact and most of the narrow phase].
- each finger's twelve pad capsules are replaced by one box pad of the same extent [box contacts
  are analytic; the capsules against a held object needed the general convex solver and made a
  grasping step 3-6x as expensive as a free one].

Simulation options (``envs/assets/panda.xml``): 4 ms steps with the ``implicitfast`` integrator,
elliptic friction cones and ``impratio=10``. The implicit integration of the position actuators'
stiffness and the joint damping is what makes steps twice the package's 2 ms stable; elliptic
cones with a high impratio make the finger grasps hold without slip, so no weld assist is needed.
A primitive lasts 1.4 s on average: about 350 physics steps (70 control updates).
"""

from __future__ import annotations

import copy
import functools
import importlib.util
import os
import shutil
import tempfile
from pathlib import Path

import mujoco
import numpy as np
from numpy.typing import NDArray

from envs.errors import EnvError

ASSETS_DIR = Path(__file__).parent / "assets"

ARM_JOINTS = tuple(f"robot:panda0_joint{i}" for i in range(1, 8))
FINGER_JOINTS = ("robot:panda0_finger_joint1", "robot:panda0_finger_joint2")
FINGER_BODIES = ("panda0_leftfinger", "panda0_rightfinger")
HAND_SITE = "end_effector"
#: Hand 45 cm in front of the base, 35 cm above the table, pointing down (solved by IK).
HOME_QPOS = np.array([0.094, -0.312, -0.087, -2.348, -0.030, 0.468, 0.025])
#: Physics steps per control update (4 ms steps -> 50 Hz control).
CONTROL_STEPS = 5
_COLLIDING_LINKS = ("panda0_link5", "panda0_link6", "panda0_link7")
_ARMATURE = 0.1


def franka_assets_dir() -> Path:
    """The ``franka_assets`` directory of the installed gymnasium-robotics package."""
    # find_spec locates the package without importing it (the import is slow and prints).
    spec = importlib.util.find_spec("gymnasium_robotics")
    if spec is None or not spec.submodule_search_locations:
        raise EnvError("gymnasium-robotics is not installed (it provides the Panda's assets)")
    root = Path(spec.submodule_search_locations[0])
    path = root / "envs/assets/kitchen_franka/franka_assets"
    if not (path / "chain.xml").is_file():
        raise EnvError(f"{path}: gymnasium-robotics' Franka Panda assets not found")
    return path


@functools.cache
def _compiled_model(mjcf: Path) -> mujoco.MjModel:
    if not mjcf.is_file():
        raise EnvError(f"{mjcf}: scene MJCF file not found")
    with tempfile.TemporaryDirectory(prefix="mpgrammar_scene_") as tmp:
        os.symlink(franka_assets_dir(), Path(tmp) / "franka_assets")
        for xml in ASSETS_DIR.glob("*.xml"):
            shutil.copy(xml, tmp)
        shutil.copy(mjcf, tmp)
        spec = mujoco.MjSpec.from_file(str(Path(tmp) / mjcf.name))
        _adapt_robot(spec)
        return spec.compile()


def _adapt_robot(spec: mujoco.MjSpec) -> None:
    for body in spec.bodies:
        if not body.name.startswith("panda0_"):
            continue
        body.gravcomp = 1.0
        collides = body.name in _COLLIDING_LINKS or body.name.endswith("finger")
        for geom in body.geoms:
            is_pad = body.name.endswith("finger") and geom.type == mujoco.mjtGeom.mjGEOM_CAPSULE
            if not collides or is_pad:
                geom.contype = geom.conaffinity = 0
        if body.name.endswith("finger"):
            # One box pad per finger instead of the package's twelve capsules: the same contact
            # surface (inner face at the finger's joint position, 6 cm long), but box-box and
            # box-capsule contacts are analytic, whereas capsules against the objects needed
            # the general convex solver at ~10 us per pair while grasping.
            side = 1.0 if body.name == FINGER_BODIES[0] else -1.0
            pad = body.add_geom()
            pad.name = body.name + "_pad"
            pad.type = mujoco.mjtGeom.mjGEOM_BOX
            pad.size = [0.0095, 0.0075, 0.03]
            pad.pos = [0.0, side * 0.0075, 0.0625]
            pad.contype, pad.conaffinity, pad.condim = 1, 0, 4
            pad.friction = [1.0, 0.005, 0.0001]
            pad.solref = [0.01, 1.0]
            pad.solimp = [0.8, 0.9, 0.001, 0.5, 2.0]
            pad.margin = 0.001
            pad.group = 3
            pad.mass = 0.0
    for name in ARM_JOINTS:
        spec.joint(name).armature = _ARMATURE


def load_model(mjcf: str | Path) -> mujoco.MjModel:
    """A fresh copy of the compiled scene ``mjcf`` (a task's MJCF file, e.g.
    ``envs/tictactoe/tictactoe.xml``), with the shared robot and table beside it.

    The scene is compiled once per process; each call returns an independent copy.

    Raises:
        EnvError: the file is missing, or the gymnasium-robotics assets are missing.
    """
    return copy.deepcopy(_compiled_model(Path(mjcf).resolve()))


def _ids(model: mujoco.MjModel, kind: mujoco.mjtObj, names: tuple[str, ...]) -> NDArray:
    return np.array([mujoco.mj_name2id(model, kind, n) for n in names], dtype=np.int64)


class Scene:
    """A task scene: the model, its data, and the robot's state and commands.

    The robot state is the 8-vector ``[q1..q7, gripper]`` of ``primitives``: seven arm joint
    positions (rad) and the commanded gripper opening (m, the sum of the two finger targets,
    0 closed to 0.08 open).

    Subclasses name their MJCF file (``mjcf``) and their movable ``objects``, place them in
    ``_reset_objects`` and implement the task's hooks ``after_primitive`` (called by the
    executor after every primitive), ``is_success``, and, for the scripted demonstrator,
    ``half_height``; ``demonstration`` names the task's scripted motions.

    Args:
        object_jitter_m: half-width of the uniform jitter of object positions at reset.
    """

    task = ""
    mjcf: Path = Path()
    #: ``module:function`` of the task's scripted demonstration: ``(scene, demonstrator) ->
    #: {primitive name: () -> control rows}`` (``envs/<task>/demonstration.py``).
    demonstration = ""
    objects: tuple[str, ...] = ()

    def __init__(self, object_jitter_m: float = 0.01) -> None:
        self.model = load_model(self.mjcf)
        self.data = mujoco.MjData(self.model)
        self.object_jitter_m = object_jitter_m
        m = self.model
        joints = _ids(m, mujoco.mjtObj.mjOBJ_JOINT, ARM_JOINTS)
        self.arm_qpos_adr = m.jnt_qposadr[joints]
        self.arm_dof_adr = m.jnt_dofadr[joints]
        self.finger_qpos_adr = m.jnt_qposadr[_ids(m, mujoco.mjtObj.mjOBJ_JOINT, FINGER_JOINTS)]
        self.home_qpos = HOME_QPOS.copy()
        # A position servo with joint damping lags a moving target by damping / kp seconds.
        self.arm_lead_s = m.dof_damping[self.arm_dof_adr] / m.actuator_gainprm[:7, 0]
        # The package's actuators are in joint order: 7 arm joints, then the two fingers.
        if not np.array_equal(m.actuator_trnid[:7, 0], joints):
            raise EnvError("Panda actuators are not in arm-joint order")
        self.finger_geoms = frozenset(
            int(g)
            for g in range(m.ngeom)
            if m.body(m.geom_bodyid[g]).name in FINGER_BODIES and m.geom_contype[g]
        )
        self.left_finger_geoms = frozenset(
            g for g in self.finger_geoms if m.body(m.geom_bodyid[g]).name == FINGER_BODIES[0]
        )
        self._left_mask = np.zeros(m.ngeom, dtype=bool)
        self._left_mask[list(self.left_finger_geoms)] = True
        self._right_mask = np.zeros(m.ngeom, dtype=bool)
        self._right_mask[list(self.finger_geoms - self.left_finger_geoms)] = True
        self.hand_site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, HAND_SITE)
        self.home_key = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_KEY, "home")
        self.rng = np.random.default_rng(0)

    @property
    def control_dt(self) -> float:
        """Seconds between control updates."""
        return CONTROL_STEPS * self.model.opt.timestep

    def reset(self, rng: np.random.Generator) -> None:
        """Arm at home with the hand open, objects at their (jittered) start positions."""
        self.rng = rng
        mujoco.mj_resetDataKeyframe(self.model, self.data, self.home_key)
        mujoco.mj_kinematics(self.model, self.data)
        self._reset_objects()
        mujoco.mj_forward(self.model, self.data)

    def _reset_objects(self) -> None:
        raise NotImplementedError

    def robot_state(self) -> NDArray[np.float64]:
        """(8,) arm joint positions (rad) and commanded gripper opening (m)."""
        state = np.empty(8)
        state[:7] = self.data.qpos[self.arm_qpos_adr]
        state[7] = self.data.ctrl[7] + self.data.ctrl[8]
        return state

    def hand_position(self) -> NDArray[np.float64]:
        """(3,) world position of the point between the fingers."""
        return self.data.site_xpos[self.hand_site].copy()

    def place_free_body(self, body: str, position: NDArray, yaw: float = 0.0) -> None:
        """Put a free body at rest at ``position`` (3,) with a rotation ``yaw`` about z."""
        joint = self.model.body(body).jntadr[0]
        adr = self.model.jnt_qposadr[joint]
        self.data.qpos[adr : adr + 3] = position
        self.data.qpos[adr + 3 : adr + 7] = [np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)]
        dof = self.model.jnt_dofadr[joint]
        self.data.qvel[dof : dof + 6] = 0.0

    def body_position(self, body: str) -> NDArray[np.float64]:
        """(3,) world position of a body's frame."""
        return self.data.xpos[self.model.body(body).id].copy()

    def touched_bodies(self) -> tuple[frozenset[int], frozenset[int]]:
        """Ids of the bodies that the (left, right) finger touches now."""
        ncon = self.data.ncon
        if ncon == 0:
            return frozenset(), frozenset()
        geoms = self.data.contact.geom[:ncon]
        bodies = self.model.geom_bodyid[geoms]
        touched = []
        for mask in (self._left_mask, self._right_mask):
            first, second = mask[geoms[:, 0]], mask[geoms[:, 1]]
            touched.append(frozenset(bodies[first, 1].tolist() + bodies[second, 0].tolist()))
        return touched[0], touched[1]

    def finger_contacts(self, body: str) -> tuple[bool, bool]:
        """Whether the (left, right) finger touches ``body``."""
        body_id = self.model.body(body).id
        left, right = self.touched_bodies()
        return body_id in left, body_id in right

    def is_grasped(self, body: str) -> bool:
        """Both fingers touch ``body``."""
        return all(self.finger_contacts(body))

    def held_object(self) -> str | None:
        """The object both fingers touch, if any."""
        left, right = self.touched_bodies()
        for item in self.objects:
            body = self.model.body(item).id
            if body in left and body in right:
                return item
        return None

    def after_primitive(self, name: str) -> None:
        """Task hook run after each executed primitive (e.g. the person taking an item)."""

    def is_success(self) -> bool:
        raise NotImplementedError

    def half_height(self, kind: str) -> float:
        """Half the height of an object of ``kind`` (for grasp poses)."""
        raise NotImplementedError
