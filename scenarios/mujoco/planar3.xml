<!-- robots/planar3.yaml as MuJoCo sees it: the same rods, gravity -y, joint axes z, RK4 at dt = 1 ms, nothing rrarm's model lacks -->
<mujoco model="planar3">
  <compiler angle="radian"/>
  <option timestep="0.001" gravity="0 -9.81 0" integrator="RK4"/>
  <worldbody>
    <body name="link1" pos="0 0 0">
      <joint name="joint1" type="hinge" axis="0 0 1"/>
      <inertial pos="0.5 0 0" mass="10" diaginertia="1e-09 0.83333333333333337 0.83333333333333337"/>
      <body name="link2" pos="1 0 0">
        <joint name="joint2" type="hinge" axis="0 0 1"/>
        <inertial pos="0.40000000000000002 0 0" mass="5" diaginertia="1e-09 0.26666666666666666 0.26666666666666666"/>
        <body name="link3" pos="0.80000000000000004 0 0">
          <joint name="joint3" type="hinge" axis="0 0 1"/>
          <inertial pos="0.25 0 0" mass="2.5" diaginertia="1e-09 0.052083333333333336 0.052083333333333336"/>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
