<?xml version="1.0" encoding="UTF-8"?>
<application name="broken" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance">
  <physicalController xsi:type="NXTController" id="nxt" ipServer="127.0.0.1" portServer="70000" />
  <sensor xsi:type="GlobalPositionSensor" id="vision" confidence="0.7" period="-5" />
  <entity xsi:type="AbstractRobot" id="robot1" positionId="vision" maxwheelrotation="1.3">
    <physicalRobot xsi:type="NXTRobot" physicalAddress="00:16:53:01:4E" physicalControllerId="nxt" />
    <maxspeed>0.5</maxspeed>
    <maxspeed>0.7</maxspeed>
  </entity>
  <entity xsi:type="Entity" id="ball" positionId="vision" colour="orange" />
  <strategy xsi:type="WaypointsStrategy" id="tour" epsilon="0" speed="1" loop="yes">
    <controlledRobot>robot2</controlledRobot>
    <waypoint><position>1</position></waypoint>
    <waypoint><id>bal</id></waypoint>
  </strategy>
</application>
