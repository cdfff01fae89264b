<robot name="hopper">
<link name="base"><inertial><origin xyz="0.05 -0.02 0.01" rpy="0.1 -0.2 0.3"/><mass value="3.0"/>
<inertia ixx="0.06" iyy="0.09" izz="0.11" ixy="0.005" ixz="-0.003" iyz="0.002"/></inertial></link>
<link name="thigh"><inertial><origin xyz="0.02 0.01 -0.12" rpy="0.2 0.1 0"/><mass value="1.2"/>
<inertia ixx="0.012" iyy="0.011" izz="0.004" ixy="0.001" ixz="0.0005" iyz="-0.0007"/></inertial></link>
<link name="shin"><inertial><origin xyz="-0.01 0.0 -0.08"/><mass value="0.6"/>
<inertia ixx="0.005" iyy="0.006" izz="0.002" ixy="0.0002" ixz="0" iyz="0.0003"/></inertial></link>
<link name="arm"><inertial><origin xyz="0.0 0.09 0.02"/><mass value="0.8"/>
<inertia ixx="0.004" iyy="0.002" izz="0.005" ixy="0" ixz="0.0004" iyz="0"/></inertial></link>
<joint name="hip" type="revolute"><parent link="base"/><child link="thigh"/>
<origin xyz="0.1 0.05 -0.04" rpy="0.3 0 0.2"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
<joint name="knee" type="prismatic"><parent link="thigh"/><child link="shin"/>
<origin xyz="0 0 -0.2" rpy="0 0.5 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
<joint name="shoulder" type="revolute"><parent link="base"/><child link="arm"/>
<origin xyz="-0.1 0.0 0.08" rpy="0 0.4 0"/><axis xyz="1 0 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
</robot>
