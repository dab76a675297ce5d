<!--
  dmp_lwppr humanoid tennis scene (MJCF, MuJoCo >= 3.1). Written for this project; MIT
  licence, like the rest of dmp_lwppr. No meshes, no external assets.

  A 1.75 m, 70 kg adult with a welded pelvis and 32 hinge joints:
    torso (3), neck (3), right arm (7), left arm (7), legs (6 each),
  a 300 g racket rigidly held in the right hand, a 57 g tennis ball (free body) and a court.

  Frames: world z up, the player faces +x (the net), its right side is -y; the incoming
  ball travels towards -x. Every joint angle is 0 in the anatomical standing posture (arms
  hanging, thumbs forward, palms facing the thighs). Joint sign conventions (positive =):
    *_flex: flexion (trunk/neck forward, shoulder/hip forward, wrist towards the palm,
            ankle dorsiflexion = toes up); *_knee, *_elbow: flexion;
    torso_bend / neck_bend: lean to the player's right; torso_rot / neck_rot: turn to the
            player's left (counter-clockwise seen from above);
    *_shoulder_abd / *_hip_abd: abduction (away from the midline);
    *_shoulder_rot / *_hip_rot: internal rotation; *_forearm_rot: pronation;
    *_wrist_dev: radial deviation (towards the thumb); *_ankle_inv: inversion.
  Ranges are human active ranges of motion (degrees). Segment lengths and masses follow
  Winter's anthropometric table (segment length / stature, segment mass / body mass):
    head+neck 8.1 %, thorax 21.6 %, abdomen 13.9 %, pelvis 14.2 %, upper arm 2.8 %,
    forearm 1.6 %, hand 0.6 %, thigh 10.0 %, shank 4.65 %, foot 1.45 %.
  Inertias are computed from the geoms (each geom carries its segment's mass).

  Actuators: one torque motor per joint, gear 1, so ctrl is the joint torque in N m;
  ctrlrange is a peak human joint torque. The trunk (flexion 250, bend 250, rotation 180)
  and the racket arm's shoulder (flexion 150, abduction 140) and wrist flexion (35) are an
  athlete's: a 21 m/s forehand needs them (the trunk stands in for the pelvis rotation of a
  player, the pelvis being welded); the left arm keeps 110 / 100 / 25.

  Collisions: body geoms never collide (contype = conaffinity = 0). The ball (contype 2,
  conaffinity 1) collides with the court, the net spans and the racket strings (contype
  1, conaffinity 2) only; lines, posts and the ball machine are drawn only.
  The court, the net and the string bed have priority 1, so their solref / solimp / friction set
  the ball contact: solref < 0 means (-stiffness, -damping) of a spring-damper in
  acceleration units. Court: stiffness 1.5e5, damping ratio 0.093 (e = 0.75 for an ideal
  spring-damper); measured by a drop from 2.54 m (tests/test_sim.py): e = 0.753, bounce
  to 1.45 m (ITF: a ball dropped from 254 cm bounces to 135-147 cm, e = 0.73-0.76).
  Strings: stiffness 5e5, damping ratio 0.071 (e = 0.8 against a rigid wall); measured
  against the racket held by the arm (arm velocities zeroed each step), normal impacts at
  5-30 m/s: e = 0.60-0.62, the arm taking part of the impulse.
