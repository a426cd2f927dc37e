<?xml version="1.0" encoding="UTF-8"?>
<!-- Which joint of RiggedFigure.gltf plays which humanoid bone (docs/characters.md).
     Its names (torso_joint_1, arm_joint_L_2, ...) follow no convention mpmlc knows, so
     this file, beside the model, maps them. The figure has no shoulders and no fingers:
     those of the motion library are dropped (note S255). -->
<BoneMap version="1.0">
  <Bone humanoid="hips" joint="torso_joint_1"/>
  <Bone humanoid="spine" joint="torso_joint_2"/>
  <Bone humanoid="chest" joint="torso_joint_3"/>
  <Bone humanoid="neck" joint="neck_joint_1"/>
  <Bone humanoid="head" joint="neck_joint_2"/>
  <Bone humanoid="leftUpperArm" joint="arm_joint_L_1"/>
  <Bone humanoid="leftLowerArm" joint="arm_joint_L_2"/>
  <Bone humanoid="leftHand" joint="arm_joint_L_3"/>
  <Bone humanoid="rightUpperArm" joint="arm_joint_R_1"/>
  <Bone humanoid="rightLowerArm" joint="arm_joint_R_2"/>
  <Bone humanoid="rightHand" joint="arm_joint_R_3"/>
  <Bone humanoid="leftUpperLeg" joint="leg_joint_L_1"/>
  <Bone humanoid="leftLowerLeg" joint="leg_joint_L_2"/>
  <Bone humanoid="leftFoot" joint="leg_joint_L_3"/>
  <Bone humanoid="leftToes" joint="leg_joint_L_5"/>
  <Bone humanoid="rightUpperLeg" joint="leg_joint_R_1"/>
  <Bone humanoid="rightLowerLeg" joint="leg_joint_R_2"/>
  <Bone humanoid="rightFoot" joint="leg_joint_R_3"/>
  <Bone humanoid="rightToes" joint="leg_joint_R_5"/>
</BoneMap>
