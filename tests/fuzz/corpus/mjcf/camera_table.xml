<!-- An RGB-D camera over a table with objects of known geometry and projection markers.
     Used by scenarios/camera_table.yaml to score depth and projection accuracy.
     World frame: z up, table top at z = 0.75 m. -->
<mujoco model="camera_table">
  <compiler angle="degree"/>
  <option timestep="0.002" gravity="0 0 -9.81"/>
  <visual>
    <global offwidth="640" offheight="480"/>
    <quality shadowsize="1024" offsamples="0"/>
    <headlight ambient="0.25 0.25 0.25" diffuse="0.35 0.35 0.35" specular="0.05 0.05 0.05"/>
  </visual>
  <asset>
    <texture name="floor" type="2d" builtin="checker" rgb1="0.32 0.33 0.35" rgb2="0.26 0.27 0.29" width="256" height="256"/>
    <material name="floor" texture="floor" texrepeat="6 6"/>
    <texture name="wood" type="2d" builtin="flat" rgb1="0.62 0.48 0.33" width="64" height="64" random="0.08" mark="random" markrgb="0.55 0.42 0.29"/>
    <material name="table" texture="wood" texrepeat="4 4" specular="0.1"/>
  </asset>
  <worldbody>
    <light name="key" pos="0.6 -0.6 2.6" dir="-0.25 0.25 -1" diffuse="0.55 0.55 0.55" castshadow="true"/>
    <light name="fill" pos="-0.8 0.5 2.4" dir="0.3 -0.2 -1" diffuse="0.25 0.25 0.25" castshadow="false"/>
    <geom name="floor" type="plane" size="4 4 0.1" material="floor"/>

    <!-- Table: a box whose top face (z = 0.75) is the depth reference plane. -->
    <geom name="table_top" type="box" pos="0 0 0.73" size="0.6 0.4 0.02" material="table"/>
    <geom name="leg_1" type="box" pos=" 0.55  0.35 0.355" size="0.025 0.025 0.355" rgba="0.3 0.25 0.2 1"/>
    <geom name="leg_2" type="box" pos="-0.55  0.35 0.355" size="0.025 0.025 0.355" rgba="0.3 0.25 0.2 1"/>
    <geom name="leg_3" type="box" pos=" 0.55 -0.35 0.355" size="0.025 0.025 0.355" rgba="0.3 0.25 0.2 1"/>
    <geom name="leg_4" type="box" pos="-0.55 -0.35 0.355" size="0.025 0.025 0.355" rgba="0.3 0.25 0.2 1"/>

    <!-- Objects of known geometry resting on the table. -->
    <body name="block" pos="0.18 0.08 0.81">
      <freejoint/>
      <geom name="block" type="box" size="0.06 0.045 0.06" rgba="0.80 0.18 0.15 1" mass="0.3"/>
    </body>
    <body name="can" pos="-0.16 0.12 0.81">
      <freejoint/>
      <geom name="can" type="cylinder" size="0.033 0.06" rgba="0.15 0.35 0.80 1" mass="0.2"/>
    </body>
    <body name="ball" pos="-0.05 -0.14 0.8">
      <freejoint/>
      <geom name="ball" type="sphere" size="0.05" rgba="0.20 0.70 0.25 1" mass="0.1"/>
    </body>

    <!-- Projection markers: small static spheres at known points spread over the image. -->
    <geom name="marker_0" type="sphere" size="0.012" pos=" 0.42  0.26 0.80" rgba="1 0.9 0.1 1" contype="0" conaffinity="0"/>
    <geom name="marker_1" type="sphere" size="0.012" pos="-0.42  0.26 0.80" rgba="1 0.9 0.1 1" contype="0" conaffinity="0"/>
    <geom name="marker_2" type="sphere" size="0.012" pos=" 0.42 -0.28 0.80" rgba="1 0.9 0.1 1" contype="0" conaffinity="0"/>
    <geom name="marker_3" type="sphere" size="0.012" pos="-0.42 -0.28 0.80" rgba="1 0.9 0.1 1" contype="0" conaffinity="0"/>
    <geom name="marker_4" type="sphere" size="0.012" pos=" 0.00  0.02 1.05" rgba="1 0.9 0.1 1" contype="0" conaffinity="0"/>
    <geom name="marker_5" type="sphere" size="0.012" pos="-0.25  0.05 0.95" rgba="1 0.9 0.1 1" contype="0" conaffinity="0"/>

    <!-- The RGB-D camera, 1.1 m from the table centre, tilted about 24 degrees. MuJoCo camera axes:
         x right, y up in the image, looking along -z. Intrinsics come from the scenario. -->
    <camera name="xtion" pos="0 -0.45 1.75" xyaxes="1 0 0 0 1 0.45" fovy="45"/>
  </worldbody>
</mujoco>