-->
<mujoco model="dmp_lwppr_humanoid_tennis">
  <compiler angle="degree" autolimits="true" inertiafromgeom="auto"/>
  <option timestep="0.001" integrator="implicitfast" gravity="0 0 -9.81"/>
  <size memory="4M"/>

  <visual>
    <global offwidth="1280" offheight="960" azimuth="-60" elevation="-15"/>
    <quality shadowsize="2048"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.6 0.6 0.6" specular="0.1 0.1 0.1"/>
  </visual>

  <asset>
    <material name="court" rgba="0.22 0.45 0.30 1" reflectance="0.02"/>
    <material name="court_surface" rgba="0.17 0.33 0.58 1"/>
    <material name="court_line" rgba="0.96 0.96 0.96 1"/>
    <material name="net" rgba="0.08 0.08 0.08 0.55"/>
    <material name="net_band" rgba="0.97 0.97 0.97 1"/>
    <material name="machine" rgba="0.75 0.15 0.12 1"/>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.55 0.7 0.9" rgb2="0.95 0.95 1.0"
             width="256" height="256"/>
    <material name="skin" rgba="0.85 0.68 0.56 1"/>
    <material name="shirt" rgba="0.20 0.35 0.70 1"/>
    <material name="shorts" rgba="0.15 0.15 0.20 1"/>
    <material name="shoe" rgba="0.95 0.95 0.95 1"/>
    <material name="racket_frame" rgba="0.10 0.10 0.12 1"/>
    <material name="strings" rgba="0.95 0.95 0.85 0.45"/>
    <material name="ball" rgba="0.80 0.95 0.10 1"/>
  </asset>

  <default>
    <joint type="hinge" limited="true" armature="0.02" damping="1.0"/>
    <geom contype="0" conaffinity="0" condim="3" material="skin"/>
    <motor gear="1" ctrllimited="true"/>
    <default class="trunk">
      <joint armature="0.05" damping="5.0"/>
    </default>
    <default class="neck">
      <joint armature="0.01" damping="1.0"/>
    </default>
    <default class="shoulder">
      <joint armature="0.02" damping="1.0"/>
    </default>
    <default class="elbow">
      <joint armature="0.01" damping="0.8"/>
    </default>
    <default class="wrist">
      <joint armature="0.005" damping="0.2"/>
    </default>
    <default class="leg">
      <joint armature="0.05" damping="3.0"/>
    </default>
    <default class="ankle">
      <joint armature="0.02" damping="1.0"/>
    </default>
    <!-- court furniture: drawn only (lines, surface, posts, machine), except the net -->
    <default class="court_line">
      <geom type="box" material="court_line"/>
    </default>
    <default class="net">
      <geom type="box" rgba="0 0 0 0" group="3" contype="1" conaffinity="2" priority="1"
            friction="0.3 0.005 0.0001" solref="-200000 -900" solimp="0.99 0.99 0.001"/>
    </default>
    <default class="net_mesh">
      <geom type="box" material="net"/>
    </default>
    <default class="net_band">
      <geom type="box" material="net_band"/>
    </default>
    <default class="racket_frame">
      <geom type="capsule" size="0.009" mass="0.009" material="racket_frame"/>
    </default>
  </default>

  <worldbody>
    <light name="sun" pos="2 -2 5" dir="-0.4 0.4 -1" directional="true" castshadow="true"
           diffuse="0.7 0.7 0.7"/>
    <!-- ITF court (lines measured to their outer edges): the player's baseline at x = 1,
         the net at x = 12.885, the far baseline at x = 24.77; singles sidelines at
         y = +-4.115, doubles at +-5.485; service lines 6.40 m from the net. -->
    <geom name="court" type="plane" pos="12.885 0 0" size="20 12 0.1" material="court"
          contype="1" conaffinity="2" priority="1" friction="0.6 0.005 0.0001"
          solref="-150000 -72" solimp="0.99 0.99 0.001"/>
    <geom name="court_surface" type="box" pos="12.885 0 0.0005" size="11.885 5.485 0.0005"
          material="court_surface"/>
    <geom name="line_baseline_near" class="court_line" pos="1.0500 0.0000 0.002" size="0.0500 5.4850 0.001"/>
    <geom name="line_baseline_far" class="court_line" pos="24.7200 0.0000 0.002" size="0.0500 5.4850 0.001"/>
    <geom name="line_doubles_left" class="court_line" pos="12.8850 5.4600 0.002" size="11.8850 0.0250 0.001"/>
    <geom name="line_singles_left" class="court_line" pos="12.8850 4.0900 0.002" size="11.8850 0.0250 0.001"/>
    <geom name="line_doubles_right" class="court_line" pos="12.8850 -5.4600 0.002" size="11.8850 0.0250 0.001"/>
    <geom name="line_singles_right" class="court_line" pos="12.8850 -4.0900 0.002" size="11.8850 0.0250 0.001"/>
    <geom name="line_service_near" class="court_line" pos="6.5100 0.0000 0.002" size="0.0250 4.1150 0.001"/>
    <geom name="line_service_far" class="court_line" pos="19.2600 0.0000 0.002" size="0.0250 4.1150 0.001"/>
    <geom name="line_centre_service" class="court_line" pos="12.8850 0.0000 0.002" size="6.4000 0.0250 0.001"/>
    <geom name="line_centre_mark_near" class="court_line" pos="1.1500 0.0000 0.002" size="0.0500 0.0250 0.001"/>
    <geom name="line_centre_mark_far" class="court_line" pos="24.6200 0.0000 0.002" size="0.0500 0.0250 0.001"/>
    <!-- the net: 0.914 m at the centre, 1.07 m at the posts (0.914 m outside the doubles
         sidelines), cord height h(y) = 1.07 - 0.156 (1 - (y / 6.399)^2), built of 8 spans
         of the mean height of the cord over them. Each span is drawn thin (net_mesh_i,
         net_band_i) and collides as an invisible 0.2 m thick, critically damped box
         (net_i), thick enough that a 35 m/s ball stops before its mid-plane. -->
    <geom name="net_0" class="net" pos="12.885 -5.5991 0.5171" size="0.1 0.7999 0.5171"/>
    <geom name="net_mesh_0" class="net_mesh" pos="12.885 -5.5991 0.5171" size="0.004 0.7999 0.5171"/>
    <geom name="net_band_0" class="net_band" pos="12.885 -5.5991 1.0093" size="0.006 0.7999 0.025"/>
    <geom name="net_1" class="net" pos="12.885 -3.9994 0.4879" size="0.1 0.7999 0.4879"/>
    <geom name="net_mesh_1" class="net_mesh" pos="12.885 -3.9994 0.4879" size="0.004 0.7999 0.4879"/>
    <geom name="net_band_1" class="net_band" pos="12.885 -3.9994 0.9508" size="0.006 0.7999 0.025"/>
    <geom name="net_2" class="net" pos="12.885 -2.3996 0.4684" size="0.1 0.7999 0.4684"/>
    <geom name="net_mesh_2" class="net_mesh" pos="12.885 -2.3996 0.4684" size="0.004 0.7999 0.4684"/>
    <geom name="net_band_2" class="net_band" pos="12.885 -2.3996 0.9118" size="0.006 0.7999 0.025"/>
    <geom name="net_3" class="net" pos="12.885 -0.7999 0.4586" size="0.1 0.7999 0.4586"/>
    <geom name="net_mesh_3" class="net_mesh" pos="12.885 -0.7999 0.4586" size="0.004 0.7999 0.4586"/>
    <geom name="net_band_3" class="net_band" pos="12.885 -0.7999 0.8923" size="0.006 0.7999 0.025"/>
    <geom name="net_4" class="net" pos="12.885 0.7999 0.4586" size="0.1 0.7999 0.4586"/>
    <geom name="net_mesh_4" class="net_mesh" pos="12.885 0.7999 0.4586" size="0.004 0.7999 0.4586"/>
    <geom name="net_band_4" class="net_band" pos="12.885 0.7999 0.8923" size="0.006 0.7999 0.025"/>
    <geom name="net_5" class="net" pos="12.885 2.3996 0.4684" size="0.1 0.7999 0.4684"/>
    <geom name="net_mesh_5" class="net_mesh" pos="12.885 2.3996 0.4684" size="0.004 0.7999 0.4684"/>
    <geom name="net_band_5" class="net_band" pos="12.885 2.3996 0.9118" size="0.006 0.7999 0.025"/>
    <geom name="net_6" class="net" pos="12.885 3.9994 0.4879" size="0.1 0.7999 0.4879"/>
    <geom name="net_mesh_6" class="net_mesh" pos="12.885 3.9994 0.4879" size="0.004 0.7999 0.4879"/>
    <geom name="net_band_6" class="net_band" pos="12.885 3.9994 0.9508" size="0.006 0.7999 0.025"/>
    <geom name="net_7" class="net" pos="12.885 5.5991 0.5171" size="0.1 0.7999 0.5171"/>
    <geom name="net_mesh_7" class="net_mesh" pos="12.885 5.5991 0.5171" size="0.004 0.7999 0.5171"/>
    <geom name="net_band_7" class="net_band" pos="12.885 5.5991 1.0093" size="0.006 0.7999 0.025"/>
    <geom name="net_post_left" type="cylinder" pos="12.885 6.399 0.535" size="0.04 0.535"
          material="net_band"/>
    <geom name="net_post_right" type="cylinder" pos="12.885 -6.399 0.535" size="0.04 0.535"
          material="net_band"/>
    <!-- ball machine behind the far baseline (drawn only): the balls leave the mouth of
         its barrel, 1.0 m above the court at (25.3, 0) (dmp_lwppr.machine) -->
    <geom name="machine_body" type="box" pos="25.6 0 0.35" size="0.3 0.25 0.35"
          material="machine"/>
    <geom name="machine_barrel" type="cylinder" fromto="25.6 0 0.8 25.3 0 1.0" size="0.07"
          material="machine"/>
    <camera name="front_right" mode="targetbody" target="torso" pos="2.0 -2.0 1.5"/>
    <camera name="side" mode="targetbody" target="torso" pos="0.3 -2.8 1.3"/>
    <camera name="behind" mode="targetbody" target="torso" pos="-3.0 -0.8 1.8"/>

    <!-- pelvis: welded to the world, hip joint centres at 0.93 m (0.53 of stature) -->
    <body name="pelvis" pos="0 0 0.93">
      <geom name="pelvis" type="ellipsoid" size="0.11 0.16 0.09" pos="0 0 0.04" mass="9.94"
            material="shorts"/>

      <!-- trunk: lumbar joint 0.10 m above the hip centres -->
      <body name="torso" pos="0 0 0.10">
        <joint name="torso_flex" class="trunk" axis="0 1 0" range="-25 60"/>
        <joint name="torso_bend" class="trunk" axis="1 0 0" range="-35 35"/>
        <joint name="torso_rot" class="trunk" axis="0 0 1" range="-45 45"/>
        <geom name="abdomen" type="ellipsoid" size="0.10 0.14 0.12" pos="0 0 0.10" mass="9.73"
              material="shirt"/>
        <geom name="thorax" type="ellipsoid" size="0.11 0.16 0.17" pos="0 0 0.30" mass="13.12"
              material="shirt"/>
        <geom name="shoulders" type="capsule" fromto="0 -0.16 0.40 0 0.16 0.40" size="0.05"
              mass="2.0" material="shirt"/>

        <body name="head" pos="0 0 0.47">
          <joint name="neck_flex" class="neck" axis="0 1 0" range="-60 70"/>
          <joint name="neck_bend" class="neck" axis="1 0 0" range="-45 45"/>
          <joint name="neck_rot" class="neck" axis="0 0 1" range="-80 80"/>
          <geom name="neck" type="capsule" fromto="0 0 0 0 0 0.07" size="0.05" mass="1.0"/>
          <geom name="head" type="ellipsoid" size="0.095 0.08 0.115" pos="0.01 0 0.16"
                mass="4.67"/>
          <geom name="nose" type="sphere" size="0.015" pos="0.1 0 0.15" mass="0.001"/>
        </body>

        <!-- right arm: shoulder centre 1.43 m high (0.818 of stature), 0.19 m lateral -->
        <body name="r_upper_arm" pos="0 -0.19 0.40">
          <joint name="r_shoulder_flex" class="shoulder" axis="0 -1 0" range="-60 180"/>
          <joint name="r_shoulder_abd" class="shoulder" axis="-1 0 0" range="-30 180"/>
          <joint name="r_shoulder_rot" class="shoulder" axis="0 0 1" range="-90 90"/>
          <geom name="r_upper_arm" type="capsule" fromto="0 0 0 0 0 -0.30" size="0.045"
                mass="1.96" material="shirt"/>
          <body name="r_forearm" pos="0 0 -0.326">
            <joint name="r_elbow" class="elbow" axis="0 -1 0" range="0 150"/>
            <joint name="r_forearm_rot" class="wrist" axis="0 0 1" range="-85 85"/>
            <geom name="r_forearm" type="capsule" fromto="0 0 0 0 0 -0.235" size="0.035"
                  mass="1.12"/>
            <body name="r_hand" pos="0 0 -0.255">
              <joint name="r_wrist_flex" class="wrist" axis="1 0 0" range="-70 80"/>
              <joint name="r_wrist_dev" class="wrist" axis="0 -1 0" range="-35 20"/>
              <geom name="r_hand" type="box" size="0.042 0.016 0.055" pos="0 0 -0.065"
                    mass="0.42"/>
              <site name="r_grip" pos="0 0 -0.085" size="0.01"/>

              <!-- racket: held at the palm, handle 55 deg from the forearm axis towards
                   the thumb, string bed normal = palm normal (eastern forehand grip) -->
              <body name="racket" pos="0 0 -0.085" xyaxes="-0.5736 0 -0.8192 0 1 0">
                <geom name="racket_handle" type="capsule" fromto="0 0 -0.07 0 0 0.17"
                      size="0.016" mass="0.12" material="racket_frame"/>
                <geom name="racket_throat_a" type="capsule" fromto="0 0 0.17 0.09 0 0.27"
                      size="0.009" mass="0.015" material="racket_frame"/>
                <geom name="racket_throat_b" type="capsule" fromto="0 0 0.17 -0.09 0 0.27"
                      size="0.009" mass="0.015" material="racket_frame"/>
                <geom class="racket_frame" fromto="0.1270 0 0.4000 0.1144 0 0.4716"/>
                <geom class="racket_frame" fromto="0.1144 0 0.4716 0.0792 0 0.5290"/>
                <geom class="racket_frame" fromto="0.0792 0 0.5290 0.0283 0 0.5609"/>
                <geom class="racket_frame" fromto="0.0283 0 0.5609 -0.0283 0 0.5609"/>
                <geom class="racket_frame" fromto="-0.0283 0 0.5609 -0.0792 0 0.5290"/>
                <geom class="racket_frame" fromto="-0.0792 0 0.5290 -0.1144 0 0.4716"/>
                <geom class="racket_frame" fromto="-0.1144 0 0.4716 -0.1270 0 0.4000"/>
                <geom class="racket_frame" fromto="-0.1270 0 0.4000 -0.1144 0 0.3284"/>
                <geom class="racket_frame" fromto="-0.1144 0 0.3284 -0.0792 0 0.2710"/>
                <geom class="racket_frame" fromto="-0.0792 0 0.2710 -0.0283 0 0.2391"/>
                <geom class="racket_frame" fromto="-0.0283 0 0.2391 0.0283 0 0.2391"/>
                <geom class="racket_frame" fromto="0.0283 0 0.2391 0.0792 0 0.2710"/>
                <geom class="racket_frame" fromto="0.0792 0 0.2710 0.1144 0 0.3284"/>
                <geom class="racket_frame" fromto="0.1144 0 0.3284 0.1270 0 0.4000"/>
                <!-- string bed: racket_strings is the only racket geom the ball collides with.
                     Its hitting face is the string plane (+y, the site's normal axis) and
                     the collision box is 100 mm deep behind it, so that a ball closing at
                     40 m/s (a 20 m/s swing against a 15 m/s ball, plus up to 40 mm of
                     penetration before the first 1 ms step sees it) cannot reach the box's
                     mid-plane, where the contact normal would flip (spring stiffness 5e5
                     /s^2: 57 mm more penetration at 40 m/s). Drawn as the thin
                     racket_stringbed; the forehand never meets a ball with the back. -->
                <geom name="racket_strings" type="box" size="0.118 0.050 0.155" pos="0 -0.048 0.40"
                      mass="0.0" rgba="0 0 0 0" group="3" contype="1" conaffinity="2"
                      priority="1" friction="0.4 0.005 0.0001" solref="-500000 -100"
                      solimp="0.99 0.99 0.001"/>
                <geom name="racket_stringbed" type="box" size="0.118 0.002 0.155" pos="0 0 0.40"
                      mass="0.02" material="strings"/>
                <site name="racket_center" pos="0 0 0.40" size="0.012" rgba="1 0.2 0.2 1"/>
              </body>
            </body>
          </body>
        </body>

        <!-- left arm: the mirror image of the right arm in the sagittal plane -->
        <body name="l_upper_arm" pos="0 0.19 0.40">
          <joint name="l_shoulder_flex" class="shoulder" axis="0 -1 0" range="-60 180"/>
          <joint name="l_shoulder_abd" class="shoulder" axis="1 0 0" range="-30 180"/>
          <joint name="l_shoulder_rot" class="shoulder" axis="0 0 -1" range="-90 90"/>
          <geom name="l_upper_arm" type="capsule" fromto="0 0 0 0 0 -0.30" size="0.045"
                mass="1.96" material="shirt"/>
          <body name="l_forearm" pos="0 0 -0.326">
            <joint name="l_elbow" class="elbow" axis="0 -1 0" range="0 150"/>
            <joint name="l_forearm_rot" class="wrist" axis="0 0 -1" range="-85 85"/>
            <geom name="l_forearm" type="capsule" fromto="0 0 0 0 0 -0.235" size="0.035"
                  mass="1.12"/>
            <body name="l_hand" pos="0 0 -0.255">
              <joint name="l_wrist_flex" class="wrist" axis="-1 0 0" range="-70 80"/>
              <joint name="l_wrist_dev" class="wrist" axis="0 -1 0" range="-35 20"/>
              <geom name="l_hand" type="box" size="0.042 0.016 0.055" pos="0 0 -0.065"
                    mass="0.42"/>
            </body>
          </body>
        </body>
      </body>

      <!-- legs: hip centres 0.09 m lateral; thigh and shank 0.43 m (0.245 of stature) -->
      <body name="r_thigh" pos="0 -0.09 0">
        <joint name="r_hip_flex" class="leg" axis="0 -1 0" range="-20 120"/>
        <joint name="r_hip_abd" class="leg" axis="-1 0 0" range="-30 45"/>
        <joint name="r_hip_rot" class="leg" axis="0 0 1" range="-45 45"/>
        <geom name="r_thigh" type="capsule" fromto="0 0 0 0 0 -0.40" size="0.065" mass="7.0"
              material="shorts"/>
        <body name="r_shank" pos="0 0 -0.43">
          <joint name="r_knee" class="leg" axis="0 1 0" range="0 140"/>
          <geom name="r_shank" type="capsule" fromto="0 0 0 0 0 -0.40" size="0.045" mass="3.26"/>
          <body name="r_foot" pos="0 0 -0.43">
            <joint name="r_ankle_flex" class="ankle" axis="0 -1 0" range="-50 20"/>
            <joint name="r_ankle_inv" class="ankle" axis="1 0 0" range="-25 35"/>
            <geom name="r_foot" type="box" size="0.13 0.045 0.03" pos="0.06 0 -0.035"
                  mass="1.02" material="shoe"/>
          </body>
        </body>
      </body>
      <body name="l_thigh" pos="0 0.09 0">
        <joint name="l_hip_flex" class="leg" axis="0 -1 0" range="-20 120"/>
        <joint name="l_hip_abd" class="leg" axis="1 0 0" range="-30 45"/>
        <joint name="l_hip_rot" class="leg" axis="0 0 -1" range="-45 45"/>
        <geom name="l_thigh" type="capsule" fromto="0 0 0 0 0 -0.40" size="0.065" mass="7.0"
              material="shorts"/>
        <body name="l_shank" pos="0 0 -0.43">
          <joint name="l_knee" class="leg" axis="0 1 0" range="0 140"/>
          <geom name="l_shank" type="capsule" fromto="0 0 0 0 0 -0.40" size="0.045" mass="3.26"/>
          <body name="l_foot" pos="0 0 -0.43">
            <joint name="l_ankle_flex" class="ankle" axis="0 -1 0" range="-50 20"/>
            <joint name="l_ankle_inv" class="ankle" axis="-1 0 0" range="-25 35"/>
            <geom name="l_foot" type="box" size="0.13 0.045 0.03" pos="0.06 0 -0.035"
                  mass="1.02" material="shoe"/>
          </body>
        </body>
      </body>
    </body>

    <!-- tennis ball: 57 g, radius 33 mm, thin-shell moment of inertia 0.55 m r^2 -->
    <body name="ball" pos="3 -0.8 1.0">
      <freejoint name="ball"/>
      <inertial pos="0 0 0" mass="0.057" diaginertia="3.41e-5 3.41e-5 3.41e-5"/>
      <geom name="ball" type="sphere" size="0.033" material="ball" contype="2"
            conaffinity="1" condim="3"/>
    </body>
  </worldbody>

  <actuator>
    <motor name="torso_flex" joint="torso_flex" ctrlrange="-250 250"/>
    <motor name="torso_bend" joint="torso_bend" ctrlrange="-250 250"/>
    <motor name="torso_rot" joint="torso_rot" ctrlrange="-180 180"/>
    <motor name="neck_flex" joint="neck_flex" ctrlrange="-30 30"/>
    <motor name="neck_bend" joint="neck_bend" ctrlrange="-30 30"/>
    <motor name="neck_rot" joint="neck_rot" ctrlrange="-20 20"/>
    <motor name="r_shoulder_flex" joint="r_shoulder_flex" ctrlrange="-150 150"/>
    <motor name="r_shoulder_abd" joint="r_shoulder_abd" ctrlrange="-140 140"/>
    <motor name="r_shoulder_rot" joint="r_shoulder_rot" ctrlrange="-70 70"/>
    <motor name="r_elbow" joint="r_elbow" ctrlrange="-80 80"/>
    <motor name="r_forearm_rot" joint="r_forearm_rot" ctrlrange="-15 15"/>
    <motor name="r_wrist_flex" joint="r_wrist_flex" ctrlrange="-35 35"/>
    <motor name="r_wrist_dev" joint="r_wrist_dev" ctrlrange="-20 20"/>
    <motor name="l_shoulder_flex" joint="l_shoulder_flex" ctrlrange="-110 110"/>
    <motor name="l_shoulder_abd" joint="l_shoulder_abd" ctrlrange="-100 100"/>
    <motor name="l_shoulder_rot" joint="l_shoulder_rot" ctrlrange="-70 70"/>
    <motor name="l_elbow" joint="l_elbow" ctrlrange="-80 80"/>
    <motor name="l_forearm_rot" joint="l_forearm_rot" ctrlrange="-15 15"/>
    <motor name="l_wrist_flex" joint="l_wrist_flex" ctrlrange="-25 25"/>
    <motor name="l_wrist_dev" joint="l_wrist_dev" ctrlrange="-20 20"/>
    <motor name="r_hip_flex" joint="r_hip_flex" ctrlrange="-250 250"/>
    <motor name="r_hip_abd" joint="r_hip_abd" ctrlrange="-150 150"/>
    <motor name="r_hip_rot" joint="r_hip_rot" ctrlrange="-80 80"/>
    <motor name="r_knee" joint="r_knee" ctrlrange="-250 250"/>
    <motor name="r_ankle_flex" joint="r_ankle_flex" ctrlrange="-150 150"/>
    <motor name="r_ankle_inv" joint="r_ankle_inv" ctrlrange="-50 50"/>
    <motor name="l_hip_flex" joint="l_hip_flex" ctrlrange="-250 250"/>
    <motor name="l_hip_abd" joint="l_hip_abd" ctrlrange="-150 150"/>
    <motor name="l_hip_rot" joint="l_hip_rot" ctrlrange="-80 80"/>
    <motor name="l_knee" joint="l_knee" ctrlrange="-250 250"/>
    <motor name="l_ankle_flex" joint="l_ankle_flex" ctrlrange="-150 150"/>
    <motor name="l_ankle_inv" joint="l_ankle_inv" ctrlrange="-50 50"/>
  </actuator>
</mujoco>
