<?xml version="1.0" encoding="UTF-8"?>
<!-- An omnidirectional robot tours the corners of a 2 m square twice, then stops on the last one.
     Run it:  easyrobots sim examples/square-tour.xml -->
<application name="square-tour" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance">

  <sensor xsi:type="GlobalPositionSensor" id="vision" confidence="0.9" period="16ms" />

  <entity xsi:type="OmnidirectionalRobot" id="rover" positionId="vision" maxwheelrotation="2.5">
    <wheel gamma="0.0" beta="0.0" alpha="1.5707963" d="0.08" radius="0.03" />
    <wheel gamma="2.0943951" beta="2.0943951" alpha="1.5707963" d="0.08" radius="0.03" />
    <wheel gamma="4.1887902" beta="4.1887902" alpha="1.5707963" d="0.08" radius="0.03" />
  </entity>

  <strategy xsi:type="WaypointsStrategy" id="square" epsilon="0.05" laps="2" loop="false" speed="1.0">
    <controlledRobot>rover</controlledRobot>
    <waypoint><position>1</position><position>-1</position></waypoint>
    <waypoint><position>1</position><position>1</position></waypoint>
    <waypoint><position>-1</position><position>1</position></waypoint>
    <waypoint><position>-1</position><position>-1</position></waypoint>
  </strategy>

  <simulation seed="1">
    <place entity="rover" x="-1" y="-1" />
    <vision sensor="vision" noise="0.001" angleNoise="0.003" latency="5" />
  </simulation>
</application>
