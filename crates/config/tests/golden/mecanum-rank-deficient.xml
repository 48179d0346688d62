<?xml version="1.0" encoding="UTF-8"?>
<application name="broken" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance">
  <sensor xsi:type="GlobalPositionSensor" id="vision" period="33" />
  <!-- Every roller at +pi/4: the first two Jacobian columns are equal. -->
  <entity xsi:type="OmnidirectionalRobot" id="mecanum" positionId="vision">
    <wheel alpha="0.7854" beta="1.5708" gamma="0.7854" d="0.1414" radius="0.03" />
    <wheel alpha="0.7854" beta="1.5708" gamma="2.3562" d="0.1414" radius="0.03" />
    <wheel alpha="0.7854" beta="1.5708" gamma="3.9270" d="0.1414" radius="0.03" />
    <wheel alpha="0.7854" beta="1.5708" gamma="5.4978" d="0.1414" radius="0.03" />
  </entity>
</application>
