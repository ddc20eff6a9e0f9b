<?xml version="1.0"?>
<!-- Baxter for langgrasp. Joint origins, axes, limits, efforts, velocities, masses and
     inertias from the figures of Rethink Robotics' baxter_description URDF (BSD); link
     shapes are simple primitives sized like the real links; the electric grippers follow
     Rethink's electric gripper, set up as in Cheang et al. (ICRA 2022): left fingers close
     0-2.5 cm, right 2-6 cm. Each finger link's frame sits on its pad's inner face, so the
     opening between the pads is 2 x (finger joint origin |y| + joint position); the r finger
     mimics the l finger, as one motor drives both through the real gripper's gearing. Both
     grippers carry the narrow (1.725 cm) standard-length fingers, so that a side grasp fits
     a bottle's neck. -->
<robot name="baxter">
  <material name="rethink_red"><color rgba="0.55 0.08 0.07 1"/></material>
  <material name="dark_grey"><color rgba="0.18 0.18 0.2 1"/></material>
  <material name="steel"><color rgba="0.6 0.6 0.62 1"/></material>
  <material name="pad_black"><color rgba="0.05 0.05 0.05 1"/></material>
  <link name="base">
  </link>
  <link name="torso">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="35.336455"/>
      <inertia ixx="1.849155" ixy="-0.000354" ixz="-0.154188" iyy="1.662671" iyz="0.003292" izz="0.802239"/>
    </inertial>
    <visual>
      <origin xyz="-0.06 0 0.12" rpy="0 0 0"/>
      <geometry><box size="0.26 0.36 0.72"/></geometry>
      <material name="dark_grey"/>
    </visual>
    <collision>
      <origin xyz="-0.06 0 0.12" rpy="0 0 0"/>
      <geometry><box size="0.26 0.36 0.72"/></geometry>
    </collision>
  </link>
  <joint name="torso_t0" type="fixed">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <parent link="base"/>
    <child link="torso"/>
  </joint>
  <link name="pedestal">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="60.86397744"/>
      <inertia ixx="5.0635929" ixy="0.00103417" ixz="0.80199628" iyy="6.08689388" iyz="0.00105311" izz="4.96191932"/>
    </inertial>
    <visual>
      <origin xyz="-0.06 0 -0.63" rpy="0 0 0"/>
      <geometry><cylinder radius="0.16" length="0.6"/></geometry>
      <material name="dark_grey"/>
    </visual>
    <collision>
      <origin xyz="-0.06 0 -0.63" rpy="0 0 0"/>
      <geometry><cylinder radius="0.16" length="0.6"/></geometry>
    </collision>
  </link>
  <joint name="pedestal_fixed" type="fixed">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <parent link="torso"/>
    <child link="pedestal"/>
  </joint>
  <link name="right_arm_mount">
  </link>
  <joint name="right_torso_arm_mount" type="fixed">
    <origin xyz="0.024645 -0.219645 0.118588" rpy="0 0 -0.7854"/>
    <parent link="torso"/>
    <child link="right_arm_mount"/>
  </joint>
  <link name="right_upper_shoulder">
    <inertial>
      <origin xyz="0.01783 0.00086 0.19127" rpy="0 0 0"/>
      <mass value="5.70044"/>
      <inertia ixx="0.04709102262" ixy="0.00012787556" ixz="0.00614870039" iyy="0.03766976455" iyz="0.00078086899" izz="0.03595988478"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.1361" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.2722"/></geometry>
      <material name="rethink_red"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.1361" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.2722"/></geometry>
    </collision>
  </link>
  <joint name="right_s0" type="revolute">
    <origin xyz="0.055695 0 0.011038" rpy="0 0 0"/>
    <parent link="right_arm_mount"/>
    <child link="right_upper_shoulder"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.70167993878" upper="1.70167993878" effort="50" velocity="1.5"/>
  </joint>
  <link name="right_lower_shoulder">
    <inertial>
      <origin xyz="0.06845 0.00269 -0.00529" rpy="0 0 0"/>
      <mass value="3.22698"/>
      <inertia ixx="0.01175209419" ixy="-0.00030096398" ixz="0.00207675762" iyy="0.0278859752" iyz="-0.00018821993" izz="0.02078749298"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.12"/></geometry>
      <material name="dark_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.12"/></geometry>
    </collision>
  </link>
  <joint name="right_s1" type="revolute">
    <origin xyz="0.069 0 0.27035" rpy="-1.5707963267949 0 0"/>
    <parent link="right_upper_shoulder"/>
    <child link="right_lower_shoulder"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.147" upper="1.047" effort="100" velocity="1.5"/>
  </joint>
  <link name="right_upper_elbow">
    <inertial>
      <origin xyz="-0.00276 0.00132 0.18086" rpy="0 0 0"/>
      <mass value="4.31272"/>
      <inertia ixx="0.02661733557" ixy="0.00029270634" ixz="0.00392189887" iyy="0.02844355207" iyz="0.0010838933" izz="0.01248008322"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.12" rpy="0 0 0"/>
      <geometry><cylinder radius="0.055" length="0.2"/></geometry>
      <material name="rethink_red"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.12" rpy="0 0 0"/>
      <geometry><cylinder radius="0.055" length="0.2"/></geometry>
    </collision>
  </link>
  <joint name="right_e0" type="revolute">
    <origin xyz="0.102 0 0" rpy="1.5707963267949 0 1.5707963267949"/>
    <parent link="right_lower_shoulder"/>
    <child link="right_upper_elbow"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.05417993878" upper="3.05417993878" effort="50" velocity="1.5"/>
  </joint>
  <link name="right_lower_elbow">
    <inertial>
      <origin xyz="0.02611 0.00159 -0.01117" rpy="0 0 0"/>
      <mass value="2.07206"/>
      <inertia ixx="0.00711582686" ixy="0.00036036173" ixz="0.0007459496" iyy="0.01318227876" iyz="-0.00019663418" izz="0.00926852064"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.1"/></geometry>
      <material name="dark_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.1"/></geometry>
    </collision>
  </link>
  <joint name="right_e1" type="revolute">
    <origin xyz="0.069 0 0.26242" rpy="-1.5707963267949 -1.5707963267949 0"/>
    <parent link="right_upper_elbow"/>
    <child link="right_lower_elbow"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.05" upper="2.618" effort="50" velocity="1.5"/>
  </joint>
  <link name="right_upper_forearm">
    <inertial>
      <origin xyz="-0.00168 0.0046 0.13952" rpy="0 0 0"/>
      <mass value="2.24665"/>
      <inertia ixx="0.01667742825" ixy="0.00018403705" ixz="0.00018657629" iyy="0.01675457264" iyz="-0.00064732352" izz="0.0037463115"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.14" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.2"/></geometry>
      <material name="rethink_red"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.14" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.2"/></geometry>
    </collision>
  </link>
  <joint name="right_w0" type="revolute">
    <origin xyz="0.10359 0 0" rpy="1.5707963267949 0 1.5707963267949"/>
    <parent link="right_lower_elbow"/>
    <child link="right_upper_forearm"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.059" upper="3.059" effort="15" velocity="4.0"/>
  </joint>
  <link name="right_lower_forearm">
    <inertial>
      <origin xyz="0.06041 0.00697 0.006" rpy="0 0 0"/>
      <mass value="1.60979"/>
      <inertia ixx="0.00387607152" ixy="-0.00044384784" ixz="-0.00021115038" iyy="0.00700537914" iyz="0.00015348067" izz="0.0055275524"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.09"/></geometry>
      <material name="dark_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.09"/></geometry>
    </collision>
  </link>
  <joint name="right_w1" type="revolute">
    <origin xyz="0.01 0 0.2707" rpy="-1.5707963267949 -1.5707963267949 0"/>
    <parent link="right_upper_forearm"/>
    <child link="right_lower_forearm"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.57079632679" upper="2.094" effort="15" velocity="4.0"/>
  </joint>
  <link name="right_wrist">
    <inertial>
      <origin xyz="0.00198 0.00125 0.01855" rpy="0 0 0"/>
      <mass value="0.35093"/>
      <inertia ixx="0.00025289155" ixy="5.75311e-06" ixz="-1.59345e-06" iyy="0.0002688601" iyz="-5.19818e-06" izz="0.0003074118"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.04" rpy="0 0 0"/>
      <geometry><cylinder radius="0.042" length="0.07"/></geometry>
      <material name="steel"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.04" rpy="0 0 0"/>
      <geometry><cylinder radius="0.042" length="0.07"/></geometry>
    </collision>
  </link>
  <joint name="right_w2" type="revolute">
    <origin xyz="0.115975 0 0" rpy="1.5707963267949 0 1.5707963267949"/>
    <parent link="right_lower_forearm"/>
    <child link="right_wrist"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.059" upper="3.059" effort="15" velocity="4.0"/>
  </joint>
  <link name="right_hand">
    <inertial>
      <origin xyz="0.01093 0.00042 -0.01532" rpy="0 0 0"/>
      <mass value="0.19125"/>
      <inertia ixx="0.00017588" ixy="1.47073e-06" ixz="2.43633e-05" iyy="0.00021166377" iyz="1.72689e-06" izz="0.00023745397"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.012" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.024"/></geometry>
      <material name="steel"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.012" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.024"/></geometry>
    </collision>
  </link>
  <joint name="right_hand" type="fixed">
    <origin xyz="0 0 0.11355" rpy="0 0 0"/>
    <parent link="right_wrist"/>
    <child link="right_hand"/>
  </joint>
  <link name="right_gripper_base">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.0003425" ixy="0" ixz="0" iyy="0.0001025" iyz="0" izz="0.000365"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.05 0.11 0.04"/></geometry>
      <material name="dark_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.05 0.11 0.04"/></geometry>
    </collision>
  </link>
  <joint name="right_gripper_base" type="fixed">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <parent link="right_hand"/>
    <child link="right_gripper_base"/>
  </joint>
  <link name="right_gripper">
  </link>
  <joint name="right_endpoint" type="fixed">
    <origin xyz="0 0 0.025" rpy="0 0 0"/>
    <parent link="right_gripper_base"/>
    <child link="right_gripper"/>
  </joint>
  <link name="right_grip">
  </link>
  <joint name="right_grip_site" type="fixed">
    <origin xyz="0 0 0.08" rpy="0 0 0"/>
    <parent link="right_gripper_base"/>
    <child link="right_grip"/>
  </joint>
  <link name="right_gripper_l_finger">
    <inertial>
      <origin xyz="0 0.007 0.0375" rpy="0 0 0"/>
      <mass value="0.02"/>
      <inertia ixx="9.481667e-06" ixy="0" ixz="0" iyy="9.870937e-06" iyz="0" izz="6.02604e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0.007 0.0375" rpy="0 0 0"/>
      <geometry><box size="0.01725 0.008 0.075"/></geometry>
      <material name="steel"/>
    </visual>
    <collision>
      <origin xyz="0 0.007 0.0375" rpy="0 0 0"/>
      <geometry><box size="0.01725 0.008 0.075"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0.0015 0.06" rpy="0 0 0"/>
      <geometry><box size="0.01725 0.003 0.03"/></geometry>
      <material name="pad_black"/>
    </visual>
    <collision>
      <origin xyz="0 0.0015 0.06" rpy="0 0 0"/>
      <geometry><box size="0.01725 0.003 0.03"/></geometry>
    </collision>
  </link>
  <joint name="right_gripper_l_finger" type="prismatic">
    <origin xyz="0 0.01 0.02" rpy="0 0 0"/>
    <parent link="right_gripper_base"/>
    <child link="right_gripper_l_finger"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="0.02" effort="20" velocity="5"/>
  </joint>
  <link name="right_gripper_r_finger">
    <inertial>
      <origin xyz="0 0.007 0.0375" rpy="0 0 0"/>
      <mass value="0.02"/>
      <inertia ixx="9.481667e-06" ixy="0" ixz="0" iyy="9.870937e-06" iyz="0" izz="6.02604e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0.007 0.0375" rpy="0 0 0"/>
      <geometry><box size="0.01725 0.008 0.075"/></geometry>
      <material name="steel"/>
    </visual>
    <collision>
      <origin xyz="0 0.007 0.0375" rpy="0 0 0"/>
      <geometry><box size="0.01725 0.008 0.075"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0.0015 0.06" rpy="0 0 0"/>
      <geometry><box size="0.01725 0.003 0.03"/></geometry>
      <material name="pad_black"/>
    </visual>
    <collision>
      <origin xyz="0 0.0015 0.06" rpy="0 0 0"/>
      <geometry><box size="0.01725 0.003 0.03"/></geometry>
    </collision>
  </link>
  <joint name="right_gripper_r_finger" type="prismatic">
    <origin xyz="0 -0.01 0.02" rpy="0 0 3.14159265358979"/>
    <parent link="right_gripper_base"/>
    <child link="right_gripper_r_finger"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="0.02" effort="20" velocity="5"/>
    <mimic joint="right_gripper_l_finger" multiplier="1" offset="0"/>
  </joint>
  <link name="left_arm_mount">
  </link>
  <joint name="left_torso_arm_mount" type="fixed">
    <origin xyz="0.024645 0.219645 0.118588" rpy="0 0 0.7854"/>
    <parent link="torso"/>
    <child link="left_arm_mount"/>
  </joint>
  <link name="left_upper_shoulder">
    <inertial>
      <origin xyz="0.01783 0.00086 0.19127" rpy="0 0 0"/>
      <mass value="5.70044"/>
      <inertia ixx="0.04709102262" ixy="0.00012787556" ixz="0.00614870039" iyy="0.03766976455" iyz="0.00078086899" izz="0.03595988478"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.1361" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.2722"/></geometry>
      <material name="rethink_red"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.1361" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.2722"/></geometry>
    </collision>
  </link>
  <joint name="left_s0" type="revolute">
    <origin xyz="0.055695 0 0.011038" rpy="0 0 0"/>
    <parent link="left_arm_mount"/>
    <child link="left_upper_shoulder"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.70167993878" upper="1.70167993878" effort="50" velocity="1.5"/>
  </joint>
  <link name="left_lower_shoulder">
    <inertial>
      <origin xyz="0.06845 0.00269 -0.00529" rpy="0 0 0"/>
      <mass value="3.22698"/>
      <inertia ixx="0.01175209419" ixy="-0.00030096398" ixz="0.00207675762" iyy="0.0278859752" iyz="-0.00018821993" izz="0.02078749298"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.12"/></geometry>
      <material name="dark_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.12"/></geometry>
    </collision>
  </link>
  <joint name="left_s1" type="revolute">
    <origin xyz="0.069 0 0.27035" rpy="-1.5707963267949 0 0"/>
    <parent link="left_upper_shoulder"/>
    <child link="left_lower_shoulder"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.147" upper="1.047" effort="100" velocity="1.5"/>
  </joint>
  <link name="left_upper_elbow">
    <inertial>
      <origin xyz="-0.00276 0.00132 0.18086" rpy="0 0 0"/>
      <mass value="4.31272"/>
      <inertia ixx="0.02661733557" ixy="0.00029270634" ixz="0.00392189887" iyy="0.02844355207" iyz="0.0010838933" izz="0.01248008322"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.12" rpy="0 0 0"/>
      <geometry><cylinder radius="0.055" length="0.2"/></geometry>
      <material name="rethink_red"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.12" rpy="0 0 0"/>
      <geometry><cylinder radius="0.055" length="0.2"/></geometry>
    </collision>
  </link>
  <joint name="left_e0" type="revolute">
    <origin xyz="0.102 0 0" rpy="1.5707963267949 0 1.5707963267949"/>
    <parent link="left_lower_shoulder"/>
    <child link="left_upper_elbow"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.05417993878" upper="3.05417993878" effort="50" velocity="1.5"/>
  </joint>
  <link name="left_lower_elbow">
    <inertial>
      <origin xyz="0.02611 0.00159 -0.01117" rpy="0 0 0"/>
      <mass value="2.07206"/>
      <inertia ixx="0.00711582686" ixy="0.00036036173" ixz="0.0007459496" iyy="0.01318227876" iyz="-0.00019663418" izz="0.00926852064"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.1"/></geometry>
      <material name="dark_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.1"/></geometry>
    </collision>
  </link>
  <joint name="left_e1" type="revolute">
    <origin xyz="0.069 0 0.26242" rpy="-1.5707963267949 -1.5707963267949 0"/>
    <parent link="left_upper_elbow"/>
    <child link="left_lower_elbow"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.05" upper="2.618" effort="50" velocity="1.5"/>
  </joint>
  <link name="left_upper_forearm">
    <inertial>
      <origin xyz="-0.00168 0.0046 0.13952" rpy="0 0 0"/>
      <mass value="2.24665"/>
      <inertia ixx="0.01667742825" ixy="0.00018403705" ixz="0.00018657629" iyy="0.01675457264" iyz="-0.00064732352" izz="0.0037463115"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.14" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.2"/></geometry>
      <material name="rethink_red"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.14" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.2"/></geometry>
    </collision>
  </link>
  <joint name="left_w0" type="revolute">
    <origin xyz="0.10359 0 0" rpy="1.5707963267949 0 1.5707963267949"/>
    <parent link="left_lower_elbow"/>
    <child link="left_upper_forearm"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.059" upper="3.059" effort="15" velocity="4.0"/>
  </joint>
  <link name="left_lower_forearm">
    <inertial>
      <origin xyz="0.06041 0.00697 0.006" rpy="0 0 0"/>
      <mass value="1.60979"/>
      <inertia ixx="0.00387607152" ixy="-0.00044384784" ixz="-0.00021115038" iyy="0.00700537914" iyz="0.00015348067" izz="0.0055275524"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.09"/></geometry>
      <material name="dark_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.09"/></geometry>
    </collision>
  </link>
  <joint name="left_w1" type="revolute">
    <origin xyz="0.01 0 0.2707" rpy="-1.5707963267949 -1.5707963267949 0"/>
    <parent link="left_upper_forearm"/>
    <child link="left_lower_forearm"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.57079632679" upper="2.094" effort="15" velocity="4.0"/>
  </joint>
  <link name="left_wrist">
    <inertial>
      <origin xyz="0.00198 0.00125 0.01855" rpy="0 0 0"/>
      <mass value="0.35093"/>
      <inertia ixx="0.00025289155" ixy="5.75311e-06" ixz="-1.59345e-06" iyy="0.0002688601" iyz="-5.19818e-06" izz="0.0003074118"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.04" rpy="0 0 0"/>
      <geometry><cylinder radius="0.042" length="0.07"/></geometry>
      <material name="steel"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.04" rpy="0 0 0"/>
      <geometry><cylinder radius="0.042" length="0.07"/></geometry>
    </collision>
  </link>
  <joint name="left_w2" type="revolute">
    <origin xyz="0.115975 0 0" rpy="1.5707963267949 0 1.5707963267949"/>
    <parent link="left_lower_forearm"/>
    <child link="left_wrist"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.059" upper="3.059" effort="15" velocity="4.0"/>
  </joint>
  <link name="left_hand">
    <inertial>
      <origin xyz="0.01093 0.00042 -0.01532" rpy="0 0 0"/>
      <mass value="0.19125"/>
      <inertia ixx="0.00017588" ixy="1.47073e-06" ixz="2.43633e-05" iyy="0.00021166377" iyz="1.72689e-06" izz="0.00023745397"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.012" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.024"/></geometry>
      <material name="steel"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.012" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.024"/></geometry>
    </collision>
  </link>
  <joint name="left_hand" type="fixed">
    <origin xyz="0 0 0.11355" rpy="0 0 0"/>
    <parent link="left_wrist"/>
    <child link="left_hand"/>
  </joint>
  <link name="left_gripper_base">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.0003425" ixy="0" ixz="0" iyy="0.0001025" iyz="0" izz="0.000365"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.05 0.11 0.04"/></geometry>
      <material name="dark_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.05 0.11 0.04"/></geometry>
    </collision>
  </link>
  <joint name="left_gripper_base" type="fixed">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <parent link="left_hand"/>
    <child link="left_gripper_base"/>
  </joint>
  <link name="left_gripper">
  </link>
  <joint name="left_endpoint" type="fixed">
    <origin xyz="0 0 0.025" rpy="0 0 0"/>
    <parent link="left_gripper_base"/>
    <child link="left_gripper"/>
  </joint>
  <link name="left_grip">
  </link>
  <joint name="left_grip_site" type="fixed">
    <origin xyz="0 0 0.08" rpy="0 0 0"/>
    <parent link="left_gripper_base"/>
    <child link="left_grip"/>
  </joint>
  <link name="left_gripper_l_finger">
    <inertial>
      <origin xyz="0 0.007 0.0375" rpy="0 0 0"/>
      <mass value="0.02"/>
      <inertia ixx="9.481667e-06" ixy="0" ixz="0" iyy="9.870937e-06" iyz="0" izz="6.02604e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0.007 0.0375" rpy="0 0 0"/>
      <geometry><box size="0.01725 0.008 0.075"/></geometry>
      <material name="steel"/>
    </visual>
    <collision>
      <origin xyz="0 0.007 0.0375" rpy="0 0 0"/>
      <geometry><box size="0.01725 0.008 0.075"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0.0015 0.06" rpy="0 0 0"/>
      <geometry><box size="0.01725 0.003 0.03"/></geometry>
      <material name="pad_black"/>
    </visual>
    <collision>
      <origin xyz="0 0.0015 0.06" rpy="0 0 0"/>
      <geometry><box size="0.01725 0.003 0.03"/></geometry>
    </collision>
  </link>
  <joint name="left_gripper_l_finger" type="prismatic">
    <origin xyz="0 0.0 0.02" rpy="0 0 0"/>
    <parent link="left_gripper_base"/>
    <child link="left_gripper_l_finger"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="0.0125" effort="20" velocity="5"/>
  </joint>
  <link name="left_gripper_r_finger">
    <inertial>
      <origin xyz="0 0.007 0.0375" rpy="0 0 0"/>
      <mass value="0.02"/>
      <inertia ixx="9.481667e-06" ixy="0" ixz="0" iyy="9.870937e-06" iyz="0" izz="6.02604e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0.007 0.0375" rpy="0 0 0"/>
      <geometry><box size="0.01725 0.008 0.075"/></geometry>
      <material name="steel"/>
    </visual>
    <collision>
      <origin xyz="0 0.007 0.0375" rpy="0 0 0"/>
      <geometry><box size="0.01725 0.008 0.075"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0.0015 0.06" rpy="0 0 0"/>
      <geometry><box size="0.01725 0.003 0.03"/></geometry>
      <material name="pad_black"/>
    </visual>
    <collision>
      <origin xyz="0 0.0015 0.06" rpy="0 0 0"/>
      <geometry><box size="0.01725 0.003 0.03"/></geometry>
    </collision>
  </link>
  <joint name="left_gripper_r_finger" type="prismatic">
    <origin xyz="0 -0.0 0.02" rpy="0 0 3.14159265358979"/>
    <parent link="left_gripper_base"/>
    <child link="left_gripper_r_finger"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="0.0125" effort="20" velocity="5"/>
    <mimic joint="left_gripper_l_finger" multiplier="1" offset="0"/>
  </joint>
</robot>
