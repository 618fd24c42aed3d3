<!--
  Standard 4WD tractor, ~7.5 t, for the Hohenheim Tyre Model coupling.
  See models/README.md for every value and its source.

  Frames: ISO 8855 (x forward, y left, z up). Chassis origin: on the ground, directly below the
  rear axle centre, in the as-built pose (tyres at unloaded radius r0, so the hubs are at
  z = 0.85 m rear and 0.65 m front and the tyres just touch z = 0).

  No geom in this file makes MuJoCo contacts: all ground forces come from the tyre model through
  xfrc_applied. Brakes act through dof_frictionloss of the spin joints (0 here by default).
  Angles are in degrees (MJCF default compiler angle="degree").
-->
<mujoco model="tractor">
  <compiler angle="degree" inertiafromgeom="false" autolimits="true"/>

  <default>
    <default class="tractor">
      <geom contype="0" conaffinity="0" group="2"/>
      <site group="4" size="0.03"/>
      <default class="visual">
        <geom material="paint"/>
      </default>
      <default class="spin">
        <!-- Brakes are Coulomb friction (dof_frictionloss, set by the driver). A stiff, nearly
             hard friction constraint, so a parked wheel creeps less than 0.1 mm/s. -->
        <joint type="hinge" axis="0 1 0" damping="0" frictionloss="0" armature="0"
               solreffriction="0.004 1" solimpfriction="0.999 0.9999 0.001"/>
      </default>
      <default class="steer">
        <joint type="hinge" axis="0 0 1" range="-45 45" damping="0" solreflimit="0.01 1"/>
        <position kp="5e4" dampratio="1" inheritrange="1"/>
      </default>
      <default class="drive">
        <motor gear="1" ctrlrange="-30000 30000"/>
      </default>
      <default class="tyre_rear">
        <geom type="cylinder" size="0.85 0.26" zaxis="0 1 0" material="tyre"/>
      </default>
      <default class="tyre_front">
        <geom type="cylinder" size="0.65 0.21" zaxis="0 1 0" material="tyre"/>
      </default>
      <default class="hub_rear">
        <geom type="cylinder" size="0.40 0.262" zaxis="0 1 0" material="rim"/>
      </default>
      <default class="hub_front">
        <geom type="cylinder" size="0.30 0.212" zaxis="0 1 0" material="rim"/>
      </default>
      <default class="mark_rear">
        <geom type="box" size="0.035 0.265 0.06" pos="0 0 0.80" material="mark"/>
      </default>
      <default class="mark_front">
        <geom type="box" size="0.035 0.215 0.06" pos="0 0 0.60" material="mark"/>
      </default>
    </default>
  </default>

  <asset>
    <material name="paint" rgba="0.13 0.42 0.16 1"/>
    <material name="metal" rgba="0.22 0.22 0.24 1"/>
    <material name="glass" rgba="0.55 0.75 0.85 0.35"/>
    <material name="tyre" rgba="0.08 0.08 0.08 1"/>
    <material name="rim" rgba="0.90 0.75 0.10 1"/>
    <material name="mark" rgba="0.95 0.95 0.95 1"/>
    <material name="seat" rgba="0.15 0.15 0.15 1"/>
  </asset>

  <worldbody>
    <body name="chassis" childclass="tractor">
      <freejoint name="root"/>
      <!-- Sprung mass: everything except the wheels, knuckles and front axle. Chosen so that
           the whole vehicle has m = 7500 kg, x_cg = 1.12 m ahead of the rear axle (40 % front),
           z_cg = 1.000 m with hubs at rolling radius (1.046 m as built) and
           Ixx/Iyy/Izz = 3500/9000/8500 kg m^2 about the vehicle COM. -->
      <inertial pos="1.05589 0 1.11667" mass="5940" diaginertia="1951.5 5316.7 3929.9"/>

      <!-- Visual geoms (no contacts, no mass). -->
      <geom name="engine" class="visual" type="box" size="1.25 0.33 0.28" pos="2.05 0 0.78"
            material="metal"/>
      <geom name="bonnet" class="visual" type="box" size="1.05 0.42 0.30" pos="2.55 0 1.30"/>
      <geom name="grille" class="visual" type="box" size="0.03 0.38 0.26" pos="3.61 0 1.28"
            material="metal"/>
      <geom name="ballast" class="visual" type="box" size="0.18 0.46 0.22" pos="3.85 0 0.85"
            material="metal"/>
      <geom name="transmission" class="visual" type="box" size="0.45 0.40 0.35" pos="0.30 0 0.90"
            material="metal"/>
      <geom name="rear_axle_housing" class="visual" type="cylinder" size="0.16 0.72"
            pos="0 0 0.85" zaxis="0 1 0" material="metal"/>
      <geom name="fuel_tank" class="visual" type="box" size="0.35 0.25 0.22" pos="1.15 0.55 1.05"/>
      <geom name="cab_floor" class="visual" type="box" size="0.78 0.68 0.04" pos="0.40 0 1.48"
            material="metal"/>
      <geom name="cab_glass" class="visual" type="box" size="0.76 0.66 0.66" pos="0.40 0 2.18"
            material="glass"/>
      <geom name="cab_roof" class="visual" type="box" size="0.82 0.72 0.05" pos="0.40 0 2.88"/>
      <geom name="pillar_fl" class="visual" type="capsule" size="0.035" fromto="1.14 0.64 1.5 1.14 0.64 2.84"
            material="metal"/>
      <geom name="pillar_fr" class="visual" type="capsule" size="0.035" fromto="1.14 -0.64 1.5 1.14 -0.64 2.84"
            material="metal"/>
      <geom name="pillar_rl" class="visual" type="capsule" size="0.035" fromto="-0.34 0.64 1.5 -0.34 0.64 2.84"
            material="metal"/>
      <geom name="pillar_rr" class="visual" type="capsule" size="0.035" fromto="-0.34 -0.64 1.5 -0.34 -0.64 2.84"
            material="metal"/>
      <geom name="seat_cushion" class="visual" type="box" size="0.22 0.24 0.06" pos="0.50 0 1.62"
            material="seat"/>
      <geom name="seat_back" class="visual" type="box" size="0.05 0.24 0.28" pos="0.24 0 1.90"
            material="seat"/>
      <geom name="steering_column" class="visual" type="capsule" size="0.03"
            fromto="1.00 0 1.52 0.88 0 2.05" material="metal"/>
      <geom name="fender_rl" class="visual" type="box" size="0.62 0.30 0.03" pos="0 0.95 1.78"/>
      <geom name="fender_rr" class="visual" type="box" size="0.62 0.30 0.03" pos="0 -0.95 1.78"/>
      <geom name="exhaust" class="visual" type="cylinder" size="0.06 0.45" pos="1.40 0.35 2.05"
            material="metal"/>

      <!-- Driver's seat reference point (SIP, ISO 5353), axes aligned with the chassis. -->
      <site name="seat" pos="0.50 0 2.00"/>
      <site name="cog" pos="1.12 0 1.046" type="sphere" size="0.05" rgba="1 0 0 1"/>

      <!-- Oscillating (pendulum) front axle, pivot on the axle centre line at hub height. -->
      <body name="front_axle" pos="2.80 0 0.65">
        <joint name="front_axle_roll" type="hinge" axis="1 0 0" range="-8 8" damping="0"
               solreflimit="0.01 1"/>
        <inertial pos="0 0 0" mass="320" diaginertia="80 15 80"/>
        <geom name="front_axle_beam" class="visual" type="cylinder" size="0.11 0.78"
              zaxis="0 1 0" material="metal"/>
        <geom name="front_diff" class="visual" type="sphere" size="0.22" material="metal"/>

        <body name="knuckle_fl" pos="0 0.95 0">
          <joint name="steer_fl" class="steer"/>
          <inertial pos="0 0 0" mass="40" diaginertia="2 2 2"/>
          <geom name="knuckle_fl" class="visual" type="cylinder" size="0.07 0.16"
                pos="0 -0.24 0" material="metal"/>
          <body name="wheel_fl">
            <joint name="spin_fl" class="spin"/>
            <inertial pos="0 0 0" mass="180" diaginertia="22 40 22"/>
            <geom name="tyre_fl" class="tyre_front"/>
            <geom name="hub_fl" class="hub_front"/>
            <geom name="mark_fl" class="mark_front"/>
            <site name="hub_fl"/>
          </body>
        </body>

        <body name="knuckle_fr" pos="0 -0.95 0">
          <joint name="steer_fr" class="steer"/>
          <inertial pos="0 0 0" mass="40" diaginertia="2 2 2"/>
          <geom name="knuckle_fr" class="visual" type="cylinder" size="0.07 0.16"
                pos="0 0.24 0" material="metal"/>
          <body name="wheel_fr">
            <joint name="spin_fr" class="spin"/>
            <inertial pos="0 0 0" mass="180" diaginertia="22 40 22"/>
            <geom name="tyre_fr" class="tyre_front"/>
            <geom name="hub_fr" class="hub_front"/>
            <geom name="mark_fr" class="mark_front"/>
            <site name="hub_fr"/>
          </body>
        </body>
      </body>

      <body name="wheel_rl" pos="0 0.95 0.85">
        <joint name="spin_rl" class="spin"/>
        <inertial pos="0 0 0" mass="400" diaginertia="75 130 75"/>
        <geom name="tyre_rl" class="tyre_rear"/>
        <geom name="hub_rl" class="hub_rear"/>
        <geom name="mark_rl" class="mark_rear"/>
        <site name="hub_rl"/>
      </body>

      <body name="wheel_rr" pos="0 -0.95 0.85">
        <joint name="spin_rr" class="spin"/>
        <inertial pos="0 0 0" mass="400" diaginertia="75 130 75"/>
        <geom name="tyre_rr" class="tyre_rear"/>
        <geom name="hub_rr" class="hub_rear"/>
        <geom name="mark_rr" class="mark_rear"/>
        <site name="hub_rr"/>
      </body>
    </body>
  </worldbody>

  <!-- Switchable four-wheel drive: the driveline couples the front axle's mean spin angle to the
       rear axle's, front = (1 + lead) * (r_rear / r_front) * rear. The coupling ratio below is
       a placeholder; the simulation writes the tyres' value into the tendon's coefficients
       (wrap_prm) and switches the equality on (eq_active) when four-wheel drive is engaged. -->
  <tendon>
    <fixed name="driveline">
      <joint joint="spin_fl" coef="0.5"/>
      <joint joint="spin_fr" coef="0.5"/>
      <joint joint="spin_rl" coef="-0.67"/>
      <joint joint="spin_rr" coef="-0.67"/>
    </fixed>
  </tendon>

  <!-- Parking locks: with the parking brake on, each rear wheel's spin angle is held where the
       brake was applied (the reset angle, 0), so a parked tractor cannot creep as it does on the
       soft friction-loss constraint alone. The simulation switches them on (eq_active) and
       releases one when its torque exceeds the parking brake's capacity (the brake slips). -->
  <equality>
    <tendon name="four_wheel_drive" tendon1="driveline" active="false" solref="0.01 1"/>
    <joint name="parking_lock_rl" joint1="spin_rl" polycoef="0 0 0 0 0" active="false"
           solref="0.01 1"/>
    <joint name="parking_lock_rr" joint1="spin_rr" polycoef="0 0 0 0 0" active="false"
           solref="0.01 1"/>
  </equality>

  <actuator>
    <position name="steer_fl" joint="steer_fl" class="steer"/>
    <position name="steer_fr" joint="steer_fr" class="steer"/>
    <motor name="drive_fl" joint="spin_fl" class="drive"/>
    <motor name="drive_fr" joint="spin_fr" class="drive"/>
    <motor name="drive_rl" joint="spin_rl" class="drive"/>
    <motor name="drive_rr" joint="spin_rr" class="drive"/>
  </actuator>

  <sensor>
    <accelerometer name="seat_accel" site="seat"/>
    <gyro name="seat_gyro" site="seat"/>
  </sensor>
</mujoco>
