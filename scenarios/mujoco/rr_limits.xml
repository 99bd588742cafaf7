<!-- robots/rr.yaml with a joint limit on the elbow: q2 in [-0.3, 0.3] rad (MuJoCo's limit constraint) -->
<mujoco model="rr_limits">
  <compiler angle="radian"/>
  <option timestep="0.001" gravity="0 -9.81 0" integrator="Euler"/>
  <worldbody>
    <body name="link1" pos="0 0 0">
      <joint name="joint1" type="hinge" axis="0 0 1"/>
      <inertial pos="0.5 0 0" mass="10" diaginertia="1e-09 0.83333333333333337 0.83333333333333337"/>
      <body name="link2" pos="1 0 0">
        <joint name="joint2" type="hinge" axis="0 0 1" limited="true" range="-0.3 0.3"/>
        <inertial pos="0.25 0 0" mass="2.5" diaginertia="1e-09 0.052083333333333336 0.052083333333333336"/>
      </body>
    </body>
  </worldbody>
</mujoco>
