<!-- A table (top surface at z = 0, the robot base sits on it), floor, lights and camera. -->
<mujoco model="table">
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1=".25 .3 .35" rgb2=".2 .24 .28"
             width="512" height="512"/>
    <material name="floor" texture="grid" texrepeat="6 6" reflectance="0.1"/>
    <material name="wood" rgba=".62 .48 .34 1"/>
  </asset>
  <visual>
    <headlight diffuse=".5 .5 .5" ambient=".3 .3 .3" specular="0 0 0"/>
    <global offwidth="960" offheight="720"/>
  </visual>
  <worldbody>
    <light pos="0.5 -0.5 2.0" dir="0 0.3 -1" diffuse=".6 .6 .6"/>
    <geom name="floor" type="plane" size="3 3 0.1" pos="0 0 -0.75" material="floor"
          class="visual"/>
    <geom name="table" type="box" size="0.75 0.8 0.025" pos="0.45 0 -0.025" material="wood"
          class="collision"/>
    <geom class="visual" type="box" size="0.03 0.03 0.36" pos="-0.25 -0.75 -0.41" material="wood"/>
    <geom class="visual" type="box" size="0.03 0.03 0.36" pos="-0.25 0.75 -0.41" material="wood"/>
    <geom class="visual" type="box" size="0.03 0.03 0.36" pos="1.15 -0.75 -0.41" material="wood"/>
    <geom class="visual" type="box" size="0.03 0.03 0.36" pos="1.15 0.75 -0.41" material="wood"/>
    <camera name="overview" pos="1.750 -1.350 1.350" xyaxes="0.720 0.694 -0.000 -0.363 0.377 0.852"/>
  </worldbody>
</mujoco>
