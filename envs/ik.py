"""Damped-least-squares inverse kinematics on MuJoCo's site Jacobians (``mj_jacSite``).

The solver works on its own ``MjData`` (kinematics only), so it never disturbs a running
simulation. A null-space term pulls the arm towards a rest posture, which keeps the elbow where a
person teaching the robot would put it and makes solutions of nearby targets nearby.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import NDArray

from envs.errors import EnvError

#: The site-frame rotation of a hand pointing straight down with the fingers closing along
#: world y (columns are the site's x, y, z axes in world coordinates).
HAND_DOWN = np.array([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]])


@dataclass(frozen=True, slots=True)
class IKResult:
    """The outcome of one IK solve.

    Attributes:
        qpos: (n_joints,) joint positions, rad.
        position_error_m: remaining distance of the site from the target.
        rotation_error_rad: remaining angle between the site frame and the target frame.
    """

    qpos: NDArray[np.float64]
    position_error_m: float
    rotation_error_rad: float

    @property
    def converged(self) -> bool:
        return self.position_error_m < 1e-3 and self.rotation_error_rad < 1e-2


class DampedLeastSquaresIK:
    """Position-and-orientation IK for one site over a set of joints.

    Args:
        model: the compiled scene.
        site: name of the controlled site (the Panda's ``end_effector``, between the fingers).
        joint_dofs: (n_joints,) dof indices of the hinge joints moved by IK.
        rest_qpos: (n_joints,) posture that the null-space term pulls towards.
        damping: DLS damping (m or rad); larger is slower but steadier near singularities.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        site: str,
        joint_dofs: NDArray[np.int64],
        rest_qpos: NDArray[np.float64],
        damping: float = 0.03,
    ) -> None:
        site_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, site)
        if site_id < 0:
            raise EnvError(f"IK: the model has no site {site!r}")
        self._model = model
        self._data = mujoco.MjData(model)
        self._site = site_id
        self._dofs = np.asarray(joint_dofs, dtype=np.int64)
        self._qpos_adr = model.jnt_qposadr[model.dof_jntid[self._dofs]]
        self._rest = np.asarray(rest_qpos, dtype=np.float64)
        self._damping = damping
        jnt = model.dof_jntid[self._dofs]
        self._lower = model.jnt_range[jnt, 0]
        self._upper = model.jnt_range[jnt, 1]
        self._jacp = np.zeros((3, model.nv))
        self._jacr = np.zeros((3, model.nv))

    def site_pose(self, qpos: NDArray[np.float64]) -> tuple[NDArray, NDArray]:
        """The site's world position (3,) and rotation matrix (3, 3) at joint positions qpos."""
        self._set(qpos)
        return self._data.site_xpos[self._site].copy(), self._data.site_xmat[self._site].reshape(
            3, 3
        ).copy()

    def solve(
        self,
        target_pos: NDArray[np.float64],
        target_rot: NDArray[np.float64],
        initial_qpos: NDArray[np.float64],
        max_iterations: int = 200,
        rest_gain: float = 0.05,
    ) -> IKResult:
        """Joint positions that put the site at ``target_pos`` with rotation ``target_rot``.

        Args:
            target_pos: (3,) world position, m.
            target_rot: (3, 3) world rotation matrix of the site frame.
            initial_qpos: (n_joints,) starting guess (the current arm posture).
            max_iterations: Newton steps.
            rest_gain: weight of the null-space pull towards the rest posture.

        Returns:
            The solution and its remaining errors (check ``converged``).
        """
        q = np.clip(np.asarray(initial_qpos, dtype=np.float64).copy(), self._lower, self._upper)
        target_quat = np.empty(4)
        mujoco.mju_mat2Quat(target_quat, np.asarray(target_rot, dtype=np.float64).ravel())
        site_quat = np.empty(4)
        error_quat = np.empty(4)
        rot_error = np.empty(3)
        eye6 = np.eye(6)
        n = len(q)
        pos_err = rot_norm = np.inf
        for _ in range(max_iterations):
            self._set(q)
            pos_error = target_pos - self._data.site_xpos[self._site]
            mujoco.mju_mat2Quat(site_quat, self._data.site_xmat[self._site])
            mujoco.mju_negQuat(error_quat, site_quat)
            mujoco.mju_mulQuat(error_quat, target_quat, error_quat)
            mujoco.mju_quat2Vel(rot_error, error_quat, 1.0)
            pos_err, rot_norm = float(np.linalg.norm(pos_error)), float(np.linalg.norm(rot_error))
            if pos_err < 1e-4 and rot_norm < 1e-3:
                break
            mujoco.mj_jacSite(self._model, self._data, self._jacp, self._jacr, self._site)
            jac = np.vstack([self._jacp[:, self._dofs], self._jacr[:, self._dofs]])
            error = np.concatenate([pos_error, rot_error])
            inverse = jac.T @ np.linalg.inv(jac @ jac.T + self._damping**2 * eye6)
            step = inverse @ error
            null = np.eye(n) - inverse @ jac
            step += null @ (rest_gain * (self._rest - q))
            norm = np.linalg.norm(step)
            if norm > 0.2:  # keep Newton steps small: the problem is only locally linear
                step *= 0.2 / norm
            q = np.clip(q + step, self._lower, self._upper)
        return IKResult(q, pos_err, rot_norm)

    def _set(self, qpos: NDArray[np.float64]) -> None:
        self._data.qpos[self._qpos_adr] = qpos
        mujoco.mj_kinematics(self._model, self._data)
        mujoco.mj_comPos(self._model, self._data)
