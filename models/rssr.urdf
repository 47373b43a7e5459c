<?xml version="1.0"?>
<!-- Spatial RSSR four-bar: crank (revolute about z at the origin, length 1), coupler from
     P = (1, 0, 0) to Q = (1, 2, 1) with spherical joints at both ends, rocker (revolute about x
     through R0 = (1, 3, 0), length sqrt 2).  In the URDF the ball at P is a revolute joint "ball"
     that rssr.yaml turns into a SPHERICAL joint; the ball at Q is the 3d closure of frame
     coupler_Q with frame rocker_Q.  Closed at q = 0.  Mobility: the crank motion plus the
     idle spin of the coupler about PQ, so 2 degrees of freedom (8 joints, rank 6). -->
<robot name="rssr">
  <link name="ground"/>
  <link name="crank_link"/>
  <link name="coupler"/>
  <link name="rocker_link"/>
  <link name="coupler_Q"/>
  <link name="rocker_Q"/>
  <joint name="crank" type="revolute">
    <parent link="ground"/><child link="crank_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="1" velocity="1"/>
  </joint>
  <joint name="ball" type="revolute">
    <parent link="crank_link"/><child link="coupler"/>
    <origin xyz="1 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="1" velocity="1"/>
  </joint>
  <joint name="coupler_Q_frame" type="fixed">
    <parent link="coupler"/><child link="coupler_Q"/>
    <origin xyz="0 2 1" rpy="0 0 0"/>
  </joint>
  <joint name="rocker" type="revolute">
    <parent link="ground"/><child link="rocker_link"/>
    <origin xyz="1 3 0" rpy="0 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-3.14" upper="3.14" effort="1" velocity="1"/>
  </joint>
  <joint name="rocker_Q_frame" type="fixed">
    <parent link="rocker_link"/><child link="rocker_Q"/>
    <origin xyz="0 -1 1" rpy="0 0 0"/>
  </joint>
</robot>
