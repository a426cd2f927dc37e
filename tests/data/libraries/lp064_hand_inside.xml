<?xml version="1.0" encoding="UTF-8"?>
<!-- at the hold the right hand is inside the chest (the skeleton's mesh: two boxes) -->
<MotionLibrary version="1.0" skeleton="footage/skel_body.glb" transitionRate="0.5">
  <Motion name="reach" kind="gesture">
    <Phase name="prepare"/>
    <Phase name="stroke" vital="true"/>
    <Phase name="hold" vital="true" hold="true"/>
    <Phase name="return"/>
    <Sample name="reach" footage="footage/reach.glb" animation="reach" position=""> <!-- E: LP064 -->
      <Boundary time="0"/><Boundary time="0.5"/><Boundary time="0.8"/><Boundary time="1.2"/><Boundary time="2.0"/>
    </Sample>
  </Motion>
</MotionLibrary>
