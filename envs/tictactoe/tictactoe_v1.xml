<!-- Tic-tac-toe turn, v1: the full 3x3 board (cells cell0..cell8), the robot's stones at the
     `near` and `far` sources (a source may be empty), and six stones of earlier moves that take
     cells at reset. Stones not in play wait, at rest, in the spare row at y = 0.6, out of the
     arm's way. Differences from v0 (tictactoe.xml, unchanged): a collision floor, a board whose
     collision box reaches 4 cm below its top and stiffer stone contacts (a stone dropped from
     home height no longer sinks into the 8 mm board). -->
<mujoco model="tictactoe_v1">
  <include file="panda.xml"/>
  <include file="table.xml"/>

  <default>
    <default class="stone">
      <geom type="cylinder" size="0.02 0.02" mass="0.03" contype="1" conaffinity="1" group="0"
            condim="4" friction="1 0.01 0.001"
            solref="0.008 1" solimp="0.95 0.99 0.001 0.5 2"/>
    </default>
  </default>

  <asset>
    <material name="board" rgba=".93 .9 .8 1"/>
    <material name="line" rgba=".15 .15 .15 1"/>
    <material name="stone" rgba=".8 .15 .12 1"/>
    <material name="board_stone" rgba=".15 .25 .75 1"/>
    <material name="cell" rgba=".2 .7 .3 .25"/>
    <material name="supply" rgba=".3 .4 .9 .5"/>
  </asset>

  <worldbody>
    <geom name="floor_collision" type="plane" size="3 3 0.1" pos="0 0 -0.75" class="collision"
          rgba="0 0 0 0"/>
    <!-- Board: 27 cm square, 9 cm cells, centred at (0.5, 0), top at z = 0.008. -->
    <body name="board" pos="0.5 0 0">
      <geom name="board" class="collision" type="box" size="0.135 0.135 0.024" pos="0 0 -0.016"
            material="board" solref="0.008 1" solimp="0.95 0.99 0.001 0.5 2"/>
      <geom class="visual" type="box" size="0.135 0.002 0.0005" pos="0 0.045 0.0085" material="line"/>
      <geom class="visual" type="box" size="0.135 0.002 0.0005" pos="0 -0.045 0.0085" material="line"/>
      <geom class="visual" type="box" size="0.002 0.135 0.0005" pos="0.045 0 0.0085" material="line"/>
      <geom class="visual" type="box" size="0.002 0.135 0.0005" pos="-0.045 0 0.0085" material="line"/>
      <site name="cell0" pos="-0.09 -0.09 0.008" size="0.03 0.0005" type="cylinder" material="cell"/>
      <site name="cell1" pos="-0.09 0.00 0.008" size="0.03 0.0005" type="cylinder" material="cell"/>
      <site name="cell2" pos="-0.09 0.09 0.008" size="0.03 0.0005" type="cylinder" material="cell"/>
      <site name="cell3" pos="0.00 -0.09 0.008" size="0.03 0.0005" type="cylinder" material="cell"/>
      <site name="cell4" pos="0.00 0.00 0.008" size="0.03 0.0005" type="cylinder" material="cell"/>
      <site name="cell5" pos="0.00 0.09 0.008" size="0.03 0.0005" type="cylinder" material="cell"/>
      <site name="cell6" pos="0.09 -0.09 0.008" size="0.03 0.0005" type="cylinder" material="cell"/>
      <site name="cell7" pos="0.09 0.00 0.008" size="0.03 0.0005" type="cylinder" material="cell"/>
      <site name="cell8" pos="0.09 0.09 0.008" size="0.03 0.0005" type="cylinder" material="cell"/>
    </body>
    <site name="near" pos="0.35 -0.32 0" size="0.05 0.05 0.0005" type="box" material="supply"/>
    <site name="far" pos="0.6 -0.32 0" size="0.05 0.05 0.0005" type="box" material="supply"/>

    <!-- Stones: 4 cm wide, 4 cm high, 30 g; red: the robot's, blue: earlier moves. -->
    <body name="stone_near" pos="0.30 0.60 0.02">
      <freejoint name="stone_near"/>
      <geom name="stone_near" class="stone" material="stone"/>
    </body>
    <body name="stone_far" pos="0.38 0.60 0.02">
      <freejoint name="stone_far"/>
      <geom name="stone_far" class="stone" material="stone"/>
    </body>
    <body name="board_stone0" pos="0.46 0.60 0.02">
      <freejoint name="board_stone0"/>
      <geom name="board_stone0" class="stone" material="board_stone"/>
    </body>
    <body name="board_stone1" pos="0.54 0.60 0.02">
      <freejoint name="board_stone1"/>
      <geom name="board_stone1" class="stone" material="board_stone"/>
    </body>
    <body name="board_stone2" pos="0.62 0.60 0.02">
      <freejoint name="board_stone2"/>
      <geom name="board_stone2" class="stone" material="board_stone"/>
    </body>
    <body name="board_stone3" pos="0.70 0.60 0.02">
      <freejoint name="board_stone3"/>
      <geom name="board_stone3" class="stone" material="board_stone"/>
    </body>
    <body name="board_stone4" pos="0.78 0.60 0.02">
      <freejoint name="board_stone4"/>
      <geom name="board_stone4" class="stone" material="board_stone"/>
    </body>
    <body name="board_stone5" pos="0.86 0.60 0.02">
      <freejoint name="board_stone5"/>
      <geom name="board_stone5" class="stone" material="board_stone"/>
    </body>
  </worldbody>

  <keyframe>
    <key name="home"
         qpos="0.094 -0.312 -0.087 -2.348 -0.03 0.468 0.025 0.04 0.04
               0.30 0.60 0.02 1 0 0 0
               0.38 0.60 0.02 1 0 0 0
               0.46 0.60 0.02 1 0 0 0
               0.54 0.60 0.02 1 0 0 0
               0.62 0.60 0.02 1 0 0 0
               0.70 0.60 0.02 1 0 0 0
               0.78 0.60 0.02 1 0 0 0
               0.86 0.60 0.02 1 0 0 0"
         ctrl="0.094 -0.312 -0.087 -2.348 -0.03 0.468 0.025 0.04 0.04"/>
  </keyframe>
</mujoco>
