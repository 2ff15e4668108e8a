<mujoco model="jaco2_scene">
  <!--
    The Jaco2 standing upright on a table (world origin = bottom plane of the arm's base = table top,
    z = 0), the floor 0.75 m below, lights and a camera on the tabletop workspace (x 0.3-0.7 m,
    y -0.3-0.3 m in front of the arm).
  -->
  <include file="jaco2.xml"/>

  <option timestep="0.002" integrator="implicitfast"/>

  <statistic center="0.35 0 0.2" extent="1.0"/>

  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <rgba haze="0.15 0.25 0.35 1"/>
    <global azimuth="150" elevation="-25"/>
  </visual>

  <asset>
    <texture type="skybox" builtin="gradient" rgb1="0.3 0.5 0.7" rgb2="0 0 0" width="512"
      height="3072"/>
    <texture type="2d" name="groundplane" builtin="checker" mark="edge" rgb1="0.2 0.3 0.4"
      rgb2="0.1 0.2 0.3" markrgb="0.8 0.8 0.8" width="300" height="300"/>
    <material name="groundplane" texture="groundplane" texuniform="true" texrepeat="5 5"
      reflectance="0.2"/>
    <material name="tabletop" rgba="0.72 0.6 0.45 1"/>
    <material name="table_leg" rgba="0.35 0.3 0.25 1"/>
  </asset>

  <worldbody>
    <light pos="0.4 0 2.0" dir="0 0 -1" directional="true"/>
    <light pos="1.2 -1.0 1.5" dir="-0.6 0.5 -0.6" diffuse="0.3 0.3 0.3"/>
    <geom name="floor" type="plane" pos="0 0 -0.75" size="0 0 0.05" material="groundplane"/>
    <body name="table">
      <geom name="table_top" type="box" pos="0.325 0 -0.02" size="0.675 0.6 0.02"
        material="tabletop"/>
      <geom name="table_leg_1" type="box" pos="-0.3 -0.55 -0.385" size="0.025 0.025 0.365"
        material="table_leg"/>
      <geom name="table_leg_2" type="box" pos="-0.3 0.55 -0.385" size="0.025 0.025 0.365"
        material="table_leg"/>
      <geom name="table_leg_3" type="box" pos="0.95 -0.55 -0.385" size="0.025 0.025 0.365"
        material="table_leg"/>
      <geom name="table_leg_4" type="box" pos="0.95 0.55 -0.385" size="0.025 0.025 0.365"
        material="table_leg"/>
    </body>
    <!-- Looks from the front-right at (0.35, 0, 0.25): the arm and the whole workspace. -->
    <camera name="workspace" pos="1.3 -0.85 0.85" xyaxes="0.664 0.747 0 -0.311 0.276 0.91"
      fovy="50"/>
  </worldbody>
</mujoco>
