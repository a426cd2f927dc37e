<?xml version="1.0" encoding="UTF-8"?>
<!-- a rest pose past the end of its footage -->
<MotionLibrary version="1.0" skeleton="footage/skel.bvh" transitionRate="0.5">
  <RestPose footage="footage/nod.bvh" frame="5000"/> <!-- E: LP005 -->
  <Motion name="nod" kind="gesture">
    <Phase name="down"/>
    <Phase name="up"/>
    <Phase name="back"/>
    <Sample name="nod" footage="footage/nod.bvh" position="">
      <Boundary time="0"/><Boundary time="0.4"/><Boundary time="0.8"/><Boundary time="1.2"/>
    </Sample>
  </Motion>
</MotionLibrary>
