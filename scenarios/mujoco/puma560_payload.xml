<!-- robots/puma560.yaml carrying a 2 kg point mass at the wrist centre (frame 6's origin), with the reflected rotor inertia of the three large motors as armature (Armstrong, Khatib & Burdick 1986: 1.14, 4.71, 0.83 kg m^2 on joints 1-3), neither of which the controller's model has; MuJoCo's default integrator (semi-implicit Euler) -->
<mujoco model="puma560_payload">
  <compiler angle="radian"/>

  <option timestep="0.001"/>

  <worldbody>
    <body name="link1">
      <inertial pos="0 0 0" quat="0.5 0.5 -0.5 0.5" mass="1" diaginertia="0.35 0.2 0.2"/>
      <joint name="joint1" armature="1.14"/>
      <body name="link2" pos="0 0.2435 0" quat="0.707107 -0.707107 0 0">
        <inertial pos="0.068 0.006 -0.016" quat="0 0.707107 0 0.707107" mass="17.4" diaginertia="0.539 0.524 0.13"/>
        <joint name="joint2" armature="4.71"/>
        <body name="link3" pos="0.4318 0 -0.0934">
          <inertial pos="0 -0.07 0.014" quat="0.707107 0.707107 0 0" mass="4.8" diaginertia="0.066 0.066 0.0125"/>
          <joint name="joint3" armature="0.83"/>
          <body name="link4" pos="-0.0203 -0.4331 0" quat="0.707107 0.707107 0 0">
            <inertial pos="0 0 -0.019" mass="0.82" diaginertia="0.0018 0.0018 0.0013"/>
            <joint name="joint4"/>
            <body name="link5" quat="0.707107 -0.707107 0 0">
              <inertial pos="0 0 0" quat="0.5 0.5 -0.5 0.5" mass="0.34" diaginertia="0.0004 0.0003 0.0003"/>
              <joint name="joint5"/>
              <body name="link6" quat="0.707107 0.707107 0 0">
                <inertial pos="0 0 0.032" mass="0.09" diaginertia="0.00015 0.00015 4e-05"/>
                <joint name="joint6"/>
                <body name="payload">
                  <inertial pos="0 0 0" mass="2" diaginertia="1e-09 1e-09 1e-09"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
