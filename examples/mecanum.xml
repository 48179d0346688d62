<?xml version="1.0" encoding="UTF-8"?>
<!-- A mecanum robot: four wheels with axles across the body (beta = pi/2) and rollers at -45 / +45
     degrees alternating (FL and RR -pi/4, FR and RL +pi/4). It slides sideways round a square.
     Check its kinematics:  easyrobots wheels examples/mecanum.xml mecanum 0 1 0 -->
<application name="mecanum" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance">

  <sensor xsi:type="GlobalPositionSensor" id="vision" confidence="0.9" period="16ms" />

  <entity xsi:type="OmnidirectionalRobot" id="mecanum" positionId="vision" maxwheelrotation="1.5">
    <!-- front left (0.1, 0.1), front right (0.1, -0.1), rear right (-0.1, -0.1), rear left (-0.1, 0.1) -->
    <wheel gamma="0.7853982" beta="1.5707963" alpha="-0.7853982" d="0.1414214" radius="0.03" />
    <wheel gamma="-0.7853982" beta="1.5707963" alpha="0.7853982" d="0.1414214" radius="0.03" />
    <wheel gamma="-2.3561945" beta="1.5707963" alpha="-0.7853982" d="0.1414214" radius="0.03" />
    <wheel gamma="2.3561945" beta="1.5707963" alpha="0.7853982" d="0.1414214" radius="0.03" />
  </entity>

  <strategy xsi:type="WaypointsStrategy" id="slide" epsilon="0.05" laps="1" speed="0.8">
    <controlledRobot>mecanum</controlledRobot>
    <waypoint><position>1.5</position><position>0</position></waypoint>
    <waypoint><position>1.5</position><position>1.5</position></waypoint>
    <waypoint><position>0</position><position>1.5</position></waypoint>
    <waypoint><position>0</position><position>0</position></waypoint>
  </strategy>

  <simulation seed="5">
    <place entity="mecanum" x="0" y="0" theta="0" radius="0.15" />
  </simulation>
</application>
