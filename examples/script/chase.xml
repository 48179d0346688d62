<?xml version="1.0" encoding="UTF-8"?>
<!-- A script drives: an omnidirectional robot chases the ball and steers around two cones,
     in a dozen lines of Lua (chase.lua, beside this file; docs/user-code.md).
     Run it:  easyrobots sim examples/script/chase.xml
     Edit chase.lua while `easyrobots run` runs it: the new version takes over when saved. -->
<application name="script chase" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
             staleAfter="250ms" commandTimeout="500ms">

  <sensor xsi:type="GlobalPositionSensor" id="vision" confidence="0.9" period="16ms" />

  <entity xsi:type="Entity" id="ball" positionId="vision" />
  <entity xsi:type="Entity" id="cone1" positionId="vision" />
  <entity xsi:type="Entity" id="cone2" positionId="vision" />

  <entity xsi:type="OmnidirectionalRobot" id="striker" positionId="vision" maxwheelrotation="2.0">
    <maxspeed>1.5</maxspeed>
    <maxspeed>1.5</maxspeed>
    <maxspeed>3.0</maxspeed>
    <wheel gamma="0.0" beta="0.0" alpha="1.5707963" d="0.08" radius="0.03" />
    <wheel gamma="2.0943951" beta="2.0943951" alpha="1.5707963" d="0.08" radius="0.03" />
    <wheel gamma="4.1887902" beta="4.1887902" alpha="1.5707963" d="0.08" radius="0.03" />
  </entity>

  <!-- budget: Lua instructions per tick (this script needs about 500); memory: MB. -->
  <strategy xsi:type="ScriptStrategy" id="chaseBall" filePath="chase.lua" period="16ms"
            budget="100000" memory="4">
    <controlledRobot>striker</controlledRobot>
    <referencedEntity>ball</referencedEntity>
    <referencedEntity>cone1</referencedEntity>
    <referencedEntity>cone2</referencedEntity>
  </strategy>

  <simulation seed="7" fieldLength="9" fieldWidth="6">
    <place entity="striker" x="-3" y="-0.3" theta="0" />
    <place entity="ball" x="2.5" y="0" />
    <place entity="cone1" body="obstacle" x="-1.2" y="-0.25" />
    <place entity="cone2" body="obstacle" x="0.6" y="0.1" />
    <vision sensor="vision" noise="0.002" angleNoise="0.005" latency="10" dropRate="0.02" />
  </simulation>
</application>
