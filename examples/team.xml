<?xml version="1.0" encoding="UTF-8"?>
<!-- Six robots, two behaviours: three attackers go for the ball while keeping apart from each
     other; three defenders patrol a loop in their own half.
     Run it:  easyrobots sim examples/team.xml -->
<application name="team" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance">

  <sensor xsi:type="GlobalPositionSensor" id="vision" confidence="0.9" period="16ms" />

  <entity xsi:type="Entity" id="ball" positionId="vision" />
  <entity xsi:type="OmnidirectionalRobot" id="attacker1" positionId="vision" maxwheelrotation="2.0">
    <wheel gamma="0.0" beta="0.0" alpha="1.5707963" d="0.08" radius="0.03" />
    <wheel gamma="2.0943951" beta="2.0943951" alpha="1.5707963" d="0.08" radius="0.03" />
    <wheel gamma="4.1887902" beta="4.1887902" alpha="1.5707963" d="0.08" radius="0.03" />
  </entity>
  <entity xsi:type="OmnidirectionalRobot" id="attacker2" positionId="vision" maxwheelrotation="2.0">
    <wheel gamma="0.0" beta="0.0" alpha="1.5707963" d="0.08" radius="0.03" />
    <wheel gamma="2.0943951" beta="2.0943951" alpha="1.5707963" d="0.08" radius="0.03" />
    <wheel gamma="4.1887902" beta="4.1887902" alpha="1.5707963" d="0.08" radius="0.03" />
  </entity>
  <entity xsi:type="OmnidirectionalRobot" id="attacker3" positionId="vision" maxwheelrotation="2.0">
    <wheel gamma="0.0" beta="0.0" alpha="1.5707963" d="0.08" radius="0.03" />
    <wheel gamma="2.0943951" beta="2.0943951" alpha="1.5707963" d="0.08" radius="0.03" />
    <wheel gamma="4.1887902" beta="4.1887902" alpha="1.5707963" d="0.08" radius="0.03" />
  </entity>
  <entity xsi:type="OmnidirectionalRobot" id="defender1" positionId="vision" maxwheelrotation="2.0">
    <wheel gamma="0.0" beta="0.0" alpha="1.5707963" d="0.08" radius="0.03" />
    <wheel gamma="2.0943951" beta="2.0943951" alpha="1.5707963" d="0.08" radius="0.03" />
    <wheel gamma="4.1887902" beta="4.1887902" alpha="1.5707963" d="0.08" radius="0.03" />
  </entity>
  <entity xsi:type="OmnidirectionalRobot" id="defender2" positionId="vision" maxwheelrotation="2.0">
    <wheel gamma="0.0" beta="0.0" alpha="1.5707963" d="0.08" radius="0.03" />
    <wheel gamma="2.0943951" beta="2.0943951" alpha="1.5707963" d="0.08" radius="0.03" />
    <wheel gamma="4.1887902" beta="4.1887902" alpha="1.5707963" d="0.08" radius="0.03" />
  </entity>
  <entity xsi:type="OmnidirectionalRobot" id="defender3" positionId="vision" maxwheelrotation="2.0">
    <wheel gamma="0.0" beta="0.0" alpha="1.5707963" d="0.08" radius="0.03" />
    <wheel gamma="2.0943951" beta="2.0943951" alpha="1.5707963" d="0.08" radius="0.03" />
    <wheel gamma="4.1887902" beta="4.1887902" alpha="1.5707963" d="0.08" radius="0.03" />
  </entity>
  <strategy xsi:type="PotentialFieldsStrategy" id="attack">
    <controlledRobot>attacker1</controlledRobot>
    <controlledRobot>attacker2</controlledRobot>
    <controlledRobot>attacker3</controlledRobot>
    <field xsi:type="FieldCircle" minWidth="1.0" maxWidth="20" powStart="-1.0" powEnd="-1.0">
      <dot><id>ball</id></dot>
    </field>
    <field xsi:type="FieldCircle" minWidth="0.15" maxWidth="0.999" powStart="-0.1" powEnd="-1.0">
      <dot><id>ball</id></dot>
    </field>
    <!-- Keep 0.6 m from attacker1 (it does not push itself: at distance 0 the field is off). -->
    <field xsi:type="FieldCircle" minWidth="0.01" maxWidth="0.6" powStart="1.2" powEnd="0">
      <dot><id>attacker1</id></dot>
    </field>
    <!-- Keep 0.6 m from attacker2 (it does not push itself: at distance 0 the field is off). -->
    <field xsi:type="FieldCircle" minWidth="0.01" maxWidth="0.6" powStart="1.2" powEnd="0">
      <dot><id>attacker2</id></dot>
    </field>
    <!-- Keep 0.6 m from attacker3 (it does not push itself: at distance 0 the field is off). -->
    <field xsi:type="FieldCircle" minWidth="0.01" maxWidth="0.6" powStart="1.2" powEnd="0">
      <dot><id>attacker3</id></dot>
    </field>
    <!-- The walls (9 m x 6 m) push the attackers back, so they do not pin the ball in a corner. -->
    <field xsi:type="FieldSemiPlane" angle="1.5707963" minWidth="0" maxWidth="0.5" powStart="1.5" powEnd="0">
      <dot><position>-4.5</position><position>-3</position></dot>
      <dot><position>4.5</position><position>-3</position></dot>
    </field>
    <field xsi:type="FieldSemiPlane" angle="1.5707963" minWidth="0" maxWidth="0.5" powStart="1.5" powEnd="0">
      <dot><position>4.5</position><position>-3</position></dot>
      <dot><position>4.5</position><position>3</position></dot>
    </field>
    <field xsi:type="FieldSemiPlane" angle="1.5707963" minWidth="0" maxWidth="0.5" powStart="1.5" powEnd="0">
      <dot><position>4.5</position><position>3</position></dot>
      <dot><position>-4.5</position><position>3</position></dot>
    </field>
    <field xsi:type="FieldSemiPlane" angle="1.5707963" minWidth="0" maxWidth="0.5" powStart="1.5" powEnd="0">
      <dot><position>-4.5</position><position>3</position></dot>
      <dot><position>-4.5</position><position>-3</position></dot>
    </field>
  </strategy>

  <strategy xsi:type="WaypointsStrategy" id="patrol" epsilon="0.1" loop="true" speed="0.7">
    <controlledRobot>defender1</controlledRobot>
    <controlledRobot>defender2</controlledRobot>
    <controlledRobot>defender3</controlledRobot>
    <waypoint><position>-3.5</position><position>-1.5</position></waypoint>
    <waypoint><position>-1.5</position><position>-1.5</position></waypoint>
    <waypoint><position>-1.5</position><position>1.5</position></waypoint>
    <waypoint><position>-3.5</position><position>1.5</position></waypoint>
  </strategy>

  <simulation seed="11" fieldLength="9" fieldWidth="6">
    <place entity="ball" x="1.5" y="0" />
    <place entity="attacker1" x="-0.5" y="-2" />
    <place entity="attacker2" x="-0.5" y="0" />
    <place entity="attacker3" x="-0.5" y="2" />
    <place entity="defender1" x="-3.5" y="-1.5" />
    <place entity="defender2" x="-1.5" y="1.5" />
    <place entity="defender3" x="-3.5" y="1.5" />
    <vision sensor="vision" noise="0.002" angleNoise="0.005" latency="10" dropRate="0.01" />
  </simulation>
</application>
