<mujoco>
<worldbody>
<body name="a"><body name="a"/></body>
</worldbody></mujoco>
