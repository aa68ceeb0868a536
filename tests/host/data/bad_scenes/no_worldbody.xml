<mujoco model="no_world">
  <!-- an MJCF file without <worldbody>: nothing to load -->
  <option timestep="0.002"/>
</mujoco>
