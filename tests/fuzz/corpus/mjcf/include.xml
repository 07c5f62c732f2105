<mujoco>
<include file="camera_table.xml"/>
</mujoco>
