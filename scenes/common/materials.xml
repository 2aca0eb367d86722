<!-- Textures and matte materials shared by every scene (albedo = rgba x texture; no specular). -->
<mujoco>
  <compiler texturedir="../assets"/>
  <asset>
    <texture name="floor_tiles" type="2d" builtin="checker" width="512" height="512"
             rgb1="0.40 0.40 0.38" rgb2="0.35 0.35 0.34" mark="edge" markrgb="0.30 0.30 0.29"/>
    <texture name="aruco_a1" type="2d" file="aruco_a1.png"/>
    <texture name="aprilgrid" type="2d" file="aprilgrid.png"/>
    <texture name="poster_stripes" type="2d" builtin="checker" width="256" height="256"
             rgb1="0.75 0.70 0.55" rgb2="0.15 0.20 0.35"/>
    <material name="floor" texture="floor_tiles" texrepeat="15 10" specular="0" shininess="0" reflectance="0"/>
    <material name="wall" rgba="0.78 0.77 0.74 1" specular="0" shininess="0" reflectance="0"/>
    <material name="wall_trim" rgba="0.35 0.33 0.30 1" specular="0" shininess="0" reflectance="0"/>
    <material name="ceiling" rgba="0.85 0.85 0.85 1" specular="0" shininess="0" reflectance="0"/>
    <material name="door" rgba="0.45 0.30 0.18 1" specular="0" shininess="0" reflectance="0"/>
    <material name="poster" texture="poster_stripes" texrepeat="3 2" specular="0" shininess="0" reflectance="0"/>
    <material name="aruco_print" texture="aruco_a1" specular="0" shininess="0" reflectance="0"/>
    <material name="aprilgrid_print" texture="aprilgrid" specular="0" shininess="0" reflectance="0"/>
    <material name="foam_board" rgba="0.92 0.92 0.90 1" specular="0" shininess="0" reflectance="0"/>
    <material name="cardboard" rgba="0.62 0.46 0.30 1" specular="0" shininess="0" reflectance="0"/>
    <material name="cardboard_tape" rgba="0.80 0.70 0.45 1" specular="0" shininess="0" reflectance="0"/>
    <material name="table_top" rgba="0.70 0.62 0.50 1" specular="0" shininess="0" reflectance="0"/>
    <material name="metal_leg" rgba="0.20 0.20 0.22 1" specular="0" shininess="0" reflectance="0"/>
    <material name="led_housing" rgba="0.25 0.45 0.25 1" specular="0" shininess="0" reflectance="0"/>
    <material name="mcu_box" rgba="0.10 0.10 0.12 1" specular="0" shininess="0" reflectance="0"/>
  </asset>
  <default>
    <geom contype="0" conaffinity="0" material="wall"/>
    <site type="sphere" size="0.003" rgba="0 1 0 1" group="4"/>
    <default class="led">
      <!-- The 5 mm bullet LED: a short housing behind the emitting tip (the site). The LED's light is
           added by evlc_sim.emission, not rendered; the housing only occludes. -->
      <geom type="cylinder" size="0.0025 0.004" material="led_housing"/>
    </default>
  </default>
</mujoco>
