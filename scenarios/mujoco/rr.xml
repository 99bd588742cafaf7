<!-- robots/rr.yaml as MuJoCo sees it: the same rods (centre of mass L/2, I = m L^2/12 about z), gravity -y, joint axes z, RK4 at dt = 1 ms, no armature, damping, friction, limits or contacts: the model rrarm's plant integrates -->
<mujoco model="rr">
  <compiler angle="radian"/>
  <option timestep="0.001" gravity="0 -9.81 0" integrator="RK4"/>
  <worldbody>
    <body name="link1" pos="0 0 0">
      <joint name="joint1" type="hinge" axis="0 0 1"/>
      <inertial pos="0.5 0 0" mass="10" diaginertia="1e-09 0.83333333333333337 0.83333333333333337"/>
      <body name="link2" pos="1 0 0">
        <joint name="joint2" type="hinge" axis="0 0 1"/>
        <inertial pos="0.25 0 0" mass="2.5" diaginertia="1e-09 0.052083333333333336 0.052083333333333336"/>
      </body>
    </body>
  </worldbody>
</mujoco>
