<?xml version="1.0" encoding="UTF-8"?>
<!-- a bone map with every mistake LP004 knows, one per line -->
<MotionLibrary version="1.0" skeleton="footage/skel.bvh" transitionRate="0.5">
  <BoneMap>
    <Bone humanoid="hips" joint="Hips"/>
    <Bone humanoid="leftUperArm" joint="LeftArm"/> <!-- E: LP004 -->
    <Bone humanoid="hips" joint="Spine"/> <!-- E: LP004 -->
    <Bone humanoid="spine" joint="Hips"/> <!-- E: LP004 -->
    <Bone humanoid="head" joint="Haed"/> <!-- E: LP004 -->
  </BoneMap>
  <Motion name="nod" kind="gesture">
    <Phase name="down"/>
    <Phase name="up"/>
    <Phase name="back"/>
    <Sample name="nod" footage="footage/nod.bvh" position="">
      <Boundary time="0"/><Boundary time="0.4"/><Boundary time="0.8"/><Boundary time="1.2"/>
    </Sample>
  </Motion>
</MotionLibrary>
