<?xml version="1.0" encoding="UTF-8"?>
<!-- A differential-drive robot that starts facing away from its goal turns round and drives to it.
     Run it:  easyrobots sim examples/differential.xml -->
<application name="differential" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance">

  <sensor xsi:type="GlobalPositionSensor" id="vision" confidence="0.9" period="16ms" />

  <entity xsi:type="BiWheeledRobot" id="tank" positionId="vision"
          robotRadius="0.06" robotWheelRadius="0.028" maxwheelrotation="0.8" />

  <strategy xsi:type="WaypointsStrategy" id="goTo" epsilon="0.05" laps="1" speed="0.6">
    <controlledRobot>tank</controlledRobot>
    <waypoint><position>2</position><position>1</position></waypoint>
    <waypoint><position>2</position><position>-1.5</position></waypoint>
  </strategy>

  <simulation seed="3">
    <!-- Facing -X: the first waypoint is behind it. -->
    <place entity="tank" x="-1" y="0" theta="3.14159" />
  </simulation>
</application>
