<!-- Tic-tac-toe turn (paper Section V-A): a 3x3 board with the target cells `left` and `right`,
     and two stones waiting at the `near` and `far` supply positions. -->
<mujoco model="tictactoe">
  <include file="panda.xml"/>
  <include file="table.xml"/>

  <asset>
    <material name="board" rgba=".93 .9 .8 1"/>
    <material name="line" rgba=".15 .15 .15 1"/>
    <material name="stone" rgba=".8 .15 .12 1"/>
    <material name="target" rgba=".2 .7 .3 .5"/>
    <material name="supply" rgba=".3 .4 .9 .5"/>
  </asset>

  <worldbody>
    <!-- Board: 27 cm square, 9 cm cells, centred at (0.5, 0). -->
    <body name="board" pos="0.5 0 0">
      <geom name="board" class="collision" type="box" size="0.135 0.135 0.004" pos="0 0 0.004"
            material="board"/>
      <geom class="visual" type="box" size="0.135 0.002 0.0005" pos="0 0.045 0.0085" material="line"/>
      <geom class="visual" type="box" size="0.135 0.002 0.0005" pos="0 -0.045 0.0085" material="line"/>
      <geom class="visual" type="box" size="0.002 0.135 0.0005" pos="0.045 0 0.0085" material="line"/>
      <geom class="visual" type="box" size="0.002 0.135 0.0005" pos="-0.045 0 0.0085" material="line"/>
      <site name="left" pos="0 0.09 0.008" size="0.03 0.0005" type="cylinder" material="target"/>
      <site name="right" pos="0 -0.09 0.008" size="0.03 0.0005" type="cylinder" material="target"/>
    </body>
    <site name="near" pos="0.35 -0.32 0" size="0.03 0.0005" type="cylinder" material="supply"/>
    <site name="far" pos="0.6 -0.32 0" size="0.03 0.0005" type="cylinder" material="supply"/>

    <!-- Stones: 4 cm wide, 4 cm high, 30 g. -->
    <body name="stone_near" pos="0.35 -0.32 0.02">
      <freejoint name="stone_near"/>
      <geom name="stone_near" class="collision" type="cylinder" size="0.02 0.02" mass="0.03"
            material="stone"/>
    </body>
    <body name="stone_far" pos="0.6 -0.32 0.02">
      <freejoint name="stone_far"/>
      <geom name="stone_far" class="collision" type="cylinder" size="0.02 0.02" mass="0.03"
            material="stone"/>
    </body>
  </worldbody>

  <keyframe>
    <key name="home"
         qpos="0.094 -0.312 -0.087 -2.348 -0.03 0.468 0.025 0.04 0.04
               0.35 -0.32 0.02 1 0 0 0  0.6 -0.32 0.02 1 0 0 0"
         ctrl="0.094 -0.312 -0.087 -2.348 -0.03 0.468 0.025 0.04 0.04"/>
  </keyframe>
</mujoco>
