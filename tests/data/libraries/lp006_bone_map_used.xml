<?xml version="1.0" encoding="UTF-8"?>
<!-- a library that maps one bone itself and lets the guess do the rest; the note says so -->
<MotionLibrary version="1.0" skeleton="footage/skel.bvh" transitionRate="0.5">
  <BoneMap> <!-- E: LP006 -->
    <Bone humanoid="upperChest" joint="Chest"/>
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
