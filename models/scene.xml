<!--
  Scene for tractor.xml: options, ground, light, sky and cameras (Menagerie style).
  The ground plane is visual only (contype/conaffinity 0); the tyre model supplies all ground
  forces. sims.vehicle_model.build_model() reads this file with the <include> removed and attaches
  one or more tractors itself, so keep the include on a line of its own.

  Cameras live in the world body with mode="trackcom": they keep a fixed world orientation and
  follow the centre of mass of the whole model (the tractor, when there is one).
-->
<mujoco model="tractor scene">
  <include file="tractor.xml"/>

  <option timestep="0.002" integrator="Euler" gravity="0 0 -9.81"/>

  <statistic center="1.4 0 1.0" extent="5"/>

  <visual>
    <global offwidth="1920" offheight="1080" azimuth="-130" elevation="-20"/>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <rgba haze="0.15 0.25 0.35 1"/>
    <quality shadowsize="4096"/>
    <map znear="0.01" zfar="500"/>
  </visual>

  <asset>
    <texture name="skybox" type="skybox" builtin="gradient" rgb1="0.4 0.6 0.8" rgb2="0 0 0"
             width="512" height="3072"/>
    <texture name="groundplane" type="2d" builtin="checker" mark="edge" rgb1="0.36 0.42 0.30"
             rgb2="0.30 0.36 0.25" markrgb="0.8 0.8 0.8" width="300" height="300"/>
    <material name="groundplane" texture="groundplane" texuniform="true" texrepeat="1 1"
              reflectance="0"/>
  </asset>

  <worldbody>
    <light name="sun" pos="0 0 30" dir="0.3 0.2 -1" directional="true" castshadow="true"
           diffuse="0.8 0.8 0.8"/>
    <geom name="floor" type="plane" size="0 0 0.05" material="groundplane" contype="0"
          conaffinity="0"/>
    <!-- pos: world position in the as-built pose (COM at 1.12 0 1.046); trackcom keeps the offset
         to the COM and a fixed world orientation. wheel_rl_close looks at the rear left hub. -->
    <camera name="chase" mode="trackcom" pos="-8 -4 4.5"
            xyaxes="0.402 -0.916 0.000 0.300 0.132 0.945"/>
    <camera name="side" mode="trackcom" pos="1.12 -11 1.3"
            xyaxes="1.000 0.000 0.000 0.000 0.023 1.000"/>
    <camera name="front" mode="trackcom" pos="10 -1.5 2.0"
            xyaxes="0.167 0.986 0.000 -0.104 0.018 0.994"/>
    <camera name="wheel_rl_close" mode="trackcom" pos="-1.7 3.3 1.25"
            xyaxes="-0.810 -0.586 0.000 0.080 -0.111 0.991"/>
  </worldbody>
</mujoco>
