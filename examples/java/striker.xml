<?xml version="1.0" encoding="UTF-8"?>
<!-- A JavaStrategy: the behaviour is Striker.java, beside this file, compiled with the JDK's
     javac when the application loads and run in a JVM of its own (docs/user-code.md).
     Run it:  easyrobots sim examples/java/striker.xml -->
<application name="java-striker" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
             staleAfter="250ms" commandTimeout="500ms">

  <sensor xsi:type="GlobalPositionSensor" id="vision" confidence="0.9" period="16ms" />

  <entity xsi:type="Entity" id="ball" positionId="vision" />

  <!-- Wheels 120 degrees apart, axles along their radius (beta = gamma), rollers across (alpha = pi/2). -->
  <entity xsi:type="OmnidirectionalRobot" id="striker" positionId="vision" maxwheelrotation="2.0">
    <maxspeed>1.5</maxspeed>
    <maxspeed>1.5</maxspeed>
    <maxspeed>3.0</maxspeed>
    <wheel gamma="0.0" beta="0.0" alpha="1.5707963" d="0.08" radius="0.03" />
    <wheel gamma="2.0943951" beta="2.0943951" alpha="1.5707963" d="0.08" radius="0.03" />
    <wheel gamma="4.1887902" beta="4.1887902" alpha="1.5707963" d="0.08" radius="0.03" />
  </entity>

  <strategy xsi:type="JavaStrategy" id="strike" filePath="./Striker.java" period="16ms">
    <controlledRobot>striker</controlledRobot>
    <referencedEntity>ball</referencedEntity>
  </strategy>

  <simulation seed="7" fieldLength="9" fieldWidth="6">
    <place entity="striker" x="-3" y="-2" theta="0" />
    <place entity="ball" x="1" y="1" vx="0.4" vy="0.2" />
    <vision sensor="vision" noise="0.002" angleNoise="0.005" latency="10" dropRate="0.02" />
  </simulation>
</application>
