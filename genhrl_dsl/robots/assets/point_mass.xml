<!--
  A planar point mass: the tiny robot for fast CPU tests and demos of genhrl-dsl.

  It mirrors the G1's control contract so that the same environment code drives both: position
  actuators whose targets are "keyframe pose + action_scale * action", a 0.004 s physics step
  (a 0.02 s control step is 5 physics steps), a keyframe "home", a floor plane named "floor".
  kp = 16 N/m and joint damping 8 N s/m make the 1 kg mass critically damped (omega = 4 rad/s):
  it gets within 5% of a target in 1.2 s and 0.3% in 2 s, and on the largest step the ctrlrange
  allows (corner to corner, 4 m per axis) it peaks at 4 * sqrt(2) * 4 / e = 8.3 m/s (measured
  8.30), under the binding's max_body_speed of 8.5 m/s.
  The joint limits (+-2.5 m) sit outside the ctrlrange (+-2 m), so position targets never hit
  them; they give the checker honest bounds on where the mass can be.
  Without a vertical joint the floor contact carries no load; condim 1 (frictionless) keeps it
  from fighting the actuators, while the geom still collides with objects a scene adds.
  MJX-friendly: slide joints, a sphere, a plane, position actuators; no meshes. The solver
  iteration caps are the G1's (g1_mjx.xml): under vmap MJX's solver loops run until the slowest
  env converges, so a mass pressing on a goal marker would otherwise cost every env 100 iterations.
-->
<mujoco model="point_mass">
  <option timestep="0.004" iterations="5" ls_iterations="8"/>

  <worldbody>
    <geom name="floor" type="plane" size="0 0 0.05" contype="1" conaffinity="1" condim="1"
      rgba="0.3 0.4 0.5 1"/>
    <body name="mass" pos="0 0 0.1">
      <joint name="slide_x" type="slide" axis="1 0 0" range="-2.5 2.5" damping="8"/>
      <joint name="slide_y" type="slide" axis="0 1 0" range="-2.5 2.5" damping="8"/>
      <geom name="mass_collision" type="sphere" size="0.1" mass="1" contype="1" conaffinity="1"
        condim="1" rgba="0.9 0.4 0.1 1"/>
      <site name="center" size="0.01"/>
    </body>
  </worldbody>

  <actuator>
    <position name="slide_x" joint="slide_x" kp="16" ctrlrange="-2 2"/>
    <position name="slide_y" joint="slide_y" kp="16" ctrlrange="-2 2"/>
  </actuator>

  <keyframe>
    <key name="home" qpos="0 0" ctrl="0 0"/>
  </keyframe>
</mujoco>
