<?xml version="1.0" encoding="UTF-8"?>
<application name="broken" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance">
  <sensor xsi:type="GlobalPositionSensor" id="vision" period="33" />
  <entity xsi:type="OmnidirectionalRobot" id="robot1" positionId="vision">
    <wheel alpha="1.5708" beta="0" gamma="0" d="0.05" radius="NaN" />
    <wheel alpha="1.5708" beta="2.0944" gamma="2.0944" d="0.05" radius="0.032" />
    <wheel alpha="1.5708" beta="4.1888" gamma="4.1888" d="0.05" radius="0.032" />
  </entity>
</application>
