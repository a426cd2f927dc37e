<?xml version="1.0" encoding="UTF-8"?>
<!-- the forearm bends in 0.05 s -->
<MotionLibrary version="1.0" skeleton="footage/skel.bvh" transitionRate="0.5">
  <Motion name="wave" kind="gesture">
    <Phase name="prepare"/>
    <Phase name="stroke" vital="true"/>
    <Phase name="hold" vital="true" hold="true"/>
    <Phase name="return"/>
    <Sample name="wave" footage="footage/wave_fast.bvh" position=""> <!-- E: LP060 -->
      <Boundary time="0"/><Boundary time="0.5"/><Boundary time="0.8"/><Boundary time="1.2"/><Boundary time="2.0"/>
    </Sample>
  </Motion>
</MotionLibrary>
