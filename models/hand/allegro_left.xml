<!--
  Wonik Allegro hand V4, LEFT, for handsync: kinematics, collision primitives and torque motors.

  Source of the numbers: ../shared/reference/allegro-left-hand.md, which takes them from the
  MuJoCo Menagerie description `wonik_allegro/left_hand.xml` (BSD-licensed). The meshes are not
  available, so the collision primitives listed there are the only geometry. Masses come from
  geom density 800 kg/m^3 (the reference's figure), not from the vendor's 1.08 kg.
  Joint damping 0.1 N·m·s/rad (reference), armature 1e-4 kg·m² (our choice: "small"), torque
  motors with ctrlrange ±0.7 N·m (vendor torque limit) instead of the Menagerie's position servos.

  Conventions that handsync-hand relies on (services/hand/src/mjcf.rs):
  - angles in radians (compiler angle="radian");
  - the worldbody holds only the `palm` body (the sim wraps it in its wrist/mount);
  - each finger `f` in {ff, mf, rf, th} has joints fj0..fj3 and a body `f_tip` at the distal
    body's origin carrying a site `f_tip` (the fingertip frame, the point the controller
    drives): on the tip capsule's axis at the centre of its distal hemisphere (0.019 + 0.01 m
    for ff/mf/rf, 0.035 + 0.008 m for th), so that every contact on the fingertip lies within
    the capsule radius (0.012 m) of it. (The Menagerie puts this site at the distal body's
    origin, the last joint's axis: a point the last joint does not move, 29-43 mm short of
    the fingertip.)
  - motors are named after their joint with an `a` (ffa0 ...) in the order ff, mf, rf, th.
