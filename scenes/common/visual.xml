<!-- Rendering settings shared by every scene.
     Lighting is normalised so that a white (albedo 1) surface facing the ceiling light renders at 1.0:
     headlight ambient 0.5 + directional diffuse 0.5 * cos. evlc_sim.mjscene turns the rendered value v
     (linear, no gamma) into scene-referred illuminance lux * v. No shadows, no specular, no reflections,
     no fog, so the rendered value is albedo times Lambertian shading. -->
<mujoco>
  <statistic extent="10" center="0 0 1.5"/>
  <visual>
    <global offwidth="1280" offheight="1024" fovy="45"/>
    <quality shadowsize="0" offsamples="0"/>
    <headlight active="1" ambient="0.5 0.5 0.5" diffuse="0 0 0" specular="0 0 0"/>
    <map znear="0.001" zfar="4"/>
    <rgba haze="0 0 0 0" fog="0 0 0 0"/>
  </visual>
</mujoco>
