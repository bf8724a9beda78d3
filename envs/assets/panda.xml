<!-- Franka Panda (7-DoF arm + parallel gripper, position actuators) from the installed
     gymnasium-robotics package. `franka_assets/` is not part of this repository: envs/scenes.py
     compiles this file beside a symlink to
     gymnasium_robotics/envs/assets/kitchen_franka/franka_assets (meshes are never copied).
     envs/scenes.py also adds gravity compensation and rotor armature to the arm and restricts
     collisions to the forearm, hand and fingers (see the module docstring). -->
<mujoco model="panda">
  <include file="franka_assets/assets.xml"/>
  <compiler angle="radian" autolimits="true"/>
  <!-- 4 ms implicit-fast steps: see envs/scenes.py for the justification. -->
  <option timestep="0.004" integrator="implicitfast" cone="elliptic" impratio="10"/>

  <default>
    <default class="task">
      <!-- Task objects are simple shapes that are their own visuals, so the collision class is
           rendered (group 0); decorations use the non-colliding visual class. -->
      <default class="visual">
        <geom contype="0" conaffinity="0" group="2"/>
      </default>
      <default class="collision">
        <geom contype="1" conaffinity="1" group="0" condim="4" friction="1 0.01 0.001"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="robot" pos="0 0 0">
      <include file="franka_assets/chain.xml"/>
    </body>
  </worldbody>

  <include file="franka_assets/actuator.xml"/>
</mujoco>
