<?xml version="1.0" encoding="UTF-8"?>
<!-- A robot orbits the ball at 0.5 m, driven by a behaviour written in Rust (src/lib.rs).
     RustStrategy names it by the name the program registered it under: run it with
       cargo run -p easyrobots-example-orbit
     (plain `easyrobots sim` has no behaviour called "orbit" and says so). -->
<application name="orbit" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance">
  <sensor xsi:type="GlobalPositionSensor" id="vision" period="16ms" />
  <entity xsi:type="Entity" id="ball" positionId="vision" />
  <entity xsi:type="OmnidirectionalRobot" id="robot" positionId="vision">
    <maxspeed>1</maxspeed><maxspeed>1</maxspeed><maxspeed>3</maxspeed>
    <wheel gamma="0" beta="0" alpha="1.5707963" d="0.08" radius="0.03" />
    <wheel gamma="2.0943951" beta="2.0943951" alpha="1.5707963" d="0.08" radius="0.03" />
    <wheel gamma="4.1887902" beta="4.1887902" alpha="1.5707963" d="0.08" radius="0.03" />
  </entity>
  <strategy xsi:type="RustStrategy" id="circle" name="orbit" period="16ms">
    <controlledRobot>robot</controlledRobot>
    <referencedEntity>ball</referencedEntity>
  </strategy>
  <simulation seed="1">
    <place entity="robot" x="-2" y="0" />
    <place entity="ball" x="0.5" y="0.5" />
  </simulation>
</application>
