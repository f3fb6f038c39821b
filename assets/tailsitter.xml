<!-- Template of the planar tail-sitter world. tailsitter.envs.model fills in the airframe
     (mass, inertia, geometry, gravity, timestep) with mujoco.MjSpec; there is one template for
     every preset. World frame: x forward, z up. The aircraft body's frame is at its centre of
     mass; body x is the nose (thrust, wing zero-lift line). There are no actuators: thrust and
     pitch torque are userdata, applied by the tailsitter.aero plugin (tailsitter.envs.model). -->
<mujoco model="tailsitter">
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>
  <option timestep="0.005" integrator="RK4" gravity="0 0 -9.81"/>
  <!-- userdata = (thrust [N] along the nose, pitch torque [N m] nose-up): the inputs of the
       compiled aerodynamics plugin, which applies them with the aerodynamic wrench -->
  <size nuserdata="2"/>
  <visual>
    <global offwidth="1280" offheight="720" azimuth="90" elevation="-10"/>
    <quality shadowsize="4096"/>
    <map znear="0.01" zfar="5000"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.5 0.5 0.5"/>
  </visual>
  <asset>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.55 0.75 0.95" rgb2="0.95 0.97 1.0" width="256" height="256"/>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.42 0.55 0.36" rgb2="0.36 0.48 0.31" width="512" height="512" mark="edge" markrgb="0.8 0.8 0.8"/>
    <material name="ground" texture="grid" texrepeat="1 1" texuniform="true" reflectance="0.0"/>
    <material name="airframe" rgba="0.92 0.92 0.95 1" specular="0.4"/>
    <!-- wing and tail: a yellow that no arrow has (envs/viewers/flight_scene.py COLORS: drag is red, velocity blue) -->
    <material name="wing" rgba="0.95 0.78 0.12 1" specular="0.3"/>
    <material name="tail" rgba="0.88 0.70 0.10 1" specular="0.3"/>
    <material name="propeller" rgba="0.15 0.15 0.15 0.85"/>
  </asset>
  <worldbody>
    <light name="sun" directional="true" pos="0 0 50" dir="0.3 0.4 -1" castshadow="true" diffuse="0.7 0.7 0.7"/>
    <geom name="ground" type="plane" size="0 0 1" material="ground" contype="1" conaffinity="1" friction="0.8 0.005 0.0001"/>
    <body name="aircraft" pos="0 0 0">
      <joint name="x" type="slide" axis="1 0 0"/>
      <joint name="z" type="slide" axis="0 0 1"/>
      <!-- about world -y, so that positive pitch is nose-up -->
      <joint name="pitch" type="hinge" axis="0 -1 0"/>
      <inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/>
      <site name="cog" pos="0 0 0" size="0.02" rgba="1 1 0 0"/>
      <site name="propeller" pos="0.5 0 0" size="0.02" rgba="1 1 0 0"/>
      <camera name="chase" mode="trackcom" pos="0 -12 1.5" xyaxes="1 0 0 0 0.12 1"/>
      <camera name="side" mode="track" pos="0 -6 0" xyaxes="1 0 0 0 0 1"/>
    </body>
  </worldbody>
</mujoco>
