<!-- robots/puma560.yaml (modified DH, Armstrong, Khatib & Burdick 1986) as MuJoCo sees it: each link a body at Rx(alpha) Tx(a) Rz(theta) Tz(d) of the previous, turning about its z, its centre of mass and inertia the table's; RK4 at dt = 1 ms, no armature, damping, friction, limits or contacts: the model rrarm's plant integrates -->
<mujoco model="puma560">
  <compiler angle="radian"/>

  <option timestep="0.001" integrator="RK4"/>

  <worldbody>
    <body name="link1">
      <inertial pos="0 0 0" quat="0.5 0.5 -0.5 0.5" mass="1" diaginertia="0.35 0.2 0.2"/>
      <joint name="joint1"/>
      <body name="link2" pos="0 0.2435 0" quat="0.707107 -0.707107 0 0">
        <inertial pos="0.068 0.006 -0.016" quat="0 0.707107 0 0.707107" mass="17.4" diaginertia="0.539 0.524 0.13"/>
        <joint name="joint2"/>
        <body name="link3" pos="0.4318 0 -0.0934">
          <inertial pos="0 -0.07 0.014" quat="0.707107 0.707107 0 0" mass="4.8" diaginertia="0.066 0.066 0.0125"/>
          <joint name="joint3"/>
          <body name="link4" pos="-0.0203 -0.4331 0" quat="0.707107 0.707107 0 0">
            <inertial pos="0 0 -0.019" mass="0.82" diaginertia="0.0018 0.0018 0.0013"/>
            <joint name="joint4"/>
            <body name="link5" quat="0.707107 -0.707107 0 0">
              <inertial pos="0 0 0" quat="0.5 0.5 -0.5 0.5" mass="0.34" diaginertia="0.0004 0.0003 0.0003"/>
              <joint name="joint5"/>
              <body name="link6" quat="0.707107 0.707107 0 0">
                <inertial pos="0 0 0.032" mass="0.09" diaginertia="0.00015 0.00015 4e-05"/>
                <joint name="joint6"/>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
