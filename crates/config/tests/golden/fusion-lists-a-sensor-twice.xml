<?xml version="1.0" encoding="UTF-8"?>
<application name="broken" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance">
  <sensor xsi:type="GlobalPositionSensor" id="left" period="33" />
  <sensor xsi:type="GlobalPositionSensor" id="right" period="33" />
  <entity xsi:type="Entity" id="ball" positionId="fused" />
  <sensor xsi:type="SensorFusion" id="fused" managedEntityId="ball" period="10">
    <fusionedSensorId>left</fusionedSensorId>
    <fusionedSensorId>right</fusionedSensorId>
    <fusionedSensorId>left</fusionedSensorId>
  </sensor>
</application>
