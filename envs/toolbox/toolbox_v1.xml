<!-- ToolboxAssembly-v1: toolbox.xml with the scene fixes of issue 12: a collision floor, screw
     heads that collide, torsional and rolling friction (condim 6) on the screws.
     Toolbox assembly (paper Section V-B): a supply of four boards and four screws, and a
     handover zone where a simulated person takes each item once the gripper has released it there.
     The supply is a dispenser: the next item of a kind is presented at its slot (`board_slot`,
     `screw_slot`) once the previous one has left it; the waiting items rest in the stock rows at
     the table's sides. A taken item is moved to the person's bin at the far end of the table
     (out of the arm's reach). Both are done by envs/toolbox/scene.py between primitives. -->
<mujoco model="toolbox-v1">
  <include file="panda.xml"/>
  <include file="table.xml"/>

  <default>
    <default class="rolling">
      <!-- condim 6: torsional and rolling friction, so a tipped screw comes to rest. -->
      <geom contype="1" conaffinity="1" group="0" condim="6" friction="1 0.01 0.002"/>
    </default>
  </default>

  <asset>
    <material name="board" rgba=".85 .65 .3 1"/>
    <material name="screw" rgba=".6 .62 .66 1"/>
    <material name="handover" rgba=".2 .7 .3 1"/>
    <material name="slot" rgba=".3 .4 .9 .5"/>
    <material name="person" rgba=".35 .45 .7 1"/>
    <material name="skin" rgba=".9 .75 .62 1"/>
  </asset>

  <worldbody>
    <site name="board_slot" pos="0.42 -0.3 0" size="0.08 0.035 0.0005" type="box"
          material="slot"/>
    <site name="screw_slot" pos="0.42 0.3 0" size="0.03 0.0005" type="cylinder"
          material="slot"/>
    <!-- The floor collides (table.xml's is visual only): what falls off the table rests here. -->
    <geom name="floor_collision" class="collision" type="plane" size="0 0 0.1" pos="0 0 -0.75"
          group="3"/>
    <!-- Handover zone: a tray the person takes items from. -->
    <geom name="handover" class="collision" type="box" size="0.1 0.1 0.004" pos="0.68 0 0.004"
          material="handover"/>
    <site name="handover" pos="0.68 0 0.008" size="0.1 0.1 0.06" type="box" rgba="0 0 0 0"/>
    <!-- The person (visual only) and the bin of taken items. -->
    <geom class="visual" type="capsule" size="0.16 0.3" pos="1.45 0 0.2" material="person"/>
    <geom class="visual" type="sphere" size="0.11" pos="1.45 0 0.68" material="skin"/>
    <geom class="visual" type="capsule" size="0.04" fromto="1.38 -0.14 0.42 1.18 -0.22 0.08"
          material="person"/>
    <geom class="visual" type="box" size="0.08 0.42 0.003" pos="1.06 0 0.003" rgba=".3 .3 .3 1"/>

    <body name="board_0" pos="0.42 -0.3 0.012">
      <freejoint name="board_0"/>
      <geom name="board_0" class="collision" type="box" size="0.07 0.02 0.012" mass="0.08"
            material="board"/>
    </body>
    <body name="board_1" pos="0.2 -0.58 0.012">
      <freejoint name="board_1"/>
      <geom name="board_1" class="collision" type="box" size="0.07 0.02 0.012" mass="0.08"
            material="board"/>
    </body>
    <body name="board_2" pos="0.35 -0.58 0.012">
      <freejoint name="board_2"/>
      <geom name="board_2" class="collision" type="box" size="0.07 0.02 0.012" mass="0.08"
            material="board"/>
    </body>
    <body name="board_3" pos="0.5 -0.58 0.012">
      <freejoint name="board_3"/>
      <geom name="board_3" class="collision" type="box" size="0.07 0.02 0.012" mass="0.08"
            material="board"/>
    </body>
    <body name="screw_0" pos="0.42 0.3 0.035">
      <freejoint name="screw_0"/>
      <geom name="screw_0" class="rolling" type="cylinder" size="0.012 0.035" mass="0.036"
            material="screw"/>
      <geom name="screw_0_head" class="rolling" type="cylinder" size="0.019 0.006" pos="0 0 0.041"
            mass="0.004" material="screw"/>
    </body>
    <body name="screw_1" pos="0.2 0.58 0.035">
      <freejoint name="screw_1"/>
      <geom name="screw_1" class="rolling" type="cylinder" size="0.012 0.035" mass="0.036"
            material="screw"/>
      <geom name="screw_1_head" class="rolling" type="cylinder" size="0.019 0.006" pos="0 0 0.041"
            mass="0.004" material="screw"/>
    </body>
    <body name="screw_2" pos="0.35 0.58 0.035">
      <freejoint name="screw_2"/>
      <geom name="screw_2" class="rolling" type="cylinder" size="0.012 0.035" mass="0.036"
            material="screw"/>
      <geom name="screw_2_head" class="rolling" type="cylinder" size="0.019 0.006" pos="0 0 0.041"
            mass="0.004" material="screw"/>
    </body>
    <body name="screw_3" pos="0.5 0.58 0.035">
      <freejoint name="screw_3"/>
      <geom name="screw_3" class="rolling" type="cylinder" size="0.012 0.035" mass="0.036"
            material="screw"/>
      <geom name="screw_3_head" class="rolling" type="cylinder" size="0.019 0.006" pos="0 0 0.041"
            mass="0.004" material="screw"/>
    </body>
  </worldbody>

  <keyframe>
    <key name="home"
         qpos="0.094 -0.312 -0.087 -2.348 -0.03 0.468 0.025 0.04 0.04
               0.42 -0.3 0.012 1 0 0 0
               0.2 -0.58 0.012 1 0 0 0
               0.35 -0.58 0.012 1 0 0 0
               0.5 -0.58 0.012 1 0 0 0
               0.42 0.3 0.035 1 0 0 0
               0.2 0.58 0.035 1 0 0 0
               0.35 0.58 0.035 1 0 0 0
               0.5 0.58 0.035 1 0 0 0"
         ctrl="0.094 -0.312 -0.087 -2.348 -0.03 0.468 0.025 0.04 0.04"/>
  </keyframe>
</mujoco>
