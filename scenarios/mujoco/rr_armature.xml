<!-- robots/rr.yaml with motor armature (reflected rotor inertia) 0.5 kg m^2 on both joints, which the controller's model lacks; MuJoCo's default integrator (semi-implicit Euler) -->
<mujoco model="rr_armature">
  <compiler angle="radian"/>
  <option timestep="0.001" gravity="0 -9.81 0" integrator="Euler"/>
  <default>
    <joint armature="0.5"/>
  </default>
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