-->
<mujoco model="allegro_left">
  <compiler angle="radian" autolimits="true"/>

  <default>
    <default class="allegro">
      <joint type="hinge" damping="0.1" armature="0.0001" limited="true"/>
      <geom density="800" condim="4" friction="1 0.01 0.0005" rgba="0.2 0.2 0.2 1"/>
      <site size="0.002" rgba="1 0 0 1"/>
      <motor ctrllimited="true" ctrlrange="-0.7 0.7"/>
      <default class="tip">
        <geom condim="6" friction="1.2 0.02 0.001" rgba="0.9 0.9 0.9 1" solref="0.01 1"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="palm" childclass="allegro" pos="0 0 0" quat="0 1 0 1">
      <geom name="palm" type="box" size="0.0204 0.0565 0.0475" pos="-0.0093 0 -0.0475"/>

      <!-- first (index) finger -->
      <body name="ff_base" pos="0 -0.0435 -0.001542" quat="0.999048 0.0436194 0 0">
        <joint name="ffj0" axis="0 0 1" range="-0.47 0.47"/>
        <geom name="ff_base" type="box" size="0.0098 0.01375 0.0082" pos="0 0 0.0082"/>
        <body name="ff_proximal" pos="0 0 0.0164" quat="1 0 0 0">
          <joint name="ffj1" axis="0 1 0" range="-0.196 1.61"/>
          <geom name="ff_proximal" type="box" size="0.0098 0.01375 0.027" pos="0 0 0.027"/>
          <body name="ff_medial" pos="0 0 0.054" quat="1 0 0 0">
            <joint name="ffj2" axis="0 1 0" range="-0.174 1.709"/>
            <geom name="ff_medial" type="box" size="0.0098 0.01375 0.0192" pos="0 0 0.0192"/>
            <body name="ff_distal" pos="0 0 0.0384" quat="1 0 0 0">
              <joint name="ffj3" axis="0 1 0" range="-0.227 1.618"/>
              <geom name="ff_distal" type="box" size="0.0098 0.01375 0.008" pos="0 0 0.008"/>
              <body name="ff_tip" pos="0 0 0" quat="1 0 0 0">
                <geom name="ff_tip" class="tip" type="capsule" size="0.012 0.01" pos="0 0 0.019"/>
                <site name="ff_tip" pos="0 0 0.029"/>
              </body>
            </body>
          </body>
        </body>
      </body>

      <!-- middle finger -->
      <body name="mf_base" pos="0 0 0.0007" quat="1 0 0 0">
        <joint name="mfj0" axis="0 0 1" range="-0.47 0.47"/>
        <geom name="mf_base" type="box" size="0.0098 0.01375 0.0082" pos="0 0 0.0082"/>
        <body name="mf_proximal" pos="0 0 0.0164" quat="1 0 0 0">
          <joint name="mfj1" axis="0 1 0" range="-0.196 1.61"/>
          <geom name="mf_proximal" type="box" size="0.0098 0.01375 0.027" pos="0 0 0.027"/>
          <body name="mf_medial" pos="0 0 0.054" quat="1 0 0 0">
            <joint name="mfj2" axis="0 1 0" range="-0.174 1.709"/>
            <geom name="mf_medial" type="box" size="0.0098 0.01375 0.0192" pos="0 0 0.0192"/>
            <body name="mf_distal" pos="0 0 0.0384" quat="1 0 0 0">
              <joint name="mfj3" axis="0 1 0" range="-0.227 1.618"/>
              <geom name="mf_distal" type="box" size="0.0098 0.01375 0.008" pos="0 0 0.008"/>
              <body name="mf_tip" pos="0 0 0" quat="1 0 0 0">
                <geom name="mf_tip" class="tip" type="capsule" size="0.012 0.01" pos="0 0 0.019"/>
                <site name="mf_tip" pos="0 0 0.029"/>
              </body>
            </body>
          </body>
        </body>
      </body>

      <!-- ring finger -->
      <body name="rf_base" pos="0 0.0435 -0.001542" quat="0.999048 -0.0436194 0 0">
        <joint name="rfj0" axis="0 0 1" range="-0.47 0.47"/>
        <geom name="rf_base" type="box" size="0.0098 0.01375 0.0082" pos="0 0 0.0082"/>
        <body name="rf_proximal" pos="0 0 0.0164" quat="1 0 0 0">
          <joint name="rfj1" axis="0 1 0" range="-0.196 1.61"/>
          <geom name="rf_proximal" type="box" size="0.0098 0.01375 0.027" pos="0 0 0.027"/>
          <body name="rf_medial" pos="0 0 0.054" quat="1 0 0 0">
            <joint name="rfj2" axis="0 1 0" range="-0.174 1.709"/>
            <geom name="rf_medial" type="box" size="0.0098 0.01375 0.0192" pos="0 0 0.0192"/>
            <body name="rf_distal" pos="0 0 0.0384" quat="1 0 0 0">
              <joint name="rfj3" axis="0 1 0" range="-0.227 1.618"/>
              <geom name="rf_distal" type="box" size="0.0098 0.01375 0.008" pos="0 0 0.008"/>
              <body name="rf_tip" pos="0 0 0" quat="1 0 0 0">
                <geom name="rf_tip" class="tip" type="capsule" size="0.012 0.01" pos="0 0 0.019"/>
                <site name="rf_tip" pos="0 0 0.029"/>
              </body>
            </body>
          </body>
        </body>
      </body>

      <!-- thumb -->
      <body name="th_base" pos="-0.0182 -0.019333 -0.045987" quat="0.477714 0.521334 -0.521334 0.477714">
        <joint name="thj0" axis="1 0 0" range="0.263 1.396"/>
        <geom name="th_base" type="box" size="0.0179 0.017 0.02275" pos="-0.0179 0.009 0.0145"/>
        <body name="th_proximal" pos="-0.027 -0.005 0.0399" quat="1 0 0 0">
          <joint name="thj1" axis="0 0 -1" range="-0.105 1.163"/>
          <geom name="th_proximal" type="box" size="0.0098 0.01375 0.00885" pos="0 0 0.00885"/>
          <body name="th_medial" pos="0 0 0.0177" quat="1 0 0 0">
            <joint name="thj2" axis="0 1 0" range="-0.189 1.644"/>
            <geom name="th_medial" type="box" size="0.0098 0.01375 0.0257" pos="0 0 0.0257"/>
            <body name="th_distal" pos="0 0 0.0514" quat="1 0 0 0">
              <joint name="thj3" axis="0 1 0" range="-0.162 1.719"/>
              <geom name="th_distal" type="box" size="0.0098 0.01375 0.0157" pos="0 0 0.0157"/>
              <body name="th_tip" pos="0 0 0" quat="1 0 0 0">
                <geom name="th_tip" class="tip" type="capsule" size="0.012 0.008" pos="0 0 0.035"/>
                <site name="th_tip" pos="0 0 0.043"/>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <contact>
    <exclude body1="palm" body2="ff_base"/>
    <exclude body1="palm" body2="mf_base"/>
    <exclude body1="palm" body2="rf_base"/>
    <exclude body1="palm" body2="th_base"/>
    <exclude body1="palm" body2="th_proximal"/>
  </contact>

  <actuator>
    <motor name="ffa0" class="allegro" joint="ffj0" ctrlrange="-0.7 0.7"/>
    <motor name="ffa1" class="allegro" joint="ffj1" ctrlrange="-0.7 0.7"/>
    <motor name="ffa2" class="allegro" joint="ffj2" ctrlrange="-0.7 0.7"/>
    <motor name="ffa3" class="allegro" joint="ffj3" ctrlrange="-0.7 0.7"/>
    <motor name="mfa0" class="allegro" joint="mfj0" ctrlrange="-0.7 0.7"/>
    <motor name="mfa1" class="allegro" joint="mfj1" ctrlrange="-0.7 0.7"/>
    <motor name="mfa2" class="allegro" joint="mfj2" ctrlrange="-0.7 0.7"/>
    <motor name="mfa3" class="allegro" joint="mfj3" ctrlrange="-0.7 0.7"/>
    <motor name="rfa0" class="allegro" joint="rfj0" ctrlrange="-0.7 0.7"/>
    <motor name="rfa1" class="allegro" joint="rfj1" ctrlrange="-0.7 0.7"/>
    <motor name="rfa2" class="allegro" joint="rfj2" ctrlrange="-0.7 0.7"/>
    <motor name="rfa3" class="allegro" joint="rfj3" ctrlrange="-0.7 0.7"/>
    <motor name="tha0" class="allegro" joint="thj0" ctrlrange="-0.7 0.7"/>
    <motor name="tha1" class="allegro" joint="thj1" ctrlrange="-0.7 0.7"/>
    <motor name="tha2" class="allegro" joint="thj2" ctrlrange="-0.7 0.7"/>
    <motor name="tha3" class="allegro" joint="thj3" ctrlrange="-0.7 0.7"/>
  </actuator>
</mujoco>
