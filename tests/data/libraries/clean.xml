<?xml version="1.0" encoding="UTF-8"?>
<!-- a lint-clean library from BVH footage: no findings -->
<MotionLibrary version="1.0" skeleton="footage/skel.bvh" transitionRate="0.5">
  <Motion name="wave" kind="gesture">
    <Adverb name="size" min="0" max="1" default="0.5"/>
    <Phase name="prepare"/>
    <Phase name="stroke" vital="true"/>
    <Phase name="hold" vital="true" hold="true"/>
    <Phase name="return"/>
    <Sample name="small" footage="footage/wave_small.bvh" position="0">
      <Boundary time="0"/><Boundary time="0.5"/><Boundary time="0.8"/><Boundary time="1.2"/><Boundary time="2.0"/>
    </Sample>
    <Sample name="big" footage="footage/wave_big.bvh" position="1">
      <Boundary time="0"/><Boundary time="0.5"/><Boundary time="0.8"/><Boundary time="1.2"/><Boundary time="2.0"/>
    </Sample>
  </Motion>
  <Motion name="nod" kind="gesture">
    <Phase name="down"/>
    <Phase name="up"/>
    <Phase name="back"/>
    <Sample name="nod" footage="footage/nod.bvh" position="">
      <Boundary time="0"/><Boundary time="0.4"/><Boundary time="0.8"/><Boundary time="1.5"/>
    </Sample>
  </Motion>
  <Motion name="breathe" kind="secondary" loop="true">
    <Phase name="cycle"/>
    <Sample name="breathe" footage="footage/breathe.bvh" position="">
      <Boundary time="0"/><Boundary time="2.0"/>
    </Sample>
  </Motion>
</MotionLibrary>
