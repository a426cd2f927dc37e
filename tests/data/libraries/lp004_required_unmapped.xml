<?xml version="1.0" encoding="UTF-8"?>
<!-- the map takes the arm away from the guess, and nothing else plays leftUpperArm -->
<MotionLibrary version="1.0" skeleton="footage/skel.bvh" transitionRate="0.5">
  <BoneMap> <!-- E: LP004 -->
    <Bone humanoid="leftShoulder" joint="LeftArm"/>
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
